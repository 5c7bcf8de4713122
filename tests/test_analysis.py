"""Gait analysis: events from states vs online events, synthetic gaits, the classifier."""

import math

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes.gait import analyse_events, events_from_phases, gait_along


@pytest.mark.parametrize(
    ("preset", "omega", "sigma"), [("horse", 0.7, 0.0), ("camel", 1.5, 0.02), ("horse", 3.0, 0.05)]
)
def test_states_and_online_events_give_the_same_answers(preset, omega, sigma):
    sim = gm.simulate(preset, omega, t_end=3000, window=300, seed=3, sigma=sigma)
    td, lo = events_from_phases(sim.t, sim.theta_unwrapped)
    for i in range(4):
        np.testing.assert_allclose(td[i], sim.touchdowns[i], atol=1e-9)
        np.testing.assert_allclose(lo[i], sim.liftoffs[i], atol=1e-9)
    a, b = sim.gait, sim.gait_from_states()
    assert a.gait == b.gait
    np.testing.assert_allclose(a.duty_factor, b.duty_factor, atol=1e-9)
    np.testing.assert_allclose(a.phase_lag, b.phase_lag, atol=1e-9)
    assert a.stride_period == pytest.approx(b.stride_period, abs=1e-9)


def test_online_stance_time_matches_recorded_stance():
    sim = gm.simulate("horse", 1.5, t_end=2000, window=300, seed=1)
    dt = sim.spec.dt
    recorded = sim.stance[:-1].sum(axis=0) * dt / sim.spec.window
    # Sampled at the steps, each of the window's ~100 stance edges is off by
    # less than one step: 100 dt / 300 = 3e-3 at worst.
    np.testing.assert_allclose(sim.stance_fraction, recorded, atol=3e-3)


def test_a_leg_that_slides_back_into_stance_is_in_stance():
    # At ω = 0 a leg started in swing (θ = 0.3) slides back past 0 to rest at
    # 3π/2, in stance, with no touchdown: before the window here.
    sim = gm.simulate("horse", 0.0, t_end=300, init=0.3, window=100)
    np.testing.assert_allclose(sim.theta[-1] % (2 * np.pi), 1.5 * np.pi, atol=1e-6)
    np.testing.assert_array_equal(sim.stance_fraction, [1.0, 1.0, 1.0, 1.0])
    assert sim.to_xarray()["stance_time"].values.tolist() == [100.0] * 4


@pytest.mark.parametrize(
    ("omega", "init", "sigma"), [(0.0, 0.3, 0.0), (0.2, 1.0, 0.0), (0.3, "random", 0.8)]
)
def test_online_stance_time_is_the_time_with_sin_theta_at_most_0(omega, init, sigma):
    # Legs that slide back inside the window, and (strong noise near a stand)
    # cross π and 2π back and forth: stance is where the leg is (sin θ ≤ 0),
    # as the recorded states say, event or no event.
    sim = gm.simulate("horse", omega, t_end=200, window=200, init=init, seed=3, sigma=sigma)
    recorded = sim.stance[:-1].sum(axis=0) * sim.spec.dt / sim.spec.window
    crossings = np.abs(np.diff(sim.stance.astype(int), axis=0)).sum()
    # Each crossing is off by less than one step in the sampled count.
    np.testing.assert_allclose(
        sim.stance_fraction, recorded, atol=max(1, crossings) * sim.spec.dt / 200
    )
    if sigma:
        assert crossings > 20  # back and forth, not only forward


@pytest.mark.parametrize(
    ("preset", "omega", "mode"), [("horse", 1.5, 1), ("camel", 1.5, 0), ("horse", 3.0, 2)]
)
def test_mode_amplitudes_match_recorded_modes(preset, omega, mode):
    sim = gm.simulate(preset, omega, t_end=2000, window=300, seed=1)
    np.testing.assert_allclose(sim.mode_amplitude, np.ptp(sim.mu, axis=0) / 2, rtol=1e-12)
    # Each gait rides on one mode (the paper: trot on the twist, pace on the
    # roll, bound on the pitch). On its symmetric orbit the other two modes'
    # forcing Σ n_iX sin θ_i cancels leg by leg (the in-phase legs carry
    # opposite signs n_iX), so they decay to nothing: measured < 1e-10 after
    # 2000 time units.
    others = np.delete(sim.mode_amplitude, mode)
    assert sim.mode_amplitude[mode] > 0.1 and np.all(others < 1e-9)


