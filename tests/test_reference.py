"""The engine against the independent NumPy reference, step for step."""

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


@pytest.mark.parametrize(("ctr", "key", "out"), KAT)
def test_philox_known_answers(ctr, key, out):
    assert list(_engine.philox4x32_10(tuple(ctr), tuple(key))) == out
    assert ref.philox(ctr, key) == out


@pytest.mark.parametrize(
    ("seed", "traj", "step"), [(0, 0, 0), (12345, 7, 99), (2**63 + 5, 2**32 - 1, 2**40 + 3)]
)
def test_normals_match_reference(seed, traj, step):
    np.testing.assert_allclose(
        _engine.normals4(seed, traj, step), ref.normals(seed, traj, step), rtol=2e-15, atol=1e-15
    )


CASES = [
    ("horse", 1.5, "euler", 0.05),
    ("camel", 0.7, "euler", 0.0),
    ("horse", 3.0, "heun", 0.05),
    ("camel", 1.5, "rk4", 0.0),
]


@pytest.mark.parametrize(("preset", "omega", "method", "sigma"), CASES)
def test_engine_matches_reference_step_for_step(preset, omega, method, sigma):
    n_steps, dt, seed = 1500, 0.01, 42
    p = gm.Params.preset(preset, sigma=sigma)
    y0 = np.array([0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.0, 0.3, -0.1])
    sim = gm.simulate(
        p,
        omega,
        t_end=n_steps * dt,
        dt=dt,
        method=method,
        seed=seed,
        init=y0,
        window=None,
        record="all",
        trajectory_id=3,
    )
    states, td, lo = ref.integrate(p.model_dump(), omega, y0, dt, n_steps, method, seed, traj=3)
    engine = np.concatenate([sim.theta_unwrapped, sim.mu, sim.dmu], axis=1)
    assert engine.shape == states.shape
    np.testing.assert_allclose(engine, states, rtol=0, atol=1e-10)
    for i in range(4):
        np.testing.assert_allclose(sim.touchdowns[i], td[i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(sim.liftoffs[i], lo[i], rtol=0, atol=1e-9)
    assert sum(len(x) for x in td) >= 4  # the comparison covered real events


def test_reference_with_schedule():
    sched = gm.Schedule([(0.0, 0.5), (10.0, 2.5)])
    p = gm.Params.preset("horse")
    y0 = np.array([1.0, 2.0, 3.0, 4.0, 0, 0, 0, 0, 0, 0])
    sim = gm.simulate(
        p, sched, t_end=15.0, dt=0.01, method="rk4", init=y0, window=None, record="all"
    )
    states, _, _ = ref.integrate(p.model_dump(), sched, y0, 0.01, 1500, "rk4")
    np.testing.assert_allclose(sim.theta_unwrapped, states[:, :4], rtol=0, atol=1e-10)
