"""`refshare calibrate` on mirror and matte balls rendered by Mitsuba 3 (an independent renderer)
under lights drawn at random: directions within 0.25° of the truth, relative intensities within
1 % (issue 24's bounds), for an orthographic and a perspective camera and for a clipped 8-bit
sRGB mirror ball.

The scene is `scripts/mitsuba_balls.py`'s (`render_balls`): a unit sphere seen from +z
(orthographic, or a pinhole at z = 5 with a 30° field of view here), a perfect `conductor` lit by
a far spherical lamp of `lamp_deg` angular radius, a grey `diffuse` under a `directional` emitter
of random RGB irradiance, masks from Mitsuba's depth AOV at pixel centres."""

import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
from mitsuba_balls import render_balls  # noqa: E402  (the scene, shared with the script)

SIZE = 256
LIGHTS = 6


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
    pytest.importorskip("mitsuba")
    params = {"lamp_deg": 2.0, **CASES[case]}
    dirs, irradiance = render_balls(tmp_path, lights=LIGHTS, size=SIZE, **params)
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
