"""refshare.transfer / Transfer.relight against the sampled render, the CLI's transfer files, and
refshare.render's converged default under an environment map."""

import numpy as np
import pytest

import refshare
from conftest import read_exr


def rel_rms(a, b):
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2)))


@pytest.fixture(scope="module")
def soft_sky(cli, tmp_path_factory):
    """A soft sky (a large dim sun): band-limited enough for SH order 8 on a diffuse model."""
    path = tmp_path_factory.mktemp("sky") / "soft.exr"
    cli("sky", "--height", "32", "--sun-radius", "12", "--sun-radiance", "8", "--out", path)
    return path


@pytest.fixture(scope="module")
def lambertian(ball):
    return refshare.fit(ball, "lambertian", k=5, seed=1)


def test_a_relit_transfer_matches_the_converged_sampled_render(ball, lambertian, soft_sky):
    t = refshare.transfer(lambertian, ball)
    assert (t.width, t.height, t.order, t.directions) == (ball.width, ball.height, 8, 4096)
    relit = t.relight(soft_sky, rotate=30.0)
    assert relit.shape == (ball.height, ball.width, 3) and relit.dtype == np.float32
    sampled = refshare.render(lambertian, ball, envmap=soft_sky, rotate=30.0, noise=0.003, samples=16384)
    err = rel_rms(relit[ball.mask], sampled[ball.mask])
    # Measured 0.0036 (0.0069 with the sampler before the stratified one; the sampled render's
    # noise, at most 0.3 %, is in it).
    print(f"transfer vs converged sampled render: {err:.4f}")
    assert err <= 0.02, f"transfer vs converged sampled render: {err:.4f}"
    # A rotation is not a no-op: the sun moves.
    assert rel_rms(t.relight(soft_sky)[ball.mask], relit[ball.mask]) > 0.05


def test_transfer_files_are_the_clis(ball, lambertian, soft_sky, cli, tmp_path):
    model = tmp_path / "m.rsm"
    lambertian.save(model)
    from_cli = tmp_path / "cli.rst"
    cli("transfer", "--model", model, "--capture", ball.source, "--directions", "1024", "--out", from_cli)
    ours = refshare.transfer(lambertian, ball, directions=1024)
    assert np.array_equal(refshare.load_transfer(from_cli).relight(soft_sky, 45.0), ours.relight(soft_sky, 45.0))
    saved = tmp_path / "py.rst"
    ours.save(saved)
    with pytest.raises(refshare.RefshareError, match="already exists"):
        ours.save(saved)
    relit = tmp_path / "relit.exr"
    cli("relight", "--transfer", saved, "--envmap", soft_sky, "--rotate", "45", "--out", relit)
    assert np.array_equal(read_exr(relit), ours.relight(soft_sky, 45.0))
    with pytest.raises(refshare.RefshareError, match="not a transfer"):
        refshare.load_transfer(model)


def test_transfer_settings_and_maps_are_checked(ball, lambertian, soft_sky, tmp_path):
    with pytest.raises(refshare.RefshareError, match="order=17"):
        refshare.transfer(lambertian, ball, order=17)
    with pytest.raises(refshare.RefshareError, match="directions=10"):
        refshare.transfer(lambertian, ball, directions=10)
    t = refshare.transfer(lambertian, ball, order=2, directions=256)
    with pytest.raises(refshare.RefshareError, match="missing.exr"):
        t.relight(tmp_path / "missing.exr")
    with pytest.raises(refshare.RefshareError, match="rotate"):
        t.relight(soft_sky, rotate=float("nan"))


def test_render_under_a_map_converges_by_default(ball, lambertian, soft_sky):
    reference = refshare.render(lambertian, ball, envmap=soft_sky, noise=0, samples=4096, seed=7)[ball.mask]
    default = refshare.render(lambertian, ball, envmap=soft_sky)[ball.mask]
    fixed16 = refshare.render(lambertian, ball, envmap=soft_sky, noise=0, samples=16)[ball.mask]
    # The default samples to 1 % estimated noise or 1024 per pixel. Measured with the stratified
    # sampler: 0.0098, against 0.0124 for 64 fixed samples (so 16 fixed ones carry about 2.5 %);
    # the reference's own noise, about 1/8 of a 64-sample render's, is in each.
    assert rel_rms(default, reference) < 0.013
    assert rel_rms(default, reference) < 0.6 * rel_rms(fixed16, reference)
    with pytest.raises(refshare.RefshareError, match="noise"):
        refshare.render(lambertian, ball, envmap=soft_sky, noise=-1)