def synthetic(lags, duty, period=2.0, strides=20, t0=0.0):
    td = [t0 + period * (np.arange(strides) + lag) for lag in lags]
    lo = [x + duty * period for x in td]
    return td, lo


@pytest.mark.parametrize(
    ("lags", "label", "sequence"),
    [
        ((0, 0.5, 0.5, 0), "trot", None),
        ((0, 0.5, 0, 0.5), "pace", None),
        ((0, 0, 0.5, 0.5), "bound", None),
        ((0, 0, 0, 0), "pronk", None),
        ((0, 0.5, 0.75, 0.25), "walk", "lateral"),
        ((0, 0.5, 0.25, 0.75), "walk", "diagonal"),
        ((0, 0.2, 0.5, 0.5), "half-bound", None),
        ((0, 0.2, 0.5, 0.7), "transverse-gallop", None),
        ((0, 0.8, 0.5, 0.7), "rotary-gallop", None),
    ],
)
def test_synthetic_gaits(lags, label, sequence):
    td, lo = synthetic(lags, duty=0.6)
    g = analyse_events(td, lo, (0.0, 40.0))
    assert (g.gait, g.sequence) == (label, sequence)
    np.testing.assert_allclose(g.duty_factor, 0.6, atol=1e-12)
    np.testing.assert_allclose(g.phase_lag, np.array(lags) % 1.0, atol=1e-12)
    assert g.stride_period == pytest.approx(2.0)
    np.testing.assert_allclose(g.lock, 1.0)


def test_stand_and_irregular():
    none = [np.array([])] * 4
    assert analyse_events(none, none, (0, 10)).gait == "stand"
    td, lo = synthetic((0, 0.5, 0.5, 0), 0.6)
    td[3] = np.array([1.0])
    assert analyse_events(td, lo, (0, 40)).gait == "irregular"
    # Drifting lag: RF runs at another frequency.
    td, lo = synthetic((0, 0.5, 0.5, 0), 0.6)
    td[1] = 2.1 * np.arange(19) + 1.0
    assert analyse_events(td, lo, (0, 40)).gait == "irregular"


def test_lock_measures_jitter():
    rng = np.random.default_rng(0)
    td, lo = synthetic((0, 0.5, 0.5, 0), 0.6, strides=200)
    td[2] = td[2] + rng.normal(0, 0.2, size=len(td[2]))  # 0.1 of a stride
    g = analyse_events(td, lo, (0, 400))
    # Mean resultant length of a wrapped normal: exp(-(2π s)^2 / 2) with s = 0.1.
    assert g.lock[2] == pytest.approx(np.exp(-((2 * np.pi * 0.1) ** 2) / 2), abs=0.03)


def test_events_from_phases_on_a_ramp():
    t = np.linspace(0, 10, 1001)
    theta = np.tile(np.pi * t[:, None] * 0.5, (1, 4))  # θ = πt/2: touchdown at t = 2, 6, ...
    td, lo = events_from_phases(t, theta)
    # θ reaches 5π exactly at the last sample: a crossing reached counts.
    np.testing.assert_allclose(td[0], [2.0, 6.0, 10.0], atol=1e-9)
    np.testing.assert_allclose(lo[0], [4.0, 8.0], atol=1e-9)


def test_backward_slip_makes_no_extra_event():
    t = np.arange(6.0)
    th = np.array([3.0, 3.3, 3.0, 3.3, 3.0, 3.3])[:, None] * np.ones((1, 4))
    td, _ = events_from_phases(t, th)
    assert len(td[0]) == 1


def test_gait_along_a_sweep():
    sim = gm.simulate(
        "horse",
        gm.Schedule([(0, 0.7), (3000, 0.7), (3001, 3.0)]),
        t_end=6000,
        window=5000,
        seed=1,
        record="none",
    )
    labels = [g.gait for g in gait_along(sim.touchdowns, sim.liftoffs, 1000, 6000, 500)]
    assert labels[:3] == ["walk"] * 3
    assert labels[-2:] == ["bound"] * 2


