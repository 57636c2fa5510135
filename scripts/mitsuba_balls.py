"""Mirror and matte balls rendered by Mitsuba 3 under random lights, for `refshare calibrate`
(docs/RESULTS.md, "Calibration on balls rendered by Mitsuba"; python/tests/test_calibration_mitsuba.py
renders its cases with `render_balls`).

    .venv/bin/python scripts/mitsuba_balls.py OUT SEED

writes OUT/chrome/chrome.K.{exr,png} and OUT/gray/gray.K.exr with their masks (Mitsuba's depth
AOV) and OUT/truth.txt (`file x y z r g b`: the lights and their RGB irradiance), 8 lights.
Environment: TMAX (largest angle of a light from the view, degrees; 60), LAMP (the lamp's angular
radius, degrees; 3), SIZE (pixels; 256), ENV (a constant room radiance; 0), PNG8 (write the mirror
ball as 8-bit sRGB PNG after this exposure, clipping at 1; 0: linear EXR), PERSP (a pinhole's
field of view, degrees; 0: orthographic over [-1.25, 1.25]²).

The scene: a unit sphere at the origin seen from +z (orthographic, or a pinhole at z = 5); the
mirror ball is Mitsuba's perfect `conductor` lit by a spherical lamp 1000 units away, the matte
ball a grey `diffuse` under a `directional` emitter of random RGB irradiance.
"""

import os
import sys

import numpy as np


def draw_lights(seed, count, tmax):
    """`count` directions up to `tmax` degrees from the view, and RGB irradiances in [0.5, 2]."""
    rng = np.random.default_rng(seed)
    theta = np.radians(rng.uniform(5, tmax, count))
    phi = rng.uniform(0, 2 * np.pi, count)
    dirs = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    return dirs, rng.uniform(0.5, 2.0, (count, 3))


def sensor(mi, size, fov, spp, jitter=True):
    T = mi.ScalarTransform4f
    look = T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
    camera = (
        {"type": "perspective", "fov": fov, "fov_axis": "x", "to_world": look}
        if fov
        else {"type": "orthographic", "to_world": look @ T().scale([1.25, 1.25, 1])}
    )
    film = {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}, "pixel_format": "rgb"}
    return {**camera, "film": film, "sampler": {"type": "stratified", "sample_count": spp, "jitter": jitter}}


def write(mi, img, path, exposure=None):
    """Linear EXR, or with `exposure` an 8-bit sRGB PNG clipped at 1 after scaling."""
    if exposure is None:
        mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32)).write(str(path))
    else:
        scaled = np.clip(img * exposure, 0, 1).astype(np.float32)
        mi.Bitmap(scaled).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(str(path))


def render_balls(root, seed, lights=8, tmax=60.0, lamp_deg=3.0, size=256, room=0.0, exposure=None, fov=None):
    """Render both balls into `root` (module docs); returns the lights' directions and irradiances."""
    import mitsuba as mi

    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    dirs, irradiance = draw_lights(seed, lights, tmax)
    ext = "exr" if exposure is None else "png"
    for name in ["chrome", "gray"]:
        os.makedirs(os.path.join(root, name), exist_ok=True)
    depth = np.array(mi.render(mi.load_dict({
        "type": "scene", "integrator": {"type": "aov", "aovs": "dd:depth"},
        "sensor": sensor(mi, size, fov, 1, jitter=False), "ball": {"type": "sphere"},
    })))[:, :, 0]
    mask = np.repeat((depth > 0).astype(np.float32)[:, :, None], 3, 2)
    for name in ["chrome", "gray"]:
        write(mi, mask, os.path.join(root, name, f"{name}.mask.exr"))
    env = {"env": {"type": "constant", "radiance": {"type": "rgb", "value": [room] * 3}}} if room else {}
    for k, (l, e) in enumerate(zip(dirs, irradiance)):
        lamp = {
            "type": "sphere", "center": (1000 * l).tolist(), "radius": 1000 * np.tan(np.radians(lamp_deg)),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0] * 3}},
        }
        chrome = mi.load_dict({
            "type": "scene", "integrator": {"type": "path", "max_depth": 3}, "sensor": sensor(mi, size, fov, 64),
            "ball": {"type": "sphere", "bsdf": {"type": "conductor"}}, "lamp": lamp, **env,
        })
        write(mi, np.array(mi.render(chrome))[:, :, :3], os.path.join(root, "chrome", f"chrome.{k}.{ext}"), exposure)
        gray = mi.load_dict({
            "type": "scene", "integrator": {"type": "direct"}, "sensor": sensor(mi, size, fov, 16),
            "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5] * 3}}},
            "light": {"type": "directional", "direction": (-l).tolist(), "irradiance": {"type": "rgb", "value": e.tolist()}},
        })
        write(mi, np.array(mi.render(gray))[:, :, :3], os.path.join(root, "gray", f"gray.{k}.exr"))
    with open(os.path.join(root, "truth.txt"), "w") as f:
        for k, (l, e) in enumerate(zip(dirs, irradiance)):
            f.write(f"chrome.{k}.{ext} {l[0]:.9f} {l[1]:.9f} {l[2]:.9f} {e[0]:.9f} {e[1]:.9f} {e[2]:.9f}\n")
    return dirs, irradiance


def main():
    out, seed = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 7
    env = lambda name, default: float(os.environ.get(name, default))
    exposure, fov = env("PNG8", 0), env("PERSP", 0)
    render_balls(
        out, seed, tmax=env("TMAX", 60), lamp_deg=env("LAMP", 3), size=int(env("SIZE", 256)),
        room=env("ENV", 0), exposure=exposure or None, fov=fov or None,
    )
    print("rendered 8 lights into", out)


if __name__ == "__main__":
    main()
