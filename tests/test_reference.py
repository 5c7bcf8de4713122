"""The engine against the independent NumPy reference: step for step, sign by
sign, and gait by gait against the equations' limit cycles.

The reference (tests/reference.py) has its own presets and coupling, typed in
from the paper; nothing here passes the package's parameters to it.
"""

import numpy as np
import pytest

import gaitmodes as gm
import reference as ref
from gaitmodes import _engine

KAT = [
    ([0, 0, 0, 0], [0, 0], [0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8]),
    ([0xFFFFFFFF] * 4, [0xFFFFFFFF] * 2, [0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD]),
    (
        [0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344],
        [0xA4093822, 0x299F31D0],
        [0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1],
    ),
]

Y0 = np.array([0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.0, 0.3, -0.1])


@pytest.mark.parametrize(("ctr", "key", "out"), KAT)
def test_philox_known_answers(ctr, key, out):
    # Random123's known-answer vectors.
    assert list(_engine.philox4x32_10(tuple(ctr), tuple(key))) == out
    assert ref.philox(ctr, key) == out


@pytest.mark.parametrize(
    ("seed", "traj", "step"), [(0, 0, 0), (12345, 7, 99), (2**63 + 5, 2**32 - 1, 2**40 + 3)]
)
def test_normals_match_reference(seed, traj, step):
    np.testing.assert_allclose(
        _engine.normals4(seed, traj, step), ref.normals(seed, traj, step), rtol=2e-15, atol=1e-15
    )


def test_reference_drift_is_one_equation_for_any_coupling():
    # The reference's two right-hand sides (the paper's printed equations and
    # the matrix form) agree, so the matrix form can stand in for the paper's.
    rng = np.random.default_rng(0)
    p = ref.params("horse")
    for _ in range(50):
        y = rng.uniform(-3, 3, 10)
        np.testing.assert_allclose(
            ref.paper_drift(y, 1.3, p), ref.drift(y, 1.3, {**p, "n": ref.COUPLING}), rtol=1e-14
        )


def engine_states(preset, omega, method, sigma=0.0, n_steps=1500, dt=0.01, **kw):
    sim = gm.simulate(
        preset,
        omega,
        t_end=n_steps * dt,
        dt=dt,
        method=method,
        seed=42,
        init=Y0,
        window=None,
        record="all",
        trajectory_id=3,
        sigma=sigma,
        **kw,
    )
    return sim, np.concatenate([sim.theta_unwrapped, sim.mu, sim.dmu], axis=1)


CASES = [
    ("horse", 1.5, "euler", 0.05),
    ("camel", 0.7, "euler", 0.0),
    ("horse", 3.0, "heun", 0.05),
    ("camel", 1.5, "rk4", 0.0),
    ("horse", 0.7, "rk4", 0.0),
]