def _reference_window(ens, j):
    """The analysis window of run j, written out: the spec's window, ended at
    the failure time, started no earlier than the oldest event kept by a full
    event buffer."""
    t0, t1 = ens.spec.window_span
    if ens.failed[j]:
        t1 = ens.raw["fail_time"][j]
    cap = ens.spec.capacity
    for kind in ("touchdown", "liftoff"):
        for i in range(4):
            if ens.raw[f"n_{kind}"][j, i] > cap:
                t0 = max(t0, ens.raw[kind][j, i, 0])
    return t0, t1


@pytest.mark.parametrize(
    ("preset", "omega", "kw", "label"),
    [
        ("horse", 0.7, {"sigma": 0.0}, "walk"),
        ("horse", 1.5, {"sigma": 0.05}, "trot"),
        ("camel", 1.5, {"sigma": 0.02}, "pace"),
        ("horse", 3.0, {"sigma": 0.05}, "bound"),
        ("horse", 0.05, {"sigma": 0.0}, "stand"),  # the legs stop
        ("horse", 6.0, {"sigma": 0.2}, "irregular"),
        # Full event buffers: the window starts at the oldest event kept.
        ("horse", 1.5, {"sigma": 0.05, "capacity": 8}, "trot"),
    ],
)
def test_engine_window_measures_match_analyse_events(preset, omega, kw, label):
    # Ensemble gaits are measured in Rust (measure_windows); analyse_events is
    # the Python reference with the same definitions.
    ens = gm.ensemble(preset, omega, n=40, t_end=400.0, window=120.0, seed=11, **kw)
    for j, got in enumerate(ens.gaits):
        window = _reference_window(ens, j)
        assert got.window == window
        want = analyse_events(*ens.events(j), window)
        assert (got.gait, got.sequence) == (want.gait, want.sequence), j
        assert got.n_touchdowns == want.n_touchdowns
        for name in ("duty_factor", "phase_lag", "lock", "stride_periods"):
            np.testing.assert_allclose(
                getattr(got, name), getattr(want, name), rtol=1e-12, atol=1e-12, err_msg=name
            )
        for name in ("stride_period", "limb_phase"):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-12)
    assert label in {g.gait for g in ens.gaits}
    if "capacity" in kw:
        assert min(g.window[0] for g in ens.gaits) > ens.spec.window_span[0]


def test_engine_window_measures_of_a_failed_run():
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ok = gm.Params.preset("horse")
    ens = gm.ensemble([ok, huge, ok], 1.5, n=3, t_end=20.0, window=10.0)
    g = ens.gaits[1]
    assert g.window[1] == ens.raw["fail_time"][1]
    want = analyse_events(*ens.events(1), g.window)
    assert (g.gait, g.n_touchdowns) == (want.gait, want.n_touchdowns)


def test_events_from_coarse_samples_cross_several_levels():
    # θ from 0 to 3.5π between two samples: a touchdown at π, a lift-off at
    # 2π and a touchdown at 3π, at the times of a straight line through them.
    t = np.array([0.0, 1.0, 2.0])
    theta = np.array([0.0, 3.5 * np.pi, 4.5 * np.pi])[:, None] * np.ones((1, 4))
    td, lo = events_from_phases(t, theta)
    np.testing.assert_allclose(td[0], [1 / 3.5, 3 / 3.5], rtol=1e-15)
    np.testing.assert_allclose(lo[0], [2 / 3.5, 1.5], rtol=1e-15)


def test_gait_from_states_needs_two_states():
    sim = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, record=0.01)
    assert len(sim.t) == 2
    # Two states (one step) are enough to run; they hold no stride.
    g = sim.gait_from_states()
    assert g.window == sim.gait.window and g.gait == "stand"
    none = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, record="none")
    with pytest.raises(
        ValueError, match=r"^no recorded states: run with record='window' or 'all'$"
    ):
        none.gait_from_states()


