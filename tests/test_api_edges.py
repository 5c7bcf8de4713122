"""Edges of the Python API: defaults, chunked and partial ensembles, indexing,
event buffers that are exactly full, failure messages."""

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import _engine


def test_documented_defaults():
    # simulate(): the horse at ω = 1.5 for 10 000 time units (Fig. 1d), Euler
    # at dt = 0.01, random phases of seed 0, the last 300 time units analysed.
    d = gm.simulate()
    e = gm.simulate("horse", 1.5, t_end=10_000.0, dt=0.01, method="euler", seed=0, window=300.0)
    np.testing.assert_array_equal(d.final_state, e.final_state)
    assert d.spec.window_span == (9700.0, 10_000.0) and d.gait.gait == "trot"
    ens = gm.ensemble(t_end=100.0)
    assert len(ens) == 64 and ens.params[0] == gm.Params.preset("horse")
    assert ens.schedules[0] == gm.Schedule.constant(1.5)


def test_ensemble_keeps_its_initial_states():
    ens = gm.ensemble("camel", 1.5, n=5, t_end=10.0, window=5.0, seed=9, first_id=3)
    ids = np.arange(3, 8, dtype=np.uint64)
    np.testing.assert_array_equal(ens.init[:, :4], _engine.initial_phases(9, ids))
    np.testing.assert_array_equal(ens.init[:, 4:], 0.0)


def test_chunked_ensemble_is_the_whole_one_field_by_field():
    kw = dict(n=11, t_end=50.0, window=20.0, seed=4, sigma=0.05, record="window", record_every=5)
    params = [gm.Params.preset("horse" if j % 2 else "camel", sigma=0.05) for j in range(11)]
    whole = gm.ensemble(params, [1.0 + 0.1 * j for j in range(11)], **kw)
    chunked = gm.ensemble(params, [1.0 + 0.1 * j for j in range(11)], chunk=4, **kw)
    assert set(whole.raw) == set(chunked.raw)
    for k, v in whole.raw.items():
        np.testing.assert_array_equal(chunked.raw[k], v, err_msg=k)
    assert chunked.raw["record_time"].shape == (401,)
    assert [chunked.params_of(j) for j in range(11)] == params
    assert [chunked.schedule_of(j).values[0] for j in range(11)] == [
        1.0 + 0.1 * j for j in range(11)
    ]


def test_partial_ensemble_keeps_its_own_runs():
    params = [gm.Params.preset("horse" if j % 2 else "camel") for j in range(10)]
    omegas = [1.0 + 0.1 * j for j in range(10)]

    def stop(done, total):
        if done >= 6:
            raise KeyboardInterrupt

    with pytest.raises(gm.Interrupted) as info:
        gm.ensemble(params, omegas, n=10, t_end=20.0, window=10.0, chunk=3, progress=stop)
    part = info.value.partial
    assert len(part) == 6 and len(part.params) == 6 and len(part.schedules) == 6
    assert [part.schedule_of(j).values[0] for j in range(6)] == omegas[:6]
    np.testing.assert_array_equal(part.init, gm.ensemble(params, omegas, n=10, t_end=20.0).init[:6])
    assert len(part.labels) == 6 and part.summary()["n"] == 6


def test_indexing():
    ens = gm.ensemble("horse", 1.5, n=3, t_end=10.0, window=5.0, first_id=10)
    assert [ens[j].trajectory_id for j in (0, 1, 2, -1, -3)] == [10, 11, 12, 12, 10]
    for j in (3, -4):
        with pytest.raises(IndexError, match=rf"^trajectory {j} out of range for 3 trajectories$"):
            ens[j]


def test_failure_message_names_the_time_the_step_and_the_count():
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ens = gm.ensemble([gm.Params(), huge, huge], 1.5, n=3, t_end=10.0, window=5.0, dt=0.02)
    t = float(ens.raw["fail_time"][1])
    step = round(t / 0.02)
    with pytest.raises(gm.IntegrationError) as info:
        ens.raise_on_failure()
    assert str(info.value) == (
        f"trajectory 1 went non-finite at t = {t:g} (step {step}) with method 'euler', "
        "dt = 0.02; 2 of 3 failed. Reduce dt or check the parameters."
    )
    assert step == 3  # |n|·|μ| overflows on the third step (the Rust tests' reference)


def test_a_ring_exactly_full_loses_nothing():
    # A trot over 100 time units: 16 or 17 events per leg and kind (measured).
    # Rings of 17: every event kept, the analysis window is the whole window.
    # Rings of 16: the buffers with 17 events lost their first, and the
    # window starts at the latest first event among the ones that overflowed.
    kw = dict(t_end=400.0, window=100.0, seed=1, record="none")
    free = gm.simulate("horse", 1.5, **kw)
    counts = np.concatenate([free._ens.raw["n_touchdown"][0], free._ens.raw["n_liftoff"][0]])
    n = int(counts.max())
    assert counts.min() == n - 1  # the premise: some buffers hold one event fewer
    exact = gm.simulate("horse", 1.5, capacity=n, **kw)
    assert exact._ens.analysis_window(0) == (300.0, 400.0)
    assert exact.gait.to_dict() == free.gait.to_dict()
    short = gm.simulate("horse", 1.5, capacity=n - 1, **kw)
    r = short._ens.raw
    firsts = [
        r[kind][0, i, 0]
        for kind in ("touchdown", "liftoff")
        for i in range(4)
        if r[f"n_{kind}"][0, i] > n - 1
    ]
    assert short._ens.analysis_window(0) == (max(firsts), 400.0)
    assert 300.0 < max(firsts) < 310.0


def test_a_one_knot_list_is_a_schedule():
    a = gm.simulate("horse", [(0.0, 1.5)], t_end=20.0, window=10.0)
    b = gm.simulate("horse", 1.5, t_end=20.0, window=10.0)
    np.testing.assert_array_equal(a.final_state, b.final_state)
    ens = gm.ensemble("horse", [(0.0, 1.5), (10.0, 2.0)], n=2, t_end=20.0, window=10.0)
    assert ens.schedules == [gm.Schedule([(0.0, 1.5), (10.0, 2.0)])]


def test_params_as_dict_holds_the_coupling_as_lists():
    d = gm.Params.preset("camel", k_B=15.0).as_dict()
    assert d["n"] == [list(row) for row in gm.PAPER_COUPLING]
    assert isinstance(d["n"][0], list) and d["k_B"] == 15.0 and d["gamma_P"] == 1.8
    assert set(d) == set(gm.Params.field_names())


def test_a_failed_runs_window_ends_at_its_failure_and_the_measures_come_with_the_run():
    # The engine returns each trajectory's analysed window and its gait
    # measures with the run (no second call): a failed run's window ends
    # where it went non-finite.
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ens = gm.ensemble([gm.Params(), huge], 1.5, n=2, t_end=20.0, window=10.0)
    t0, t1 = ens.analysis_windows()
    assert t0.tolist() == [10.0, 10.0]
    assert t1[0] == 20.0 and t1[1] == ens.raw["fail_time"][1] < 20.0
    assert {"gait_stride_period", "gait_pair_lock", "window_t0"} <= set(ens.raw)
    m = gm._engine.measure_windows(ens.raw["touchdown"], ens.raw["liftoff"], t0, t1)
    for k, v in m.items():
        np.testing.assert_array_equal(ens.raw["gait_" + k], v)