@pytest.mark.parametrize(("preset", "omega", "method", "sigma"), CASES)
def test_engine_matches_reference_step_for_step(preset, omega, method, sigma):
    n_steps, dt = 1500, 0.01
    sim, engine = engine_states(preset, omega, method, sigma, n_steps, dt)
    states, td, lo = ref.integrate(
        ref.params(preset, sigma=sigma), omega, Y0, dt, n_steps, method, seed=42, traj=3
    )
    assert engine.shape == states.shape
    np.testing.assert_allclose(engine, states, rtol=0, atol=1e-10)
    for i in range(4):
        np.testing.assert_allclose(sim.touchdowns[i], td[i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(sim.liftoffs[i], lo[i], rtol=0, atol=1e-9)
    assert sum(len(x) for x in td) >= 4  # the comparison covered real events


def test_engine_matches_reference_with_a_custom_coupling():
    # Any coupling matrix, passed to each side on its own.
    m = ref.COUPLING * np.array([[0.5], [1.2], [0.9], [1.4]]) + np.array([0.1, -0.2, 0.3])
    _, engine = engine_states("horse", 1.5, "rk4", coupling=m)
    states, _, _ = ref.integrate({**ref.params("horse"), "n": m}, 1.5, Y0, 0.01, 1500, "rk4")
    np.testing.assert_allclose(engine, states, rtol=0, atol=1e-10)


# A 5 % change of any parameter of the model (or of one coupling sign's
# magnitude) moves a 15-time-unit run by more than 1e-3, 10⁷ times the
# tolerance of the step-for-step comparison: the comparison catches it
# (measured: 8e-3 for the coupling entry to 0.46 for k_T).
@pytest.mark.parametrize("name", ["g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B", "n"])
def test_a_five_percent_change_is_caught_by_the_comparison(name):
    p = ref.params("camel")
    states, _, _ = ref.integrate(p, 1.5, Y0, 0.01, 1500, "rk4")
    if name == "n":
        m = ref.COUPLING.copy()
        m[2, 2] *= 1.05
        over = {"coupling": m}
    else:
        over = {name: p[name] * 1.05}
    _, engine = engine_states("camel", 1.5, "rk4", **over)
    assert np.abs(engine - states).max() > 1e-3


@pytest.mark.parametrize("leg", range(4))
def test_one_leg_in_swing_pushes_each_mode_by_its_coupling_sign(leg):
    # Leg `leg` at the top of its swing (θ = π/2, sin θ = 1), the others at
    # θ = 0 (sin θ = 0), the body at rest: μ̈_X = n_iX. One Euler step of dt
    # gives dμ_X/dt = dt·n_iX exactly, so its sign is the paper's sign
    # (n_0P < 0, n_1P > 0, ...).
    dt = 0.01
    y0 = np.zeros(10)
    y0[leg] = np.pi / 2
    sim = gm.simulate(
        "horse", 0.0, t_end=dt, dt=dt, init=y0, window=None, record="all", method="euler"
    )
    np.testing.assert_array_equal(sim.dmu[1], dt * ref.COUPLING[leg])
    np.testing.assert_array_equal(np.sign(sim.dmu[1]), np.sign(ref.COUPLING[leg]))


@pytest.mark.parametrize("mode", range(3))
def test_each_mode_lifts_or_presses_each_leg_by_its_coupling_sign(mode):
    # μ_X = 0.2 alone, every leg at θ = 0 (cos θ = 1): dθ_i/dt = ω − g + 0.2·n_iX.
    # With ω = g the phase moves by dt·0.2·n_iX in one step: forward where
    # the mode lifts the leg's hip or shoulder (N_i > 0), back where it presses it.
    dt = 0.01
    y0 = np.zeros(10)
    y0[4 + mode] = 0.2
    sim = gm.simulate(
        "horse", 0.5, t_end=dt, dt=dt, init=y0, window=None, record="all", method="euler"
    )
    np.testing.assert_allclose(
        sim.theta_unwrapped[1], dt * 0.2 * ref.COUPLING[:, mode], rtol=1e-12, atol=1e-16
    )


def test_reference_with_schedule():
    sched = gm.Schedule([(0.0, 0.5), (10.0, 2.5)])
    y0 = np.array([1.0, 2.0, 3.0, 4.0, 0, 0, 0, 0, 0, 0])
    sim = gm.simulate(
        "horse", sched, t_end=15.0, dt=0.01, method="rk4", init=y0, window=None, record="all"
    )
    states, _, _ = ref.integrate(ref.params("horse"), sched, y0, 0.01, 1500, "rk4")
    np.testing.assert_allclose(sim.theta_unwrapped, states[:, :4], rtol=0, atol=1e-10)


# The paper's gaits as limit cycles of the equations: the engine settles from
# random phases (RK4, dt = 0.01: its error is ~1e-8 here), then the reference
# integrates the equations on from that state with DOP853 and measures the
# orbit itself. The state must lie on a periodic orbit, and the engine's
# measures must be the orbit's.
ORBITS = [
    ("horse", 0.7, "walk"),
    ("horse", 1.5, "trot"),
    ("horse", 3.0, "bound"),
    ("camel", 0.7, "walk"),
    ("camel", 1.5, "pace"),
]


def circular(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 0.5) % 1.0 - 0.5)


@pytest.fixture(scope="module")
def orbits():
    out = {}
    for preset, omega, _ in ORBITS:
        sim = gm.simulate(preset, omega, t_end=3000, method="rk4", seed=1, record="none")
        out[preset, omega] = (sim, ref.orbit(ref.params(preset), omega, sim.final_state))
    return out


@pytest.mark.parametrize(("preset", "omega", "gait"), ORBITS)
def test_engine_gaits_are_the_limit_cycles_of_the_equations(orbits, preset, omega, gait):
    sim, o = orbits[preset, omega]
    assert o["periodicity"] < 1e-6
    g = sim.gait
    assert g.gait == gait
    assert g.stride_period == pytest.approx(o["stride_period"], rel=1e-7)
    np.testing.assert_allclose(g.duty_factor, o["duty_factor"], atol=1e-6)
    np.testing.assert_allclose(circular(g.phase_lag, o["phase_lag"]), 0.0, atol=1e-6)


@pytest.mark.parametrize(("preset", "omega"), [("horse", 1.5), ("horse", 3.0), ("camel", 0.7)])
def test_euler_converges_to_the_limit_cycle_at_first_order(orbits, preset, omega):
    # The paper's integrator (Euler, dt = 0.01 in the report) is off the
    # equations' orbit by O(dt): halving dt halves the error of the stride period.
    _, o = orbits[preset, omega]
    errs = []
    for dt in (0.02, 0.01, 0.005):
        g = gm.simulate(preset, omega, t_end=3000, dt=dt, seed=1, record="none").gait
        errs.append(abs(g.stride_period - o["stride_period"]))
    slope = np.polyfit(np.log([0.02, 0.01, 0.005]), np.log(errs), 1)[0]
    assert abs(slope - 1.0) < 0.1, errs
    assert errs[1] < 1e-3 * o["stride_period"]
