"""Checks of a report that both the quick and the full one pass (test_reproduce*.py)."""

import numpy as np
import pytest

from conftest import PAPER_GAITS


def claim(data, cid):
    [c] = [c for c in data["claims"] if c["id"] == cid]
    return c


def check_fig1_gaits(data, euler_orbits):
    """Fig. 1c-h in a report: the paper's gait in every seed, the duty factors the reference's."""
    got = {(c["preset"], c["omega"]): c for c in data["fig1_gaits"]["cases"]}
    assert len(got) == 6
    for (preset, omega), gait in PAPER_GAITS.items():
        c = got[(preset, omega)]
        # The paper's gait, every seed.
        assert c["labels"] == [gait] * data["plan"]["seeds"]
        # The mean duty factor over legs and seeds is the Euler orbit's
        # (reference; a walk and its mirror image have the same mean).
        want = float(np.mean(euler_orbits[preset, omega]["duty_factor"]))
        assert c["duty_factor"]["mean"] == pytest.approx(want, abs=5e-6)


# Transition points along the sweeps: measured (regression). They depend on
# the noise of each seed, and the engine's noise is bit-reproducible, so
# they are exact; the resolution of the analysis windows in ω is rate × step
# (0.025 in the quick report, 0.01 in the full one), a change of the model or
# of the analysis moves them by that or more.
SWEEP_POINTS = {
    "report": {
        "horse": [
            ("up", "walk", "trot", 1.2125),
            ("up", "trot", "bound", 2.45625),
            ("down", "bound", "trot", 1.8),
            ("down", "trot", "walk", 1.0125),
        ],
        "camel": [
            ("up", "walk", "pace", 1.0),
            ("up", "pace", "bound", 2.43125),
            ("down", "bound", "pace", 1.8),
            ("down", "pace", "walk", 0.825),
        ],
    },
    "full_report": {
        "horse": [
            ("up", "walk", "trot", 1.1583333333333),
            ("up", "trot", "bound", 2.4066666666667),
            ("down", "bound", "trot", 1.8658333333333),
            ("down", "trot", "walk", 1.09),
        ],
        "camel": [
            ("up", "walk", "pace", 0.9616666666667),
            ("up", "pace", "bound", 2.39),
            ("down", "bound", "pace", 1.8483333333333),
            ("down", "pace", "walk", 0.87),
        ],
    },
}


def check_sweeps(data, which):
    """Fig. 1i-j in a report: the transitions where they were measured, the loops' widths."""
    seeds = data["plan"]["sweep_seeds"]
    for preset, want in SWEEP_POINTS[which].items():
        s = data["fig1_sweeps"]["presets"][preset]
        got = [(t["direction"], t["from"], t["to"], t["mean"]) for t in s["transitions"]]
        assert [g[:3] for g in got] == [w[:3] for w in want]
        for g, w in zip(got, want, strict=True):
            assert g[3] == pytest.approx(w[3], abs=1e-9), (preset, g)
        assert all(t["n"] == seeds for t in s["transitions"])
        # Each loop's width is its up minus its down transition, seed by seed.
        up = {(t["from"], t["to"]): t for t in s["transitions"] if t["direction"] == "up"}
        for name, loop in s["hysteresis"].items():
            a, b = name.split("/")
            down = next(t for t in s["transitions"] if (t["from"], t["to"]) == (b, a))
            assert loop["mean"] == pytest.approx(up[(a, b)]["mean"] - down["mean"], abs=1e-9)
            assert loop["mean"] > 0  # the loops of Fig. 1i-j open the same way
    # From equal phases without noise the legs never separate.
    s0 = data["sensitivity"]["sweeps"][0]
    assert s0["sigma"] == 0.0 and set(s0["gaits_seen"]) <= {"pronk", "stand", "irregular"}
