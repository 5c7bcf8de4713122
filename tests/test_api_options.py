"""Arguments of simulate / ensemble that change what is run or kept: each one
checked against a run that does the same by another route."""

import math

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError, _engine

Y0 = np.array([0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.0, 0.3, -0.1])


def states(sim):
    return np.concatenate([sim.theta_unwrapped, sim.mu, sim.dmu], axis=1)


def test_record_every_keeps_every_kth_state():
    full = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record="all", window=None)
    for every in (1, 3, 7):
        sim = gm.simulate(
            "horse", 1.5, t_end=20.0, init=Y0, record="all", record_every=every, window=None
        )
        np.testing.assert_array_equal(sim.t, full.t[::every])
        np.testing.assert_array_equal(states(sim), states(full)[::every])
    assert len(sim.t) == 2000 // 7 + 1 and sim.t[1] - sim.t[0] == pytest.approx(0.07)


def test_record_span_keeps_the_last_time_units():
    full = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record="all", window=None)
    sim = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record=2.5, window=None)
    assert len(sim.t) == 251
    assert sim.t[0] == pytest.approx(17.5) and sim.t[-1] == pytest.approx(20.0)
    np.testing.assert_array_equal(states(sim), states(full)[-251:])
    win = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, window=4.0)  # record="window"
    np.testing.assert_array_equal(states(win), states(full)[-401:])
    none = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record="none", window=4.0)
    assert len(none.t) == 0
    np.testing.assert_array_equal(none.final_state, full.final_state)


HUGE = [[1e200] * 3] * 4


def test_a_failed_run_is_a_status_and_throw_raises():
    sim = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, coupling=HUGE)
    assert (sim.status, sim.success) == ("non-finite", False)
    assert sim.message.startswith("the state went non-finite at t = ")
    assert not np.isfinite(sim.final_state).all()
    assert sim.to_dict()["status"] == "non-finite"
    ok = gm.simulate("horse", 1.5, t_end=10.0, window=5.0)
    assert (ok.status, ok.success, ok.message) == ("ok", True, "integrated to t = 10")
    with pytest.raises(gm.IntegrationError, match="trajectory 0 went non-finite"):
        gm.simulate("horse", 1.5, t_end=10.0, window=5.0, coupling=HUGE, throw=True)
    huge = gm.Params.preset("horse", n=HUGE)
    ens = gm.ensemble([gm.Params(), huge, gm.Params()], 1.5, n=3, t_end=10.0, window=5.0)
    assert [ens[j].status for j in range(3)] == ["ok", "non-finite", "ok"]
    assert list(ens.statuses) == ["ok", "non-finite", "ok"]
    assert (ens.status, ens.success) == ("non-finite", False)
    assert ens.message.startswith("trajectory 1 went non-finite") and "1 of 3 failed" in ens.message
    d = ens.to_dict()
    assert (d["status"], d["n_failed"], d["complete"]) == ("non-finite", 1, True)
    summary = gm.ensemble([gm.Params(), huge], 1.5, n=2, t_end=10.0, window=5.0, keep="summary")
    assert (summary.status, summary.n_failed, summary.success) == ("non-finite", 1, False)
    assert summary.to_dict()["message"] == "1 of 2 trajectories went non-finite"
    fine = gm.ensemble("horse", 1.5, n=2, t_end=10.0, window=5.0)
    assert (fine.status, fine.success, list(fine.statuses)) == ("ok", True, ["ok", "ok"])
    with pytest.raises(gm.IntegrationError, match="trajectory 1 went non-finite"):
        gm.ensemble([gm.Params(), huge], 1.5, n=2, t_end=10.0, window=5.0, throw=True)


@pytest.mark.parametrize("cols", [4, 10])
def test_init_rows_give_each_trajectory_its_start(cols):
    rng = np.random.default_rng(1)
    init = rng.uniform(0, 2 * np.pi, (5, cols))
    if cols == 10:
        init[:, 4:] = rng.uniform(-0.2, 0.2, (5, 6))
    ens = gm.ensemble("camel", 1.5, n=5, t_end=50.0, window=20.0, init=init, record="all")
    for j in range(5):
        one = gm.simulate(
            "camel", 1.5, t_end=50.0, window=20.0, init=init[j], trajectory_id=j, record="all"
        )
        np.testing.assert_array_equal(ens[j].final_state, one.final_state)
        np.testing.assert_array_equal(ens.raw["records"][j, 0, :cols], init[j])
    if cols == 4:
        np.testing.assert_array_equal(ens.raw["records"][:, 0, 4:], 0.0)
    with pytest.raises(ConfigError, match=r"init: shape \(4, 4\) not allowed"):
        gm.ensemble("camel", 1.5, n=5, t_end=10.0, init=init[:4, :4])


def test_coupling_argument_is_the_params_coupling():
    m = np.array(gm.PAPER_COUPLING) * 1.2
    a = gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record="all", window=None, coupling=m)
    b = gm.simulate(gm.Params(n=m), 1.5, t_end=20.0, init=Y0, record="all", window=None)
    np.testing.assert_array_equal(states(a), states(b))
    e = gm.ensemble("horse", 1.5, n=3, t_end=20.0, init=Y0, record="all", coupling=m)
    np.testing.assert_array_equal(e.raw["records"][0], states(a))
    assert not np.array_equal(
        states(a), states(gm.simulate("horse", 1.5, t_end=20.0, init=Y0, record="all", window=None))
    )


def test_seed_range_edges():
    # Seeds are 64-bit: 2**64 - 1 runs (as a Python int or a NumPy integer),
    # 2**64 is refused with the parameter named, never a raw OverflowError.
    top = 2**64 - 1
    a = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, seed=top, sigma=0.1)
    b = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, seed=np.uint64(top), sigma=0.1)
    np.testing.assert_array_equal(a.final_state, b.final_state)
    for bad in (2**64, -1, 1.5, "1"):
        with pytest.raises(
            ConfigError, match=r"seed = .*: allowed an integer 0 <= seed <= 2\*\*64 - 1"
        ):
            gm.simulate("horse", 1.5, t_end=10.0, window=5.0, seed=bad)


@pytest.mark.parametrize("method", ["euler", "heun", "rk4"])
def test_step_limit_is_refused_exactly_at_the_limit(method):
    # The horse's pitch mode (γ_B = 4, k_B = 16) sets the limit for every
    # method; dt equal to it is refused, the largest double below runs.
    limit = _engine.step_limit(method, 4.0, 16.0)
    with pytest.raises(ConfigError, match=rf"dt = {limit}: allowed dt < {limit:.6g}"):
        gm.simulate("horse", 0.5, dt=limit, t_end=10 * limit, window=limit, method=method)
    below = math.nextafter(limit, 0.0)
    sim = gm.simulate("horse", 0.5, dt=below, t_end=10 * below, window=below, method=method)
    assert sim.status == "ok"


def test_status_names_every_engine_code():
    # Each code the engine returns has a name (a failed run's status is readable).
    from gaitmodes.result import STATUS

    huge = gm.Params.preset("horse", n=HUGE)
    ens = gm.ensemble([gm.Params(), huge], 1.5, n=2, t_end=10.0, window=5.0)
    assert set(np.unique(ens.status_codes)) == {0, 1}
    assert [STATUS[int(c)] for c in ens.status_codes] == ["ok", "non-finite"]
    # The engine's names are outcomes of the one vocabulary.
    assert set(STATUS.values()) <= set(gm.outcome.STATUSES)
    assert list(ens.to_xarray()["status"].values) == [0, 1]
