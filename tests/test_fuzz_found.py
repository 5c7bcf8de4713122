"""What the fuzzing campaign (tests/test_fuzz.py) found, kept as regular tests.

Each test names the input the fuzzer drew and the failure it had: every one
was an internal error (exit 70) or a crash where a one-line refusal belongs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.cli import main


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.mark.parametrize("command", [["simulate"], ["ensemble", "--n", "8"]])
def test_a_window_of_1e308_is_refused_not_an_overflow(command):
    # Was: OverflowError (round(inf)) and exit 70.
    r = cli(*command, "--t-end", 20, "--window", "1e308")
    assert r.exit_code == 2, r.stderr
    assert (
        r.stderr.startswith("error: --window = 1e+308: allowed") and len(r.stderr.splitlines()) == 1
    )


def test_a_sweep_spec_of_t_end_1e308_is_refused_naming_t_end():
    # Was: OverflowError from the spec's run check.
    text = "[grid]\nomega = [0.7, 1.5]\n[run]\nseeds = 2\nt_end = 1e308\nwindow = 10\n"
    with pytest.raises(
        gm.ConfigError, match=r"run\.t_end = 1e\+308: allowed t_end / dt <= 2\*\*53"
    ):
        gm.load_spec(text)


def test_a_state_file_whose_ids_are_not_a_list_is_refused(tmp_path):
    # Was: TypeError (dimensionality mismatch) from the engine.
    gm.simulate("horse", 1.5, t_end=40.0, window=20.0).state.save(tmp_path / "ok.npz")
    with np.load(tmp_path / "ok.npz") as z:
        d = {k: z[k] for k in z.files}
    for ids in (np.zeros((1, 51)), np.array([np.nan]), np.array([-1]), np.array([2**40])):
        d["ids"] = ids
        np.savez(tmp_path / "bad.npz", **d)
        with pytest.raises(gm.ConfigError, match="trajectory id"):
            gm.RunState.load(tmp_path / "bad.npz")


def test_a_hysteresis_dt_of_1e_320_is_refused_naming_dt():
    # Was: OverflowError (round(inf)) and exit 70.
    r = cli("hysteresis", "--rate", 0.05, "--from", 1.0, "--to", 2.0, "--dt", "1e-320")
    assert r.exit_code == 2 and r.stderr.startswith("error: --dt = 1e-320: allowed dt >= ")


def test_a_window_step_of_1e_320_is_refused_before_the_ramp_runs():
    # Was: a hang (4·10³²¹ windows to analyse after the ramp had run).
    import time

    t0 = time.perf_counter()
    r = cli(
        "hysteresis", "--rate", 0.05, "--from", 1.0, "--to", 2.0, "--width", 5, "--step", "1e-320"
    )
    assert r.exit_code == 2, r.stderr
    assert r.stderr == "error: --step = 1e-320: allowed step >= 0.00035 (at most 100000 windows)\n"
    assert time.perf_counter() - t0 < 10


def test_a_loaded_run_with_damaged_segments_is_refused_in_one_line():
    # Was: KeyError 0, IndexError, TypeError from the replay of a mutated run.
    from gaitmodes.explore.session import Session, load

    good = Session().to_dict()
    good["step"] = 100
    for omega in ([{"t": 0}], [[0.0]], [[0.0, 1.5], None], [["a", "b"]], [[1.0, 1.5], [0.0, 2.0]]):
        run = {**good, "segments": [{**good["segments"][0], "omega": omega}]}
        with pytest.raises(gm.ConfigError, match=r"^run: not a valid segment list \("):
            load(run)
    for seg in ([1, 2], "x", None, {"step": 0}):
        with pytest.raises(gm.ConfigError, match="^run"):
            load({**good, "segments": [seg]})


def test_a_field_name_with_a_newline_is_named_in_one_line():
    # Was: the error's text broke over two lines (the name echoed raw).
    from gaitmodes.explore.protocol import parse

    with pytest.raises(ValueError) as e:
        parse('{"type": "advance", "span": 0.01, "\\n": null}')
    assert str(e.value) == "advance.\\n: Extra inputs are not permitted"
    with pytest.raises(ValueError) as e:
        parse(json.dumps({"type": "advance", "span": 1, "x" * 100: 1}))
    assert len(str(e.value)) < 100 and "\n" not in str(e.value)
