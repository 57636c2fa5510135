"""Model.eval, refshare.render and refshare.evaluate against the renderer and the CLI's outputs."""

import numpy as np
import pytest

import refshare
from conftest import cli_json, read_exr

LIGHT = np.array([0.3, 0.4, 0.866])


def unit(v):
    """Normalized as refshare's Vec3::try_normalize: v / sqrt(x² + y² + z²), in float64."""
    v = np.asarray(v, np.float64)
    return v / np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])[..., None]


def shade_by_hand(model, capture, light):
    """The renderer's formula (crates/render/src/render.rs) over Model.eval and Model.ambient,
    for a directional light of irradiance 1 and the capture's own camera, in float32."""
    inside = capture.mask
    n = unit(capture.normals[inside])
    l = unit(light)
    cos_i = n[:, 0] * l[0] + n[:, 1] * l[1] + n[:, 2] * l[2]
    lit = cos_i > 0
    xy = capture.surface[inside].astype(np.float64)
    f = model.eval(xy[lit], n[lit], l, [0.0, 0.0, 1.0])
    radiance = np.zeros((len(n), 3), np.float32)
    radiance[:] = model.ambient(xy)  # E · a(x), E = 1
    radiance[lit] += (np.float32(1.0) * cos_i[lit].astype(np.float32))[:, None] * f
    image = np.zeros((capture.height, capture.width, 3), np.float32)
    image[inside] = radiance
    return image


@pytest.mark.parametrize(
    "kind, settings",
    [
        ("homogeneous", {"centres": 100}),
        ("spatial", {"centres": 100}),
        ("lambertian", {}),
        ("ward", {}),
        ("diffuse-base", {"cast_shadows": False}),
    ],
)
def test_eval_is_bit_identical_to_the_renderer(ball, kind, settings):
    model = refshare.fit(ball, kind, k=5, seed=2, **settings)
    assert not model.casts_shadows
    rendered = refshare.render(model, ball, light=LIGHT)
    assert rendered.dtype == np.float32 and rendered.shape == (80, 80, 3)
    by_hand = shade_by_hand(model, ball, LIGHT)
    assert np.array_equal(by_hand, rendered), np.abs(by_hand - rendered).max()


def test_render_equals_the_cli_render_bit_for_bit(ball, homogeneous, cli, tmp_path):
    path = tmp_path / "ball.rsm"
    homogeneous.save(path)
    cli("render", "--model", path, "--capture", ball.source, "--light", "0.3,0.4,0.866", "--out", tmp_path / "r.exr")
    assert np.array_equal(read_exr(tmp_path / "r.exr"), refshare.render(homogeneous, ball, light=LIGHT))


def test_eval_broadcasts_one_direction_and_clamps_like_the_renderer(homogeneous):
    xy = np.full((5, 2), 0.5)
    n = np.tile([0.0, 0.0, 1.0], (5, 1))
    l = unit([[0.6, 0.0, 0.8]] * 5)
    full = homogeneous.eval(xy, n, l, np.tile([0.0, 0.0, 1.0], (5, 1)))
    assert np.array_equal(full, homogeneous.eval(xy, n, l, [0.0, 0.0, 1.0]))
    raw = homogeneous.eval(xy, n, l, [0.0, 0.0, 1.0], clamp=False)
    assert np.array_equal(full, np.maximum(raw, 0))
    below = homogeneous.eval(xy, n, unit([[0.6, 0.0, -0.8]] * 5), [0.0, 0.0, 1.0])
    assert np.all(below == 0)
    with pytest.raises(refshare.RefshareError, match="normal: must be"):
        homogeneous.eval(xy, np.zeros((4, 3)), l, [0, 0, 1])


def test_a_point_light_falls_off_with_the_square_of_distance(ball, homogeneous):
    # A point light far along LIGHT approaches the directional light of irradiance I / d².
    d = 1.0e4
    far = refshare.render(homogeneous, ball, point_light=LIGHT / np.linalg.norm(LIGHT) * d, intensity=d * d)
    near = refshare.render(homogeneous, ball, light=LIGHT)
    assert np.abs(far - near).max() <= 1e-3 * near.max()


def test_render_defaults_to_the_first_test_image_light(ball, homogeneous):
    first_test = next(i for i, n in enumerate(ball.names) if n not in homogeneous.provenance["inputs"])
    kind, xyz, rgb = ball.lights[first_test]
    assert np.array_equal(refshare.render(homogeneous, ball), refshare.render(homogeneous, ball, light=xyz, intensity=rgb))


def test_evaluate_equals_cli_eval_json(ball, homogeneous, cli, tmp_path):
    path = tmp_path / "ball.rsm"
    homogeneous.save(path)
    expected = cli_json(cli, "eval", "--model", path, "--capture", ball.source, "--json")["report"]
    assert refshare.evaluate(homogeneous, ball) == expected
    names = ball.names[:2]
    expected = cli_json(cli, "eval", "--model", path, "--capture", ball.source, "--images", ",".join(names), "--json")
    assert refshare.evaluate(homogeneous, ball, images=names) == expected["report"]
    with pytest.raises(refshare.RefshareError, match="no image `x.png`"):
        refshare.evaluate(homogeneous, ball, images=["x.png"])


def test_render_refuses_two_lights(ball, homogeneous):
    with pytest.raises(refshare.RefshareError, match="give one of"):
        refshare.render(homogeneous, ball, light=LIGHT, point_light=[0, 0, 3])


def test_a_constant_sky_lights_a_lambertian_model_by_its_albedo(ball, tmp_path):
    mi = pytest.importorskip("mitsuba")
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    sky = 0.7
    mi.Bitmap(np.full((16, 32, 3), sky, np.float32)).write(str(tmp_path / "sky.exr"))
    model = refshare.fit(ball, "lambertian", k=5)
    image = refshare.render(model, ball, envmap=tmp_path / "sky.exr", samples=256, seed=1)
    inside = ball.mask
    n = unit(ball.normals[inside])
    f = model.eval(ball.surface[inside].astype(np.float64), n, n, n)
    expected = np.pi * f * sky  # ∫ (ρ/π) L cos θ dω = ρ L over the upper hemisphere
    got = image[inside]
    assert abs(got.sum() / expected.sum() - 1) < 0.02
    assert np.sqrt(np.sum((got - expected) ** 2) / np.sum(expected**2)) < 0.1


def test_cameras_given_as_tuples(ball, homogeneous):
    own = refshare.render(homogeneous, ball, light=LIGHT)
    assert np.array_equal(refshare.render(homogeneous, ball, light=LIGHT, camera=ball.camera), own)
    assert np.array_equal(refshare.render(homogeneous, ball, light=LIGHT, view=[0, 0, 2]), own)
    # A pinhole far along +z sees (nearly) the orthographic view directions.
    far = refshare.render(homogeneous, ball, light=LIGHT, camera=("perspective", [0.5, 0.5, 1e6]))
    assert np.abs(far - own).max() <= 1e-4 * own.max()
    tilted = refshare.render(homogeneous, ball, light=LIGHT, view=[0.3, 0.0, 0.954])
    assert not np.array_equal(tilted, own)
    with pytest.raises(refshare.RefshareError, match="not both"):
        refshare.render(homogeneous, ball, light=LIGHT, view=[0, 0, 1], camera=ball.camera)
    with pytest.raises(refshare.RefshareError, match="is not \"orthographic\""):
        refshare.render(homogeneous, ball, light=LIGHT, camera=("fisheye", [0, 0, 1]))
