"""Each integrator's order by step refinement against a fine reference (σ = 0)."""

import numpy as np
import pytest

import gaitmodes as gm

Y0 = np.array([0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.0, 0.3, -0.1])
T_END = 8.0


def final_state(method, dt, omega=1.5):
    sim = gm.simulate(
        "horse", omega, t_end=T_END, dt=dt, method=method, init=Y0, record="none", window=None
    )
    return sim.final_state


@pytest.fixture(scope="module")
def reference_state():
    return final_state("rk4", 2e-4)


@pytest.mark.parametrize(
    ("method", "dts", "order"),
    [
        ("euler", [0.02, 0.01, 0.005, 0.0025], 1),
        ("heun", [0.04, 0.02, 0.01, 0.005], 2),
        ("rk4", [0.16, 0.08, 0.04, 0.02], 4),
    ],
)
def test_convergence_order(reference_state, method, dts, order):
    errs = [np.abs(final_state(method, dt) - reference_state).max() for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert abs(slope - order) < 0.25, (method, errs, slope)


def test_convergence_with_time_dependent_omega(reference_state):
    # A ramp exercises the stage times of the schedule: RK4 must stay 4th order.
    sched = gm.Schedule([(0.0, 0.6), (T_END, 2.4)])
    ref = final_state("rk4", 2e-4, sched)
    errs = [np.abs(final_state("rk4", dt, sched) - ref).max() for dt in (0.16, 0.08, 0.04)]
    slope = np.polyfit(np.log([0.16, 0.08, 0.04]), np.log(errs), 1)[0]
    assert abs(slope - 4) < 0.3, errs
