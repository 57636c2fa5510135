"""`refshare calibrate` on mirror and matte balls rendered by Mitsuba 3 (an independent renderer)
under lights drawn at random: directions within 0.25° of the truth, relative intensities within
1 % (issue 24's bounds), for an orthographic and a perspective camera and for a clipped 8-bit
sRGB mirror ball.

The scene: a unit sphere at the origin seen from +z (orthographic over [-1.25, 1.25]², or a
pinhole at z = 5 with a 30° field of view); the mirror ball is Mitsuba's perfect `conductor`
lit by a spherical lamp 1000 units away (a lamp of `lamp_deg` angular radius); the matte ball a
grey `diffuse` under a `directional` emitter of random RGB irradiance. The mask is Mitsuba's
depth AOV at pixel centres."""

import numpy as np
import pytest

SIZE = 256
LIGHTS = 6


def draw_lights(seed):
    rng = np.random.default_rng(seed)
    theta = np.radians(rng.uniform(5, 60, LIGHTS))
    phi = rng.uniform(0, 2 * np.pi, LIGHTS)
    dirs = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    return dirs, rng.uniform(0.5, 2.0, (LIGHTS, 3))


def sensor(mi, fov, spp, jitter=True):
    T = mi.ScalarTransform4f
    look = T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
    camera = (
        {"type": "perspective", "fov": fov, "fov_axis": "x", "to_world": look}
        if fov
        else {"type": "orthographic", "to_world": look @ T().scale([1.25, 1.25, 1])}
    )
    film = {"type": "hdrfilm", "width": SIZE, "height": SIZE, "rfilter": {"type": "box"}, "pixel_format": "rgb"}
    return {**camera, "film": film, "sampler": {"type": "stratified", "sample_count": spp, "jitter": jitter}}


def write(mi, img, path, exposure=None):
    """Linear EXR, or with `exposure` an 8-bit sRGB PNG clipped at 1 after scaling."""
    if exposure is None:
        mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32)).write(str(path))
    else:
        scaled = np.clip(img * exposure, 0, 1).astype(np.float32)
        mi.Bitmap(scaled).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(str(path))


def render_balls(root, seed, fov=None, lamp_deg=2.0, exposure=None, room=0.0):
    mi = pytest.importorskip("mitsuba")
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    dirs, irradiance = draw_lights(seed)
    ext = "exr" if exposure is None else "png"
    for name in ["chrome", "gray"]:
        (root / name).mkdir(parents=True)
    depth = np.array(mi.render(mi.load_dict({
        "type": "scene", "integrator": {"type": "aov", "aovs": "dd:depth"},
        "sensor": sensor(mi, fov, 1, jitter=False), "ball": {"type": "sphere"},
    })))[:, :, 0]
    mask = np.repeat((depth > 0).astype(np.float32)[:, :, None], 3, 2)
    for name in ["chrome", "gray"]:
        write(mi, mask, root / name / f"{name}.mask.exr")
    for k, (l, e) in enumerate(zip(dirs, irradiance)):
        env = {"env": {"type": "constant", "radiance": {"type": "rgb", "value": [room] * 3}}} if room else {}
        lamp = {
            "type": "sphere", "center": (1000 * l).tolist(), "radius": 1000 * np.tan(np.radians(lamp_deg)),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0] * 3}},
        }
        chrome = mi.load_dict({
            "type": "scene", "integrator": {"type": "path", "max_depth": 3}, "sensor": sensor(mi, fov, 64),
            "ball": {"type": "sphere", "bsdf": {"type": "conductor"}}, "lamp": lamp, **env,
        })
        write(mi, np.array(mi.render(chrome))[:, :, :3], root / "chrome" / f"chrome.{k}.{ext}", exposure)
        gray = mi.load_dict({
            "type": "scene", "integrator": {"type": "direct"}, "sensor": sensor(mi, fov, 16),
            "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5] * 3}}},
            "light": {"type": "directional", "direction": (-l).tolist(), "irradiance": {"type": "rgb", "value": e.tolist()}},
        })
        write(mi, np.array(mi.render(gray))[:, :, :3], root / "gray" / f"gray.{k}.exr")
    return dirs, irradiance


def read_table(path):
    rows = [line.split() for line in open(path) if line.strip() and not line.startswith("#")]
    return np.array([[float(v) for v in r[1:4]] for r in rows]), np.array([[float(v) for v in r[4:7]] for r in rows])


CASES = {
    "orthographic, linear EXR": dict(seed=1),
    "orthographic, lamp of 1°": dict(seed=2, lamp_deg=1.0),
    "perspective 30°, linear EXR": dict(seed=3, fov=30.0),
    "orthographic, 8-bit sRGB, clipped": dict(seed=4, exposure=8.0, room=0.01, lamp_deg=3.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_calibration_recovers_mitsuba_lights(case, cli, tmp_path):
    params = CASES[case]
    dirs, irradiance = render_balls(tmp_path, **params)
    camera = []
    if params.get("fov"):
        camera = ["--focal", (SIZE / 2) / np.tan(np.radians(params["fov"] / 2))]
    encoding = "srgb" if params.get("exposure") else "linear"
    table = tmp_path / "lights.txt"
    cli("calibrate", "lights", "--mirror-ball", tmp_path / "chrome", "--encoding", encoding, *camera, "--out", table)
    cli("calibrate", "intensities", "--matte-ball", tmp_path / "gray", "--lights", table, "--encoding", "linear",
        *camera, "--out", table, "--force")
    found, intensity = read_table(table)
    found /= np.linalg.norm(found, axis=1, keepdims=True)
    # atan2 of |a × b| and a · b: arccos loses small angles to rounding.
    angles = np.degrees(np.arctan2(np.linalg.norm(np.cross(found, dirs), axis=1), np.sum(found * dirs, 1)))
    relative = intensity / (irradiance / irradiance.mean(0)) - 1
    print(f"{case}: directions median {np.median(angles):.3f}°, max {angles.max():.3f}°; "
          f"intensities within {100 * np.abs(relative).max():.3f} %")
    assert angles.max() < 0.25, angles
    assert np.abs(relative).max() < 0.01, relative
