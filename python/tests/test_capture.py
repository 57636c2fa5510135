"""refshare.load_capture and refshare.geometry: arrays against independent readings of the files."""

import numpy as np
import pytest

import refshare
from conftest import BALL


def test_capture_arrays_have_the_documented_shapes(ball):
    h, w = ball.height, ball.width
    assert (h, w) == (80, 80) and len(ball) == 8
    assert ball.images.shape == (8, h, w, 3) and ball.images.dtype == np.float32
    assert ball.mask.shape == (h, w) and ball.mask.dtype == bool
    assert ball.normals.shape == ball.positions.shape == (h, w, 3)
    assert ball.surface.shape == (h, w, 2)
    assert ball.camera == ("orthographic", [0.0, 0.0, 1.0])
    assert ball.roles == ["unmarked"] * 8


def test_names_and_lights_are_the_text_files_rows(ball):
    names = (BALL / "filenames.txt").read_text().split()
    rows = np.loadtxt(BALL / "light_directions.txt")
    assert ball.names == names
    for (kind, xyz, _), row in zip(ball.lights, rows):
        assert kind == "directional"
        np.testing.assert_allclose(xyz, row / np.linalg.norm(row), atol=1e-12)


def test_normals_are_unit_inside_the_mask_and_surface_is_the_image_plane(ball):
    n = ball.normals[ball.mask].astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-3)
    h, w = ball.height, ball.width
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    np.testing.assert_allclose(ball.surface[..., 0], (cols + 0.5) / w, atol=1e-6)
    np.testing.assert_allclose(ball.surface[..., 1], 1 - (rows + 0.5) / h, atol=1e-6)


def test_images_are_the_photographs_over_their_light_intensity(ball):
    mi = pytest.importorskip("mitsuba")
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    intensity = np.loadtxt(BALL / "light_intensities.txt")
    for i in (0, 5):
        codes = np.array(mi.Bitmap(str(BALL / ball.names[i])), dtype=np.float64)[:, :, :3]
        expected = codes / 65535.0 / intensity[i]
        inside = ball.mask
        np.testing.assert_allclose(ball.images[i][inside], expected[inside], rtol=1e-5, atol=1e-7)


def test_a_bad_directory_raises_the_cli_message(cli, tmp_path):
    with pytest.raises(refshare.RefshareError) as raised:
        refshare.load_capture(tmp_path / "missing")
    done = cli("render", "--model", "x.rsm", "--capture", tmp_path / "missing", "--out", tmp_path / "r.exr", check=False)
    assert done.returncode == 1
    # The CLI loads the model before the capture: compare with a capture-only command instead.
    done = cli("capture", "new", "--from", tmp_path / "missing", "--k", "3", "--out", tmp_path / "c", check=False)
    assert str(raised.value) in done.stderr, (str(raised.value), done.stderr)


def test_geometry_builds_an_image_plane_capture():
    normals = np.zeros((4, 6, 3), np.float32)
    normals[1:3, 2:5] = [0.0, 0.0, 1.0]
    g = refshare.geometry(normals)
    assert (g.height, g.width, len(g)) == (4, 6, 0)
    assert g.mask.sum() == 6 and g.mask[1, 2] and not g.mask[0, 0]
    with pytest.raises(refshare.RefshareError, match="normals must be"):
        refshare.geometry(np.zeros((4, 6, 2)), mask=np.ones((4, 6), bool))


def _mean_angle(a, b, mask):
    ok = mask & np.any(a != 0, axis=-1)
    cos = np.clip(np.sum(a[ok] * b[ok], axis=-1), -1.0, 1.0)
    return float(np.degrees(np.arccos(cos)).mean())


def test_photometric_stereo_recovers_the_ball_and_robust_beats_least_squares(ball):
    robust = refshare.photometric_stereo(ball, images="all")
    ls = refshare.photometric_stereo(ball, images="all", method="least-squares")
    assert robust["normals"].shape == (ball.height, ball.width, 3) and robust["albedo"].shape == ball.mask.shape
    n = robust["normals"][ball.mask & np.any(robust["normals"] != 0, axis=-1)]
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-5)
    e_robust, e_ls = (_mean_angle(r["normals"], ball.normals, ball.mask) for r in (robust, ls))
    # The 8 vendored photos of the DiLiGenT ball: highlights pull least squares off.
    assert e_robust < e_ls and e_robust < 5.0, (e_robust, e_ls)


