"""Mirror and matte balls rendered by Mitsuba 3 under random lights, for `refshare calibrate`
(docs/RESULTS.md, "Calibration on balls rendered by Mitsuba").

    .venv/bin/python scripts/mitsuba_balls.py OUT SEED

writes OUT/chrome/chrome.K.{exr,png} and OUT/gray/gray.K.exr with their masks (Mitsuba's depth
AOV) and OUT/truth.txt (`file x y z r g b`: the lights and their RGB irradiance). Environment:
TMAX (largest angle of a light from the view, degrees; 60), LAMP (the lamp's angular radius,
degrees; 3), SIZE (pixels; 256), ENV (a constant room radiance; 0), PNG8 (write the mirror ball
as 8-bit sRGB PNG after this exposure, clipping at 1; 0: linear EXR), PERSP (a pinhole's field of
view, degrees; 0: orthographic over [-1.25, 1.25]²).
"""
import sys, os, json, numpy as np, mitsuba as mi
mi.set_variant("scalar_rgb")
out = sys.argv[1]
import os
T = mi.ScalarTransform4f
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 7)
N = 8
TMAX = float(os.environ.get("TMAX", 60))
theta = np.radians(rng.uniform(5, TMAX, N)); phi = rng.uniform(0, 2 * np.pi, N)
L = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
E = rng.uniform(0.5, 2.0, (N, 3))
SIZE = int(os.environ.get("SIZE", 256))
PERSP = float(os.environ.get("PERSP", 0))
def sensor(spp, jitter=True):
    if PERSP > 0:
        return {"type": "perspective", "fov": PERSP, "fov_axis": "x",
            "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": SIZE, "height": SIZE, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "stratified", "sample_count": spp, "jitter": jitter}}
    return {"type": "orthographic",
            "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]) @ T().scale([1.25, 1.25, 1]),
            "film": {"type": "hdrfilm", "width": SIZE, "height": SIZE, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "stratified", "sample_count": spp, "jitter": jitter}}
os.makedirs(f"{out}/chrome", exist_ok=True); os.makedirs(f"{out}/gray", exist_ok=True)
mask_scene = mi.load_dict({"type": "scene", "integrator": {"type": "aov", "aovs": "dd:depth"},
    "sensor": sensor(1, False), "ball": {"type": "sphere"}})
depth = np.array(mi.render(mask_scene))[:, :, 0]
mask = (depth > 0).astype(np.float32)
for d in ["chrome", "gray"]:
    mi.Bitmap(np.repeat(mask[:, :, None], 3, 2)).write(f"{out}/{d}/{d}.mask.exr")
ENV = float(os.environ.get("ENV", 0)); PNG8 = float(os.environ.get("PNG8", 0))
lamp_deg = float(os.environ.get("LAMP", 3))
for k in range(N):
    c = (1000 * L[k]).tolist()
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 3},
        "sensor": sensor(64), "ball": {"type": "sphere", "bsdf": {"type": "conductor"}}, **({"env": {"type": "constant", "radiance": {"type": "rgb", "value": [ENV]*3}}} if ENV > 0 else {}),
        "lamp": {"type": "sphere", "center": c, "radius": 1000 * np.tan(np.radians(lamp_deg)),
                 "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}}})
    img = np.array(mi.render(scene))[:, :, :3]
    if PNG8 > 0:
        b = mi.Bitmap(np.clip(img * PNG8, 0, 1).astype(np.float32)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
        b.write(f"{out}/chrome/chrome.{k}.png")
    else:
        mi.Bitmap(img).write(f"{out}/chrome/chrome.{k}.exr")
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "direct"},
        "sensor": sensor(16), "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}},
        "light": {"type": "directional", "direction": (-L[k]).tolist(), "irradiance": {"type": "rgb", "value": E[k].tolist()}}})
    mi.Bitmap(np.array(mi.render(scene))[:, :, :3]).write(f"{out}/gray/gray.{k}.exr")
with open(f"{out}/truth.txt", "w") as f:
    for k in range(N):
        f.write(f"chrome.{k}.{'png' if PNG8 > 0 else 'exr'} {L[k][0]:.9f} {L[k][1]:.9f} {L[k][2]:.9f} {E[k][0]:.9f} {E[k][1]:.9f} {E[k][2]:.9f}\n")
print("rendered", N)
