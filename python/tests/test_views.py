"""Multi-view captures from Python: `load_views`, a view rendered under a light and a map with the
mesh's shadows, and a view's SH transfer, against the command line and the converged sampled
render. The capture is refshare's synthetic S3 (a crater mesh, written by `refshare synth`)."""

import json

import numpy as np
import pytest

import refshare

from conftest import BALL, read_exr


def rel_rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


@pytest.fixture(scope="module")
def s3(cli, tmp_path_factory):
    """S3 at 32², one input and one held-out view, and a per-texel Lambertian fitted to it."""
    d = tmp_path_factory.mktemp("s3")
    cap = d / "s3"
    cli("synth", "--scene", "s3", "--out", cap, "--size", 32, "--views", 1, "--heldout-views", 1,
        "--lights", 4, "--test-lights", 1)
    model = d / "m.rsm"
    cli("fit", "--capture", cap, "--model", "lambertian", "--out", model)
    sky = d / "soft.exr"
    cli("sky", "--height", "32", "--sun-radius", "12", "--sun-radiance", "8", "--out", sky)
    return cap, refshare.load_views(cap), refshare.load_model(model), sky


def test_views_name_their_views_and_give_each_as_a_capture(s3):
    cap, views, _, _ = s3
    assert views.names == ["v00", "v01"] and len(views) == 2 and views.triangles > 100
    assert views.source == str(cap) and "2 views" in repr(views)
    one = views.capture("v01")
    assert (one.width, one.height) == (32, 32) and one.camera[0] == "perspective"
    assert all(n.startswith("v01/") for n in one.names)
    with pytest.raises(refshare.RefshareError, match="no view called v9.*v00, v01"):
        views.capture("v9")
    with pytest.raises(refshare.RefshareError, match="nope"):
        refshare.load_views(cap / "nope")
    # Each reader says which kind it found, and the functions for one view refuse all views.
    with pytest.raises(refshare.RefshareError, match="single-view capture.*multi-view"):
        refshare.load_views(BALL)
    with pytest.raises(refshare.RefshareError, match="multi-view.*load_views"):
        refshare.load_capture(cap)
    with pytest.raises(refshare.RefshareError, match="is a multi-view capture.*capture\\(name\\)"):
        refshare.photometric_stereo(views)


def test_a_view_renders_as_the_command_line_renders_it(s3, cli, tmp_path):
    cap, views, model, sky = s3
    path = cap.parent / "m.rsm"
    out = tmp_path / "env.exr"
    cli("render", "--model", path, "--capture", cap, "--view-of", "v01", "--envmap", sky,
        "--method", "sampled", "--noise", 0, "--samples", 32, "--seed", 3, "--out", out)
    ours = refshare.render(model, views, view_of="v01", envmap=sky, noise=0, samples=32, seed=3)
    assert np.array_equal(ours, read_exr(out))
    out = tmp_path / "light.exr"
    cli("render", "--model", path, "--capture", cap, "--view-of", "v01", "--light", "dir:0.3,0.2,0.93",
        "--out", out)
    ours = refshare.render(model, views, [0.3, 0.2, 0.93], view_of="v01")
    assert np.array_equal(ours, read_exr(out))
    # The mesh shadows the view: the crater's inner wall is darker than the same pixels rendered
    # as a plain capture (no occluder for a perspective view's cast geometry).
    grazing = [0.9, 0.0, 0.2]
    shadowed = refshare.render(model, views, grazing, view_of="v01")
    plain = refshare.render(model, views.capture("v01"), grazing, shadows=False)
    assert shadowed.sum() < 0.9 * plain.sum()  # 0.70 when written
    with pytest.raises(refshare.RefshareError, match="view_of"):
        refshare.render(model, views.capture("v01"), grazing, view_of="v01")
    with pytest.raises(refshare.RefshareError, match="camera"):
        refshare.render(model, views, grazing, view=[0, 0, 1])


def test_a_views_relit_transfer_matches_its_converged_sampled_render(s3):
    _, views, model, sky = s3
    t = refshare.transfer(model, views, view_of="v01", order=8, directions=4096)
    assert (t.width, t.height, t.shadows) == (32, 32, True)
    relit = t.relight(sky, rotate=40.0)
    sampled = refshare.render(model, views, view_of="v01", envmap=sky, rotate=40.0, noise=0.004, samples=16384)
    mask = views.capture("v01").mask
    assert rel_rms(relit[mask], sampled[mask]) < 0.02
    # Without the mesh's visibility the transfer is far from it: the shadows are in the test.
    unshadowed = refshare.transfer(model, views, view_of="v01", shadows=False).relight(sky, rotate=40.0)
    assert rel_rms(unshadowed[mask], sampled[mask]) > 0.05


def test_views_fit_and_score_as_the_command_line_does(s3, cli):
    cap, views, model, _ = s3
    # The same inputs (those marked), kind and settings as `refshare fit` above: the same model,
    # so the same images; scored on the held-out images as `refshare eval --json` scores it.
    ours = refshare.fit(views, "lambertian")
    assert ours.provenance["inputs"] == model.provenance["inputs"]
    light = [0.3, 0.2, 0.93]
    for name in views.names:
        assert np.array_equal(refshare.render(ours, views, light, view_of=name),
                              refshare.render(model, views, light, view_of=name))
    report = refshare.evaluate(ours, views)
    from_cli = json.loads(cli("eval", "--model", cap.parent / "m.rsm", "--capture", cap, "--json").stdout)
    assert report["relative_rms"] == pytest.approx(from_cli["report"]["relative_rms"], rel=1e-12)
    assert [r["name"] for r in report["images"]] == [r["name"] for r in from_cli["report"]["images"]]
    one = refshare.evaluate(ours, views, images=[report["images"][0]["name"]])
    assert len(one["images"]) == 1
    picked = refshare.fit(views, "lambertian", inputs=model.provenance["inputs"][:2])
    assert picked.provenance["inputs"] == model.provenance["inputs"][:2]
    auto = refshare.fit(views)  # the mesh's candidates, validated over the input images
    assert auto.report is not None and len(auto.report["auto"] or []) > 1 and auto.kind in refshare.kinds()
    with pytest.raises(refshare.RefshareError, match="k: not available for multi-view"):
        refshare.fit(views, "lambertian", k=2)
    with pytest.raises(refshare.RefshareError, match="cast_shadows: not for a multi-view"):
        refshare.fit(views, "lambertian", cast_shadows=True)
    with pytest.raises(refshare.RefshareError, match="inputs: no image called v00/nope.exr.*paths like"):
        refshare.fit(views, "lambertian", inputs=["v00/nope.exr"])
    with pytest.raises(refshare.RefshareError, match="images: .*named"):
        refshare.evaluate(ours, views, images=[0])


def test_load_and_every_path_taking_function_tell_the_two_kinds_apart(s3):
    cap, views, model, _ = s3
    assert isinstance(refshare.load(cap), refshare.Views)
    assert isinstance(refshare.load(BALL), refshare.Capture)
    with pytest.raises(refshare.RefshareError, match="nope"):
        refshare.load(cap / "nope")
    # A path to a multi-view folder is read as one, as the command line reads it.
    by_path = refshare.evaluate(model, cap)
    assert by_path["relative_rms"] == refshare.evaluate(model, views)["relative_rms"]
    fitted = refshare.fit(cap, "lambertian")
    assert fitted.kind == "lambertian"
    assert np.array_equal(refshare.render(model, cap, view_of="v01"), refshare.render(model, views, view_of="v01"))