def test_gait_along_window_arguments():
    td, lo = synthetic((0, 0.5, 0.5, 0), 0.6, period=0.4, strides=100)
    # Windows of any positive width and step, under one time unit too.
    got = gait_along(td, lo, 0.0, 4.0, width=0.8, step=0.5)
    assert [g.window for g in got] == [(0.5 * k, 0.5 * k + 0.8) for k in range(7)]
    assert {g.gait for g in got} == {"trot"}
    for width, step in ((0.0, 1.0), (1.0, 0.0), (-1.0, 1.0), (1.0, -1.0)):
        with pytest.raises(
            ValueError, match=rf"^width = {width}, step = {step}: both must be > 0$"
        ):
            gait_along(td, lo, 0.0, 4.0, width=width, step=step)


def test_analyse_events_window_edges_and_sparse_legs():
    # The window is closed: events at t0 and t1 count. LF lands at 1, 5, 9
    # (two strides of 4); RF once, at 3, inside the first LF stride (a lag of
    # one half from that one touchdown); LH exactly twice, at 2 and 6, lifting
    # off only at 4 (its second stride has no lift-off before the window
    # ends, so its stance runs to the next touchdown... which is not there:
    # one whole stride, stance 2 of 4); RH lands at 1 and 9 and never lifts
    # off (stance all the way: duty 1).
    td = [np.array([1.0, 5.0, 9.0]), np.array([3.0]), np.array([2.0, 6.0]), np.array([1.0, 9.0])]
    lo = [np.array([3.0, 7.0]), np.array([]), np.array([4.0]), np.array([])]
    g = analyse_events(td, lo, (1.0, 9.0))
    assert g.n_touchdowns == (3, 1, 2, 2)
    assert g.stride_periods[0] == 4.0 and g.stride_periods[2] == 4.0 and g.stride_periods[3] == 8.0
    assert math.isnan(g.stride_periods[1]) and math.isnan(g.duty_factor[1])
    assert g.duty_factor[0] == 0.5 and g.duty_factor[2] == 0.5 and g.duty_factor[3] == 1.0
    assert g.phase_lag[1] == 0.5 and g.lock[1] == 1.0
    assert g.phase_lag[2] == 0.25 and g.lock[2] == 1.0
    # RH lands with LF at 1 and 9: in phase (9 opens no LF stride in the window).
    assert g.phase_lag[3] == 0.0
    # Shrink the window by a hair at either end and the edge events drop out.
    h = analyse_events(td, lo, (1.0 + 1e-9, 9.0 - 1e-9))
    assert h.n_touchdowns == (1, 1, 2, 0)
    # NaN padding (the engine's event rings) changes nothing.
    pad = [np.concatenate([x, [np.nan] * 3]) for x in td]
    lpad = [np.concatenate([x, [np.nan] * 3]) for x in lo]
    assert analyse_events(pad, lpad, (1.0, 9.0)).to_dict() == g.to_dict()
    # Lift-offs outside the window: the first stride's stance still ends at 3.
    other = analyse_events(td, [np.array([-5.0, 3.0, 7.0]), *lo[1:]], (1.0, 9.0))
    assert other.to_dict() == g.to_dict()


def test_engine_window_measures_of_sparse_legs():
    # The same sparse case through the engine's measure_windows.
    from gaitmodes import _engine

    td = [[1.0, 5.0, 9.0], [3.0], [2.0, 6.0], [1.0, 9.0]]
    lo = [[3.0, 7.0], [], [4.0], []]

    def rings(x):
        out = np.full((1, 4, 3), np.nan)
        for i, v in enumerate(x):
            out[0, i, : len(v)] = v
        return out

    m = _engine.measure_windows(rings(td), rings(lo), np.array([1.0]), np.array([9.0]))
    want = analyse_events([np.array(x) for x in td], [np.array(x) for x in lo], (1.0, 9.0))
    np.testing.assert_array_equal(m["duty_factor"][0], want.duty_factor)
    np.testing.assert_array_equal(m["stride_period"][0], want.stride_periods)
    np.testing.assert_array_equal(m["phase_lag"][0], want.phase_lag)
    np.testing.assert_array_equal(m["lock"][0], want.lock)
    assert m["n_touchdowns"][0].tolist() == list(want.n_touchdowns)
