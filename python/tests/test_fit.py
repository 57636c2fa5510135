"""refshare.fit: every kind, the progress callback, auto, input choice and the errors."""

import numpy as np
import pytest

import refshare

# Small settings so that every kind fits the 80x80 ball in a few seconds.
QUICK = {
    "homogeneous": {"centres": 60},
    "spatial": {"centres": 60},
    "albedo": {"centres": 60},
    "dichromatic": {"centres": 60},
    "single-image": {"centres": 60},
    "lafortune": {"lobes": 1},
}


@pytest.mark.parametrize("kind", refshare.kinds())
def test_every_kind_fits_and_predicts_better_than_black(ball, kind):
    model = refshare.fit(ball, kind, k=5, seed=1, **QUICK.get(kind, {}))
    assert model.kind == kind
    report = refshare.evaluate(model, ball)
    # Relative RMS 1 is what an all-black prediction scores.
    assert 0 < report["relative_rms"] < 1, report["relative_rms"]
    assert model.report["samples"]["kept"] > 1000


def test_progress_reports_stages_and_growing_rounds(ball):
    events = []
    refshare.fit(ball, "spatial", k=5, centres=200, progress=events.append)
    assert events[0] == {"stage": "extracting samples"}
    rounds = [e for e in events if "round" in e]
    centres = [e["centres"] for e in rounds]
    assert len(rounds) >= 2 and centres == sorted(centres) and centres[-1] <= 200


def test_an_exception_in_the_callback_stops_at_the_fit(ball):
    def fail(_event):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        refshare.fit(ball, "homogeneous", k=5, centres=50, progress=fail)


def test_auto_reports_its_table_and_records_the_chosen_kind(ball):
    model = refshare.fit(ball, k=4, seed=1)
    table = model.report["auto"]
    assert table[0].startswith("auto:") and any("<- chosen" in line for line in table)
    assert model.provenance["settings"]["kind"] == model.kind


def test_inputs_by_name_are_recorded(ball):
    names = ball.names[:4]
    model = refshare.fit(ball, "lambertian", inputs=names)
    assert model.provenance["inputs"] == names
    assert model.provenance["capture_size"] == [80, 80]


def test_errors_carry_the_cli_messages(ball, cli, tmp_path):
    cases = [
        ({"model": "homogeneous", "k": 5, "bogus": 1}, ["--model", "homogeneous", "--k", "5", "--set", "bogus=1"]),
        ({"model": "spatial", "k": 5, "m_w": -1.0}, ["--model", "spatial", "--k", "5", "--set", "m_w=-1"]),
        ({"model": "homogeneous", "k": 99}, ["--model", "homogeneous", "--k", "99"]),
    ]
    for kwargs, flags in cases:
        with pytest.raises(refshare.RefshareError) as raised:
            refshare.fit(ball, **kwargs)
        done = cli("fit", "--capture", ball.source, *flags, "--out", tmp_path / "m.rsm", check=False)
        message = str(raised.value)
        # The CLI names its flag (--k, --m-w) where Python names its argument (k, m_w), and a
        # `--set` key where Python names the setting (its keyword).
        setting, _, rest = message.partition(": ")
        cli_words = f"--{setting.replace('_', '-')}: {rest}" if setting.isidentifier() else message
        cli_words = cli_words.replace("setting `bogus`", "--set bogus").replace("its settings:", "its --set keys:")
        assert cli_words in done.stderr, (message, done.stderr)


def test_unknown_input_and_kind_are_errors(ball):
    with pytest.raises(refshare.RefshareError, match="no image `nope.png`"):
        refshare.fit(ball, "lambertian", inputs=["nope.png"])
    with pytest.raises(refshare.RefshareError, match="spatail"):
        refshare.fit(ball, "spatail", k=3)
    with pytest.raises(refshare.RefshareError, match="chooses its own settings"):
        refshare.fit(ball, "auto", k=3, centres=10)


def test_the_same_seed_gives_the_same_model_bytes(ball):
    a = refshare.fit(ball, "spatial", k=5, centres=80, seed=3)
    b = refshare.fit(ball, "spatial", k=5, centres=80, seed=3)
    assert a.to_bytes() == b.to_bytes()
    assert np.array_equal(refshare.render(a, ball), refshare.render(b, ball))


def test_the_gil_is_released_while_fitting(ball):
    import threading

    worker = threading.Thread(target=lambda: refshare.fit(ball, "spatial", k=8, centres=600, seed=4))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1  # runs only while the fit does not hold the GIL
    worker.join()
    assert ticks > 10_000, ticks


def test_a_setting_the_kind_does_not_take_is_named_as_a_keyword_not_a_flag(ball):
    with pytest.raises(refshare.RefshareError) as e:
        refshare.fit(ball, model="spatial", k=5, lobes=3)
    text = str(e.value)
    assert "lobes" in text and "centres" in text and "--" not in text, text