def test_with_stereo_normals_gives_a_capture_to_fit_and_refuses_bad_images(ball):
    est = refshare.with_stereo_normals(ball, images=[0, 1, 2, 3, 4])
    assert est.mask.sum() <= ball.mask.sum() and not np.array_equal(est.normals, ball.normals)
    model = refshare.fit(est, model="lambertian", inputs=est.names[:5])
    assert model.kind == "lambertian"
    with pytest.raises(refshare.RefshareError, match="no input images"):
        refshare.photometric_stereo(ball)
    with pytest.raises(refshare.RefshareError, match="out of range"):
        refshare.photometric_stereo(ball, images=[0, 1, 99])
    with pytest.raises(refshare.RefshareError, match="method"):
        refshare.photometric_stereo(ball, images="all", method="magic")


def test_dir_shows_only_the_api():
    assert dir(refshare) == sorted(refshare.__all__)
    for helper in ("np", "json", "os", "Callable", "Optional"):
        assert helper not in dir(refshare)


MYPY_OK = """
import refshare
cap: refshare.Capture = refshare.load_capture("x")
w: int = cap.width
names: list[str] = cap.names
model: refshare.Model = refshare.load_model("m.rsm")
kind: str = model.kind
report = refshare.evaluate(model, cap)
error: float = report["relative_rms"] + report["images"][0]["psnr"]
inputs: list[str] = model.provenance["inputs"]
fit = model.report
rounds: int = fit["rounds"] if fit is not None else 0
views: refshare.Views = refshare.load_views("y")
view_names: list[str] = views.names
one: refshare.Capture = views.capture(view_names[0])
pooled: float = refshare.evaluate(model, views)["relative_rms"]
"""


def _mypy(tmp_path, source):
    mypy = pytest.importorskip("mypy.api", reason="mypy is not installed (scripts/setup-python.sh installs it)")
    path = tmp_path / "example.py"
    path.write_text(source)
    out, err, status = mypy.run(["--strict", "--no-incremental", str(path)])
    return status, out + err


def test_the_stubs_type_check_attributes_and_catch_a_misspelt_one(tmp_path):
    status, text = _mypy(tmp_path, MYPY_OK)
    assert status == 0, text
    status, text = _mypy(tmp_path, MYPY_OK + "h: int = cap.heigth\n")
    assert status != 0 and "heigth" in text, text
    status, text = _mypy(tmp_path, MYPY_OK + "t: int = views.triangels\n")
    assert status != 0 and "triangels" in text, text
    # The reports are typed dicts: a misspelt key is caught too.
    status, text = _mypy(tmp_path, MYPY_OK + 'e: float = report["relative_rsm"]\n')
    assert status != 0 and "relative_rsm" in text, text


def _cli_default(cli, command, flag):
    """The `[default: X]` that `refshare COMMAND --help` prints for FLAG."""
    text = cli(command, "--help").stdout
    block = text[text.index(f"      {flag} ") :]
    block = block[: block.find("\n      --", 1)]
    return block[block.index("[default: ") + len("[default: ") : block.index("]", block.index("[default: "))]


def test_python_defaults_are_the_command_lines(cli):
    import inspect

    pairs = [
        (refshare.render, "samples", "render", "--samples"),
        (refshare.render, "noise", "render", "--noise"),
        (refshare.render, "rotate", "render", "--rotate"),
        (refshare.render, "seed", "render", "--seed"),
        (refshare.transfer, "order", "transfer", "--order"),
        (refshare.transfer, "directions", "transfer", "--directions"),
        (refshare.fit, "seed", "fit", "--seed"),
        (refshare.fit, "model", "fit", "--model"),
    ]
    for function, name, command, flag in pairs:
        ours = inspect.signature(function).parameters[name].default
        theirs = _cli_default(cli, command, flag)
        same = ours == theirs if isinstance(ours, str) else float(ours) == float(theirs)
        assert same, f"{function.__name__}({name}={ours!r}) but `refshare {command} {flag}` defaults to {theirs}"


def test_with_chosen_normals_scores_every_candidate_and_names_bad_ones(ball):
    # 8 vendored ball photos, 6 of them shaping and judging the normals: 5 folds of 4 or 5.
    est, report = refshare.with_chosen_normals(ball, images=[0, 1, 2, 3, 4, 5])
    assert report[0].startswith("normals chosen over 5 folds"), report
    assert len(report) == 3 and sum("<- chosen" in line for line in report) == 1, report
    assert est.mask.sum() <= ball.mask.sum()
    assert _mean_angle(est.normals, ball.normals, est.mask) < 10.0
    with pytest.raises(refshare.RefshareError, match="lsq"):
        refshare.with_chosen_normals(ball, images=[0, 1, 2, 3], candidates=["robust", "lsq"])
    # The ball's true normals against photometric stereo from the same photos: the true ones
    # predict better and are kept as they were.
    est, report = refshare.with_chosen_normals(ball, images=[0, 1, 2, 3, 4, 5], candidates=["given", "robust"])
    assert "given normals" in report[1] and "<- chosen" in report[1] and len(report) == 3, report
    np.testing.assert_array_equal(est.normals[est.mask], ball.normals[est.mask])
