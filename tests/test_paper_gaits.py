"""The paper's gaits (Fig. 1c-h) from random initial phases, over several seeds.

Where each expected number comes from is said beside it: the paper, an
equation, the equations' limit cycles computed by the independent reference
(tests/reference.py, scipy DOP853 at rtol 1e-10: see test_reference.py), or
"measured (regression)" for numbers of this engine at the paper's settings
that nothing else fixes.
"""

import numpy as np
import pytest

import gaitmodes as gm
from conftest import PAPER_GAITS

EXPECTED = PAPER_GAITS  # the paper, Fig. 1c-h

LF_RF_LH_RH = ["LF", "RF", "LH", "RH"]
FORE_HIND = [2, 3, 0, 1]  # the mirror image: LF <-> LH, RF <-> RH


def circular(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 0.5) % 1.0 - 0.5)


def matches_orbit(g, o, mirror=False):
    """The engine's measures of a window against the reference's orbit (or
    its fore-hind mirror image), to the reference's accuracy: it averages
    eight strides of linearly interpolated events, whose times jitter by
    ~1e-6 from stride to stride (a 5 % change of a parameter that the gait
    depends on moves these numbers by 5e-4 or more)."""
    duty, lag = o["duty_factor"], o["phase_lag"]
    if mirror:
        duty = duty[FORE_HIND]
        lag = (lag[FORE_HIND] - lag[FORE_HIND][0]) % 1.0
    return (
        abs(g.stride_period - o["stride_period"]) < 5e-7 * o["stride_period"]
        and np.all(np.abs(np.array(g.duty_factor) - duty) < 5e-6)
        and np.all(circular(g.phase_lag, lag) < 5e-6)
    )


def touchdown_order(sim):
    """The legs in the order they land, from the engine's touchdown times."""
    times = [(t, leg) for leg, ts in zip(LF_RF_LH_RH, sim.touchdowns, strict=True) for t in ts]
    return [leg for _, leg in sorted(times)]


def sequence_from_order(order):
    """Hildebrand's sequence from the footfall order: after each LH, LF next
    (LH -> LF -> RH -> RF) is lateral, RF next (LH -> RF -> RH -> LF) diagonal."""
    after = {order[k + 1] for k in range(len(order) - 1) if order[k] == "LH"}
    assert len(after) == 1, order
    return {"LF": "lateral", "RF": "diagonal"}[after.pop()]


@pytest.mark.parametrize(("preset", "omega"), list(EXPECTED))
def test_paper_gait_over_seeds(euler_orbits, preset, omega):
    ens = gm.ensemble(preset, omega, n=6, t_end=10_000, window=300, seed=11)
    labels = list(ens.labels)
    assert labels == [EXPECTED[preset, omega]] * 6, labels
    o = euler_orbits[preset, omega]
    for g in ens.gaits:
        # A periodic orbit: every lag fixed (lock 1) and one stride period for
        # all legs (up to the interpolation of the event times: 4e-9 measured).
        assert min(g.lock) > 1 - 1e-9
        assert np.ptp(g.stride_periods) < 1e-7 * g.stride_period
        assert matches_orbit(g, o) or matches_orbit(g, o, mirror=True), (g, o)


def test_walk_duty_factor_and_sequence(euler_orbits):
    ens = gm.ensemble("horse", 0.7, n=8, t_end=10_000, seed=3, record="none")
    lam = (euler_orbits["horse", 0.7]["phase_lag"][[0, 2]] @ [1, -1]) % 1.0
    sequences = set()
    for j, g in enumerate(ens.gaits):
        # The paper: "the duty factors of each leg while walking ... 0.69".
        np.testing.assert_allclose(g.duty_factor, 0.69, atol=0.01)
        # The sequence as the feet land, not as derived from the lags.
        order = touchdown_order(ens[j])
        assert g.sequence == sequence_from_order(order)
        sequences.add(g.sequence)
        # The reference's limb phase (LF after LH, 0.2335: the paper's
        # "diagonality ... 0.2"), or 1 minus it in the mirror image.
        want = lam if g.sequence == "lateral" else 1 - lam
        assert g.limb_phase == pytest.approx(want, abs=5e-6)
    assert 0.2 < lam < 0.25
    # Both mirror images occur from random phases (the model is symmetric
    # under swapping fore and hind); measured: 3 and 5 of these 8.
    assert sequences == {"lateral", "diagonal"}


def test_trot_and_bound_duty_factors(euler_orbits):
    # The paper says 0.61 and 0.60. The equations give 0.60243 and 0.50333
    # (test_reference.py); Euler at dt = 0.01 0.60258 and 0.50257 (reference).
    for omega, lo, hi in [(1.5, 0.6020, 0.6030), (3.0, 0.5020, 0.5040)]:
        g = gm.simulate("horse", omega, seed=5).gait
        o = euler_orbits["horse", omega]
        np.testing.assert_allclose(g.duty_factor, o["duty_factor"], atol=5e-6)
        assert lo < np.mean(g.duty_factor) < hi


def test_standing_at_zero_omega():
    # ω = 0: dθ/dt = -g cos θ drives every leg to stance at 3π/2 (the paper).
    sim = gm.simulate("horse", 0.0, t_end=200, seed=1, record="none")
    np.testing.assert_allclose(np.mod(sim.final_state[:4], 2 * np.pi), 1.5 * np.pi, atol=1e-6)
    np.testing.assert_allclose(sim.final_state[4:], 0.0, atol=1e-6)
    assert sim.gait.gait == "stand"


def test_decoupled_leg_period_is_analytic():
    # With n = 0 each leg obeys dθ/dt = ω - g cos θ: period 2π/sqrt(ω² - g²).
    # θ -> 2π - θ maps stance (π, 2π) onto swing (0, π) and keeps cos θ, so
    # both take half the period: duty 0.5.
    omega, g = 1.5, 0.5
    sim = gm.simulate(
        "horse", omega, t_end=200, dt=0.005, method="rk4", n=np.zeros((4, 3)), window=150
    )
    root = np.sqrt(omega**2 - g**2)
    np.testing.assert_allclose(sim.gait.stride_periods, 2 * np.pi / root, rtol=1e-7)
    np.testing.assert_allclose(sim.gait.duty_factor, 0.5, atol=1e-7)


def test_first_touchdown_time_is_analytic():
    # From θ = 0 with n = 0 the first touchdown (θ = π) comes after half a period.
    omega, g = 1.5, 0.5
    sim = gm.simulate(
        "horse", omega, t_end=10, dt=0.001, method="rk4", n=np.zeros((4, 3)), init=0.0, window=None
    )
    half = np.pi / np.sqrt(omega**2 - g**2)
    for td in sim.touchdowns:
        assert td[0] == pytest.approx(half, abs=1e-6)
