"""The paper's gaits (Fig. 1c-h) from random initial phases, over several seeds."""

import numpy as np
import pytest

import gaitmodes as gm

EXPECTED = {
    ("horse", 0.7): "walk",
    ("horse", 1.5): "trot",
    ("horse", 3.0): "bound",
    ("camel", 0.7): "walk",
    ("camel", 1.5): "pace",
    ("camel", 3.0): "bound",
}


@pytest.mark.parametrize(("preset", "omega"), list(EXPECTED))
def test_paper_gait_over_seeds(preset, omega):
    ens = gm.ensemble(preset, omega, n=6, t_end=10_000, window=300, seed=11)
    labels = list(ens.labels)
    assert labels == [EXPECTED[preset, omega]] * 6, labels
    for g in ens.gaits:
        assert min(g.lock) > 0.99
        # All four legs share one stride period.
        assert np.ptp(g.stride_periods) < 1e-3 * g.stride_period


def test_walk_duty_factor_and_limb_phase():
    ens = gm.ensemble("horse", 0.7, n=4, t_end=10_000, seed=3)
    for g in ens.gaits:
        np.testing.assert_allclose(g.duty_factor, 0.69, atol=0.01)
        # Fore and hind legs of a side are about a fifth of a stride apart,
        # in either order (the model is symmetric under swapping fore and hind).
        assert min(g.limb_phase, 1 - g.limb_phase) == pytest.approx(0.23, abs=0.03)
        assert g.sequence in ("lateral", "diagonal")


def test_trot_duty_factor():
    g = gm.simulate("horse", 1.5, seed=5).gait
    np.testing.assert_allclose(g.duty_factor, 0.60, atol=0.01)


def test_standing_at_zero_omega():
    # ω = 0: dθ/dt = -g cos θ drives every leg to stance at 3π/2.
    sim = gm.simulate("horse", 0.0, t_end=200, seed=1, record="none")
    np.testing.assert_allclose(np.mod(sim.final_state[:4], 2 * np.pi), 1.5 * np.pi, atol=1e-6)
    np.testing.assert_allclose(sim.final_state[4:], 0.0, atol=1e-6)
    assert sim.gait.gait == "stand"


def test_decoupled_leg_period_is_analytic():
    # With n = 0 each leg obeys dθ/dt = ω - g cos θ: period 2π/sqrt(ω² - g²), duty 0.5.
    omega, g = 1.5, 0.5
    sim = gm.simulate(
        "horse", omega, t_end=200, dt=0.005, method="rk4", n=np.zeros((4, 3)), window=150
    )
    expected = 2 * np.pi / np.sqrt(omega**2 - g**2)
    np.testing.assert_allclose(sim.gait.stride_periods, expected, rtol=1e-7)
    np.testing.assert_allclose(sim.gait.duty_factor, 0.5, atol=1e-6)


def test_first_touchdown_time_is_analytic():
    # From θ = 0 with n = 0 the first touchdown (θ = π) comes after half a period.
    omega, g = 1.5, 0.5
    sim = gm.simulate(
        "horse", omega, t_end=10, dt=0.001, method="rk4", n=np.zeros((4, 3)), init=0.0, window=None
    )
    half = np.pi / np.sqrt(omega**2 - g**2)
    for td in sim.touchdowns:
        assert td[0] == pytest.approx(half, abs=1e-6)
