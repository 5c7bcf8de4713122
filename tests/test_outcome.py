"""One shape of result: status / success / message from one vocabulary, to_dict(), to_xarray()."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes.outcome import STATUSES, Outcome, worst
from gaitmodes.result import STATUS


def shape_of_result(r: object, *, xarray: bool) -> dict:
    """The checks every result passes; returns its dict."""
    assert isinstance(r, Outcome)
    assert r.status in STATUSES
    assert r.success is STATUSES[r.status].success
    assert isinstance(r.message, str) and r.message and "\n" not in r.message
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)  # JSON-ready: no NaN, no NumPy values
    assert json.loads(text) == d
    if xarray:
        ds = r.to_xarray()
        assert ds.sizes and all(n > 0 for n in ds.sizes.values()), ds
    return d


def test_the_vocabulary_is_one_and_ordered() -> None:
    assert set(STATUS.values()) <= set(STATUSES)  # the engine's names are from it
    assert [s for s, e in STATUSES.items() if e.success] == ["ok", "fell", "out-of-range"]
    assert worst([]) == "ok" and worst(["ok", "fell"]) == "fell"
    assert worst(["ok", "non-finite", "out-of-range"]) == "non-finite"
    assert worst(["budget", "non-finite"]) == "budget"
    with pytest.raises(AssertionError, match="unknown status"):
        worst(["okay"])


def test_every_model_result_has_one_shape() -> None:
    sim = gm.simulate("horse", 1.5, t_end=50.0, window=20.0)
    d = shape_of_result(sim, xarray=True)
    assert (d["status"], d["success"]) == ("ok", True)
    ens = gm.ensemble("horse", 1.5, n=3, t_end=50.0, window=20.0)
    assert shape_of_result(ens, xarray=True)["n"] == 3
    tally = gm.ensemble("horse", 1.5, n=3, t_end=50.0, window=20.0, keep="summary")
    assert shape_of_result(tally, xarray=True) == ens.to_dict()
    np.testing.assert_array_equal(tally.to_xarray()["gait"], ens.to_xarray()["gait"])
    o = gm.orbit("horse", 1.5, gait="trot", steps=200)
    assert shape_of_result(o, xarray=True)["status"] == "ok"
    none = gm.orbit("horse", 0.2)
    assert shape_of_result(none, xarray=False)["status"] == "no-convergence"
    c = gm.continuation("horse", param_range=(1.45, 1.55), gaits=("trot",), steps=100, switch=False)
    assert shape_of_result(c, xarray=True)["status"] == "ok"
    for b in c.branches:
        shape_of_result(b, xarray=False)
        assert b.status == "ok" and "reached the end of the range" in b.message
    for x in c.bifurcations:
        assert x.status in STATUSES and x.to_dict()["status"] == x.status
    [ramp] = gm.hysteresis("horse", rate=5e-3, width=40.0, step=20.0)
    d = shape_of_result(ramp, xarray=True)
    assert [t["from"] for t in d["transitions"]] == list(ramp.to_xarray()["transition_from"].values)
    curves = gm.bifurcation_curves(
        "horse", omega_range=(2.0, 2.6), gaits=("trot",), steps=100, max_points=6
    )
    d = shape_of_result(curves, xarray=True)
    for c in curves.curves:
        assert len(c.end_statuses) == 2 and c.status == worst(c.end_statuses)
        assert c.to_dict()["delta_gamma"] == c.second


def test_a_failed_outcome_is_a_status_not_an_exception_and_throw_raises() -> None:
    huge = [[1e200] * 3] * 4
    sim = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, coupling=huge)
    assert (sim.status, sim.success) == ("non-finite", False)
    [ramp] = gm.hysteresis("horse", rate=5e-2, width=4.0, step=2.0, coupling=huge)
    assert (ramp.status, ramp.to_dict()["success"]) == ("non-finite", False)
    with pytest.raises(gm.IntegrationError):
        gm.simulate("horse", 1.5, t_end=10.0, window=5.0, coupling=huge, throw=True)
    with pytest.raises(gm.ConvergenceError):
        gm.orbit("horse", 0.2, throw=True)


def test_the_robots_results_have_the_same_shape() -> None:
    pytest.importorskip("mujoco")
    from gaitmodes import robot

    r = robot.run("horse", 1.5, t_end=10.0, body="model")
    d = shape_of_result(r, xarray=True)
    assert d["status"] in ("ok", "fell") and "mode_rms" in d and "mode_amplitude" not in d
    with pytest.warns(DeprecationWarning, match="mode_rms"):
        assert r.mode_amplitude == r.mode_rms
    ramp = robot.ramp("horse", omega_range=(1.5, 2.0), rate=0.1, width=4.0, step=2.0, body="model")
    assert shape_of_result(ramp, xarray=True)["status"] == ramp.run.status


def test_throw_is_a_bool() -> None:
    for call in (
        lambda: gm.orbit("horse", 1.5, throw="yes"),
        lambda: gm.simulate("horse", 1.5, t_end=1.0, throw=1),
        lambda: gm.ensemble("horse", 1.5, n=2, t_end=1.0, throw=None),
    ):
        with pytest.raises(gm.ConfigError, match=r"^throw = .*: allowed True or False$"):
            call()
