"""The gait controller: the bits of simulate, measured feedback, joint maps, refusals."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import gaitmodes as gm
import reference as ref
from gaitmodes.control import JOINT_MAP_KEYS, JOINT_MODES, GaitController
from gaitmodes.model import ConfigError

METHODS = ("euler", "heun", "rk4")


@pytest.mark.parametrize("method", METHODS)
def test_open_loop_steps_are_the_bits_of_simulate(method: str) -> None:
    sigma = 0.0 if method == "rk4" else 0.03
    c = GaitController("camel", omega=1.5, method=method, seed=9, sigma=sigma)
    touchdowns: list[list[float]] = [[], [], [], []]
    for _ in range(4000):
        out = c.step(0.01)
        for i in range(4):
            if not math.isnan(out.touchdown[i]):
                touchdowns[i].append(out.touchdown[i])
    sim = gm.simulate(
        "camel", omega=1.5, t_end=40.0, method=method, seed=9, sigma=sigma, window=40.0
    )
    assert c.y.tobytes() == sim.state.y[0].tobytes()
    assert c.t == 40.0
    for i in range(4):
        want = np.asarray(sim.touchdowns[i])
        assert len(want) >= 5
        assert np.asarray(touchdowns[i]).tobytes() == want.tobytes(), i


def test_the_state_continues_in_simulate_bit_for_bit() -> None:
    c = GaitController("horse", omega=2.0, seed=4)
    for _ in range(1500):
        c.step(0.01)
    rest = gm.simulate("horse", omega=2.0, t_end=30.0, state=c.state, window=10.0)
    whole = gm.simulate("horse", omega=2.0, t_end=30.0, seed=4, window=10.0)
    assert rest.state.y.tobytes() == whole.state.y.tobytes()


@pytest.mark.parametrize("method", METHODS)
def test_a_ramp_given_step_by_step_agrees_with_simulate_to_rounding(method: str) -> None:
    # omega(t) = 0.5 + 0.02 t; each step asks for the value at its end.
    c = GaitController("horse", omega=0.5, method=method, seed=2)
    for n in range(1, 5001):
        c.step(0.01, omega=0.5 + 0.02 * (n * 0.01))
    sim = gm.simulate(
        "horse", omega=[(0.0, 0.5), (50.0, 1.5)], t_end=50.0, method=method, seed=2, window=10.0
    )
    diff = np.abs(c.y - sim.state.y[0])
    assert diff.max() < 1e-9, diff
    assert c.omega == pytest.approx(1.5, abs=1e-12)


def test_held_body_feedback_is_the_phase_equation_with_that_feedback() -> None:
    # body = measured modes, held over the step: the phases follow
    # dθ/dt = ω + (−g + Σ n μ) cos θ with μ fixed, and μ is not integrated.
    p = ref.params("horse")
    mu = np.array([0.2, -0.1, 0.3])
    for method in METHODS:
        c = GaitController("horse", omega=1.2, method=method, init=[0.3, 1.9, 3.5, 5.1])
        y = np.array([0.3, 1.9, 3.5, 5.1])
        normal = -p["g"] + ref.COUPLING @ mu

        def f(th: np.ndarray, normal: np.ndarray = normal) -> np.ndarray:
            return 1.2 + normal * np.cos(th)

        dt = 0.01
        for _ in range(300):
            out = c.step(dt, body=mu)
            if method == "euler":
                y = y + dt * f(y)
            elif method == "heun":
                k1 = f(y)
                y = y + 0.5 * dt * (k1 + f(y + dt * k1))
            else:
                k1 = f(y)
                k2 = f(y + 0.5 * dt * k1)
                k3 = f(y + 0.5 * dt * k2)
                y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + f(y + dt * k3))
        np.testing.assert_allclose(out.phase_unwrapped, y, rtol=0, atol=1e-12)
        assert out.mu.tolist() == mu.tolist()
        assert out.dmu.tolist() == [0.0, 0.0, 0.0]


def test_heights_give_the_same_feedback_as_their_modes_and_the_heave_moves_g() -> None:
    mu = np.array([0.1, 0.25, -0.15])
    heights = ref.COUPLING @ mu
    a = GaitController("horse", omega=1.0, init=[1.0, 2.0, 4.0, 5.0])
    b = GaitController("horse", omega=1.0, init=[1.0, 2.0, 4.0, 5.0])
    for _ in range(200):
        oa, ob = a.step(0.01, body=mu), b.step(0.01, body=heights)
    np.testing.assert_allclose(oa.phase, ob.phase, atol=1e-13)
    # A common height offset c is a change of the weight term: N_i = −(g − c) + …
    c1 = GaitController("horse", omega=1.0, init=[1.0, 2.0, 4.0, 5.0])
    c2 = GaitController("horse", omega=1.0, init=[1.0, 2.0, 4.0, 5.0], g=0.3)
    for _ in range(200):
        o1, o2 = c1.step(0.01, body=heights + 0.2), c2.step(0.01, body=mu)
    np.testing.assert_allclose(o1.phase, o2.phase, atol=1e-12)


def test_events_and_stance_follow_the_phases() -> None:
    c = GaitController("horse", omega=1.5, seed=1)
    prev = c.y[:4] % (2 * np.pi)
    seen_td = seen_lo = 0
    for _ in range(3000):
        out = c.step(0.01)
        now = out.phase
        assert out.stance.tolist() == (np.sin(now) <= 0).tolist() or np.any(
            np.isclose(np.sin(now), 0, atol=1e-9)
        )
        for i in range(4):
            crossed_pi = prev[i] < np.pi <= now[i]
            wrapped = now[i] < prev[i] - np.pi
            if crossed_pi:
                assert out.t - 0.01 <= out.touchdown[i] <= out.t
                seen_td += 1
            else:
                assert math.isnan(out.touchdown[i])
            if wrapped:
                assert out.t - 0.01 <= out.liftoff[i] <= out.t
                seen_lo += 1
        prev = now
    assert seen_td >= 16 and seen_lo >= 16  # 30 time units of a 6.07-unit trot


def test_the_same_seed_and_inputs_give_the_same_outputs() -> None:
    def run() -> list[bytes]:
        c = GaitController("horse", omega=1.0, seed=77, sigma=0.05)
        out = []
        for n in range(500):
            o = c.step(0.01, omega=1.0 + 0.001 * n, body=None if n < 250 else [0.1, 0.0, -0.1])
            out.append(o.joints.tobytes() + o.phase.tobytes())
        return out

    assert run() == run()
    c = GaitController("horse", omega=1.0, seed=77, sigma=0.05)
    first = [c.step(0.01).phase.tobytes() for _ in range(50)]
    c.reset()
    assert [c.step(0.01).phase.tobytes() for _ in range(50)] == first
    c.reset(seed=78)
    assert [c.step(0.01).phase.tobytes() for _ in range(50)] != first


def test_a_new_dt_goes_on_from_the_clock() -> None:
    c = GaitController("horse", omega=1.0, seed=1)
    for _ in range(10):
        c.step(0.01)
    for _ in range(10):
        c.step(0.02)
    assert c.t == pytest.approx(0.3, abs=1e-15)
    assert c.state.origin == (10, pytest.approx(0.1))


@pytest.mark.parametrize("mode", ["position", "foot"])
def test_joint_targets_follow_the_documented_maps(mode: str) -> None:
    c = GaitController("horse", omega=1.5, seed=3, joints={"mode": mode})
    m = c.joint_map
    out = c.step(0.01)
    for i, th in enumerate(out.phase):
        s, co = math.sin(th), math.cos(th)
        lift = max(s, 0.0) ** m["lift_power"]
        sign = m["fore_knee"] if i < 2 else m["hind_knee"]
        if mode == "position":
            hip = m["hip_offset"] - m["hip_amplitude"] * co + 0.5 * sign * m["knee_lift"] * lift
            knee = sign * (m["knee_offset"] + m["knee_lift"] * lift)
            assert out.joints[i].tolist() == pytest.approx([hip, knee], abs=1e-12)
        else:
            x = -0.5 * m["step_length"] * co
            z = -m["stance_height"] + m["clearance"] * lift + m["press"] * min(s, 0.0)
            assert out.feet[i].tolist() == pytest.approx([x, z], abs=1e-12)
            # The angles put the foot there: a thigh and a shin.
            a, b = out.joints[i]
            fx = m["thigh"] * math.sin(a) + m["shin"] * math.sin(a - b)
            fz = -m["thigh"] * math.cos(a) - m["shin"] * math.cos(a - b)
            assert (fx, fz) == pytest.approx((x, z), abs=1e-12)
            assert b * sign > 0  # each knee bends its own way


def test_torque_mode_is_a_clipped_pd_law() -> None:
    c = GaitController(
        "horse", omega=1.5, seed=3, joints={"mode": "torque", "kp": 40, "kd": 2, "torque_limit": 5}
    )
    q = np.linspace(-0.5, 0.5, 8)
    qd = np.linspace(1.0, -1.0, 8)
    out = c.step(0.01, q=q, qd=qd)
    want = np.clip(40 * (out.joints.reshape(-1) - q) - 2 * qd, -5, 5)
    np.testing.assert_allclose(out.torques.reshape(-1), want, atol=1e-12)
    assert c.step(0.01).torques is None  # no measured joints: no torques


def test_vocabularies_come_from_the_engine() -> None:
    assert JOINT_MODES == ("position", "foot", "torque")
    assert JOINT_MAP_KEYS[0] == "mode"
    assert set(GaitController("horse").joint_map) == set(JOINT_MAP_KEYS)


@pytest.mark.parametrize(
    ("call", "names"),
    [
        (lambda c: c.step(-0.01), "dt"),
        (lambda c: c.step(float("nan")), "dt"),
        (lambda c: c.step("x"), "dt"),
        (lambda c: c.step(0.01, omega="fast"), "omega"),
        (lambda c: c.step(0.3), "dt"),
        (lambda c: c.step(0.01, omega=float("inf")), "omega"),
        (lambda c: c.step(0.01, body=[1.0, 2.0]), "body"),
        (lambda c: c.step(0.01, body=[1.0, float("nan"), 0.0]), "body"),
        (lambda c: c.step(0.01, body="abc"), "body"),
        (lambda c: c.step(0.01, q=[0.0] * 8), "q"),
        (lambda c: c.step(0.01, q=[0.0] * 7, qd=[0.0] * 8), "q"),
    ],
)
def test_bad_steps_are_refused_in_one_line(call, names: str) -> None:
    c = GaitController("horse")
    with pytest.raises(ConfigError) as err:
        call(c)
    assert names in str(err.value) and "\n" not in str(err.value)
    assert c.steps == 0  # nothing was done


@pytest.mark.parametrize(
    "kwargs",
    [
        {"joints": {"mode": "dance"}},
        {"joints": {"kp": -1}},
        {"joints": {"clearance": float("nan")}},
        {"joints": {"stance_height": 5.0}},
        {"joints": {"wings": 2}},
        {"joints": {"fore_knee": 0.5}},
        {"method": "leapfrog"},
        {"omega": float("nan")},
        {"time_scale": 0.0},
        {"k_T": -1.0},
        {"trajectory_id": -1},
    ],
)
def test_bad_controllers_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        GaitController("horse", **kwargs)


def test_heights_need_a_coupling_that_fixes_the_modes() -> None:
    c = GaitController("horse", n=[[1.0, 0.0, 0.0]] * 4)
    with pytest.raises(ConfigError, match="body"):
        c.step(0.01, body=[0.0, 0.0, 0.0, 0.0])
    c.step(0.01, body=[0.0, 0.0, 0.0])


def test_the_time_scale_converts_both_ways() -> None:
    c = GaitController("horse", time_scale=0.05)
    assert c.seconds(20.0) == pytest.approx(1.0)
    assert c.model_time(0.001) == pytest.approx(0.02)


def test_a_step_costs_microseconds() -> None:
    # A generous floor (benches/control.py measures it: about 1 µs here), in
    # this process's CPU time, which a loaded machine does not stretch.
    c = GaitController("horse", omega=1.5, seed=1)
    step = c.step
    t0 = time.process_time()
    for _ in range(20_000):
        step(0.01)
    per_call = (time.process_time() - t0) / 20_000
    assert per_call < 50e-6, per_call


def test_a_heights_fed_controller_is_the_modes_fed_one_in_every_output_and_its_state() -> None:
    # Fed the heights of a moving body, the controller recovers the modes
    # (to rounding) and so gives the modes-fed controller's whole output at
    # every step, events and stance included, and the same carried state.
    rng = np.random.default_rng(4)
    init = [1.0, 2.0, 4.0, 5.0]
    a = GaitController("horse", omega=1.3, init=init, seed=2)
    b = GaitController("horse", omega=1.3, init=init, seed=2)
    assert b.takes_heights
    fields = ("t", "omega", "phase", "phase_unwrapped", "touchdown", "liftoff", "mu", "dmu")
    events = 0
    for k in range(600):
        mu = 0.2 * np.sin(0.02 * k + np.array([0.0, 1.0, 2.0])) + 0.01 * rng.standard_normal(3)
        oa, ob = a.step(0.01, body=mu), b.step(0.01, body=ref.COUPLING @ mu)
        for f in fields:
            x, y = np.asarray(getattr(oa, f), float), np.asarray(getattr(ob, f), float)
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-11, err_msg=f"{f} at step {k}")
            assert np.array_equal(np.isnan(x), np.isnan(y)), (f, k)
        assert np.array_equal(oa.stance, ob.stance), k
        np.testing.assert_allclose(oa.joints, ob.joints, rtol=0, atol=1e-10)
        events += int(np.isfinite(oa.touchdown).sum())
    assert events >= 4  # the legs went round: the events were compared, not only NaNs
    sa, sb = a.state, b.state
    assert (sa.step, sa.dt, sa.origin, sa.method, sa.seed) == (
        sb.step,
        sb.dt,
        sb.origin,
        sb.method,
        sb.seed,
    )
    np.testing.assert_array_equal(sa.ids, sb.ids)
    for name in ("carry", "touchdown", "liftoff"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert x.shape == y.shape and np.array_equal(np.isnan(x), np.isnan(y)), name
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-10, err_msg=name)
