"""What the fuzzing campaign (tests/test_fuzz.py) found, kept as regular tests.

Each test names the input the fuzzer drew and the failure it had: every one
was an internal error (exit 70) or a crash where a one-line refusal belongs.
"""

from __future__ import annotations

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
