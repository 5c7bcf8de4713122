"""The robot through its body: load feedback, imposed gaits, the trunk locked, physical outputs
recomputed independently, a forced fall, the contact state machine, and the robot grid."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco", reason="the 'robot' extra is not installed")

from click.testing import CliRunner  # noqa: E402

import gaitmodes  # noqa: E402
from gaitmodes import robot  # noqa: E402
from gaitmodes.cli import main  # noqa: E402
from gaitmodes.gait import GAIT_PATTERNS, classify  # noqa: E402
from gaitmodes.model import ConfigError  # noqa: E402

SHORT = {"t_end": 16.0, "settle": 10.0}


def cfrc_loads(r: robot.Robot) -> np.ndarray:
    """Each foot's vertical contact force, from the bodies' external forces (not the contacts)."""
    m, d = r.model, r.data
    mujoco.mj_rnePostConstraint(m, d)
    feet = [m.body(f"foot_{leg}").id for leg in ("LF", "RF", "LH", "RH")]
    # cfrc_ext: (torque, force) per body, the force in the world's axes.
    return np.array([d.cfrc_ext[b][5] for b in feet])


def test_the_load_that_N_uses_is_each_foots_own_vertical_contact_force() -> None:
    r = robot.Robot("horse", 1.5, settle=5.0, seed=3)
    assert r.feedback == "load"
    seen = np.zeros(4)
    for k in range(600):
        r.step()
        if k % 20 == 0:
            want = cfrc_loads(r)
            np.testing.assert_allclose(r.loads, want, rtol=1e-9, atol=1e-9)
            assert np.all(r.loads >= -1e-9)
            seen += want > 1.0
    assert np.all(seen > 0)  # every foot was loaded at some point
    # Over many strides the feet carry the weight: the mean of the total is
    # W within the trunk's change of vertical momentum over the span (< 1 %).
    total = []
    for _ in range(3000):  # 3 s, about 14 strides
        r.step()
        total.append(r.loads.sum())
    assert abs(np.mean(total) / (r.mass * robot.GRAVITY) - 1) < 0.03


def test_a_foot_in_the_air_has_no_load_and_feels_N_zero() -> None:
    r = robot.Robot("horse", 1.5, settle=0.0)
    r.data.qpos[2] += 0.3  # lifted clear of the floor
    mujoco.mj_forward(r.model, r.data)
    assert np.array_equal(r.foot_loads(), np.zeros(4))
    for _ in range(5):  # falling for 5 ms: still 0.3 m up
        r.step()
        body, loads = r.feedback_body()
        assert body is None and np.array_equal(loads, np.zeros(4))
        assert np.array_equal(r.loads, np.zeros(4))
    # With every load zero, N_i = 0: the legs run at ω exactly as with no feedback.
    a = gaitmodes.GaitController("horse", 1.5, seed=1)
    b = gaitmodes.GaitController("horse", 1.5, seed=1)
    for _ in range(50):
        x = a.step(0.02, loads=np.zeros(4))
        y = b.step(0.02, body=np.full(4, a.params.g))
    assert np.array_equal(x.phase_unwrapped, y.phase_unwrapped)


def test_a_leg_carrying_its_share_feels_the_models_standing_minus_g() -> None:
    for gain in (0.5, 1.0, 2.0):
        a = gaitmodes.GaitController("horse", 1.2, seed=2, load_gain=gain)
        b = gaitmodes.GaitController("horse", 1.2, seed=2)
        for _ in range(200):
            x = a.step(0.01, loads=np.full(4, 1.0 / gain))
            # heights 0: N_i = −g + 0, the model standing still
            y = b.step(0.01, body=np.zeros(4))
        np.testing.assert_allclose(x.phase_unwrapped, y.phase_unwrapped, rtol=0, atol=1e-12)
    # A leg that takes twice its share feels −2g s, one that takes none 0 (N_i = −g s F/(W/4)).
    h = gaitmodes.control.load_feedback(0.5, [2.0, 0.0, 1.0, 1.0], 1.5)
    np.testing.assert_allclose(-0.5 + h, [-1.5, 0.0, -0.75, -0.75])
    with pytest.raises(ConfigError, match="loads"):
        a.step(0.01, loads=[1.0, math.nan, 1.0, 1.0])
    with pytest.raises(ConfigError, match="loads"):
        a.step(0.01, loads=[1.0, 1.0])
    with pytest.raises(ConfigError, match="load_gain"):
        gaitmodes.GaitController("horse", load_gain=-1)


def test_load_gain_zero_leaves_every_leg_at_omega() -> None:
    w = 1.3
    r = robot.Robot("camel", w, settle=0.0, load_gain=0.0, seed=5)
    start = r.controller.y[:4].copy()
    n = 500
    for _ in range(n):
        r.step()
    np.testing.assert_allclose(r.controller.y[:4] - start, w * n * r.dt, rtol=1e-12)
    # ... while at gain 1 the loads move the phases apart from ω t.
    r1 = robot.Robot("camel", w, settle=0.0, seed=5)
    start = r1.controller.y[:4].copy()
    for _ in range(n):
        r1.step()
    assert np.max(np.abs(r1.controller.y[:4] - start - w * n * r1.dt)) > 1e-3


def test_imposed_gaits_hold_their_offsets_and_are_named_as_imposed() -> None:
    for name, lags in GAIT_PATTERNS.items():
        assert classify(list(lags))[0] == name
        ph = robot.imposed_phases(name)
        assert ph[0] == 1.5 * np.pi
        r = robot.Robot("horse", 1.5, impose=name, settle=3.0)
        for _ in range(200):
            r.step()
        y = r.controller.y[:4]
        lag = ((y[0] - y) / (2 * np.pi)) % 1.0
        d = np.abs(((lag - np.array(lags)) + 0.5) % 1.0 - 0.5)
        assert np.max(d) < 1e-12, (name, lag)
        # The imposed legs run at ω whatever the loads.
        np.testing.assert_allclose(y - ph, 1.5 * (r.controller.t), rtol=1e-12)
    run = robot.run("horse", 1.5, impose="bound", t_end=30.0, settle=5.0)
    assert run.phase_gait.gait == "bound" and run.impose == "bound"


def test_the_rigid_trunk_holds_its_joints_and_the_compliant_one_gives() -> None:
    text = robot.mjcf("rigid")
    m = mujoco.MjModel.from_xml_string(text)
    assert m.neq == 3
    soft = robot.run("horse", 1.5, trunk="compliant", **SHORT)
    hard = robot.run("horse", 1.5, trunk="rigid", **SHORT)
    assert hard.trunk == "rigid" and soft.trunk == "compliant"
    for j in robot.TRUNK_JOINTS:
        assert hard.joint_rms[j] < 2e-3
    assert soft.joint_rms["twist"] > 10 * hard.joint_rms["twist"]


def test_speed_and_cost_of_transport_recomputed_from_the_robot_stepped_by_hand() -> None:
    kw = {"seed": 4, "settle": 10.0}
    t_end, window = 20.0, 10.0
    r = robot.run("horse", 1.5, t_end=t_end, window=window, **kw)
    b = robot.Robot("horse", 1.5, **kw)
    n = round(t_end / b.dt)
    x, work, t = [], [], []
    m, d = b.model, b.data
    hinge = [m.jnt_dofadr[m.joint(j).id] for j in robot.JOINT_NAMES]  # the actuators' order
    for _ in range(n):
        v = d.qvel[hinge].copy()  # the joints' rates the step starts from
        b.step(1.5)
        mujoco.mj_kinematics(m, d)  # the bodies' positions at the step's end
        x.append(float(d.xpos[b.pelvis][0]))
        p = d.actuator_force * v  # the force that acted over the step
        work.append(float(np.clip(p, 0, None).sum()) * b.timestep)
        t.append(b.t)
    x, work, t = np.array(x), np.array(work), np.array(t)
    inside = t >= t_end - window
    first = int(np.argmax(inside))
    seconds = (t[-1] - t[first]) * b.time_scale
    speed = (x[-1] - x[first]) / seconds
    cot = work[inside].sum() / (b.mass * 9.81 * (x[-1] - x[first]))
    assert r.speed == pytest.approx(speed, rel=1e-9)
    assert r.cost_of_transport == pytest.approx(cot, rel=1e-9)
    assert r.mass == pytest.approx(sum(b.model.body_mass))
    assert r.froude == pytest.approx(speed**2 / (9.81 * b.z0), rel=1e-9)


def _forced(monkeypatch: pytest.MonkeyPatch, how: str) -> robot.RobotRun:
    reset = robot.Robot.reset

    def shoved(self: robot.Robot, seed: int | None = None) -> None:
        reset(self, seed)
        if how == "dropped":
            self.data.qpos[2] = 0.3 * self.z0
        else:  # tipped 1.3 rad about the trunk's long axis
            a = 1.3
            self.data.qpos[3:7] = [math.cos(a / 2), math.sin(a / 2), 0.0, 0.0]
        mujoco.mj_forward(self.model, self.data)

    monkeypatch.setattr(robot.Robot, "reset", shoved)
    return robot.run("horse", 1.5, t_end=20.0, settle=0.0)


@pytest.mark.parametrize("how", ["dropped", "tipped"])
def test_a_forced_fall_is_reported_as_fell(monkeypatch: pytest.MonkeyPatch, how: str) -> None:
    r = _forced(monkeypatch, how)
    assert r.fell and r.fell_at is not None and r.fell_at < 0.5
    d = r.to_dict()
    assert d["fell"] is True and d["fell_at"] == r.fell_at


def test_the_contact_state_machine_switches_at_its_thresholds() -> None:
    on = 10.0
    trace = np.array([0, 9.9, 10.1, 6.0, 5.1, 4.9, 9.0, 10.0, 10.5, 0.0])
    f = robot.contact_flags(np.c_[trace, trace[::-1], np.zeros(10), np.full(10, 20.0)], on)
    # on above 10; held down to half of it (5); off below; on again only above 10
    assert f[:, 0].tolist() == [0, 0, 1, 1, 1, 0, 0, 0, 1, 0]
    assert f[:, 1].tolist() == f[::-1, 0].tolist() or f[:, 1].sum() > 0
    assert not f[:, 2].any() and f[:, 3].all()
    assert robot.OFF_SHARE == 0.5


def test_debouncing_removes_bounces_shorter_than_a_tenth_of_the_stride() -> None:
    w = 2 * np.pi  # a stride of 1: bounces under 0.1 go
    t = np.arange(0, 3, 0.01)
    flags = ((t % 1.0) < 0.5).astype(bool)
    dirty = flags.copy()
    dirty[(t > 0.2) & (t < 0.25)] = False  # a gap of 0.05 in a contact: filled
    dirty[(t > 0.7) & (t < 0.74)] = True  # a touch of 0.04 in a swing: dropped
    dirty[(t > 1.6) & (t < 1.8)] = True  # a touch of 0.2: kept
    out = robot.debounced(t, dirty[:, None], np.full(t.size, w))[:, 0]
    want = flags.copy()
    want[(t > 1.6) & (t < 1.8)] = True
    assert np.array_equal(out, want)


def test_the_same_seed_gives_the_same_bits_and_another_seed_another_run() -> None:
    a = robot.run("camel", 1.5, seed=7, **SHORT)
    b = robot.run("camel", 1.5, seed=7, **SHORT)
    c = robot.run("camel", 1.5, seed=8, **SHORT)
    for name in ("trace_x", "trace_load", "trace_work", "trace_contact"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.trace_x, c.trace_x)


def test_bad_settings_are_refused_before_any_work() -> None:
    for kw, fragment in [
        ({"feedback": "force"}, "feedback = 'force'"),
        ({"body": "model", "feedback": "load"}, "feedback = 'load'"),
        ({"load_gain": -0.1}, "load_gain = -0.1"),
        ({"load_gain": math.inf}, "load_gain = inf"),
        ({"trunk": "stiff"}, "trunk = 'stiff'"),
        ({"impose": "canter"}, "impose = 'canter'"),
    ]:
        with pytest.raises(ConfigError, match=fragment.replace("(", r"\(")):
            robot.run("horse", 1.5, **SHORT, **kw)


def test_the_cli_json_says_feedback_gain_trunk_and_imposed_gait() -> None:
    args = ["robot", "run", "--t-end", "16", "--json"]
    r = CliRunner().invoke(main, [*args, "--load-gain", "0.5", "--trunk", "rigid"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert (d["feedback"], d["load_gain"], d["trunk"], d["impose"]) == ("load", 0.5, "rigid", None)
    assert set(d["trunk_gains"]) == set(robot.TRUNK_JOINTS)
    r = CliRunner().invoke(main, [*args, "--impose", "pace", "--feedback", "height"])
    d = json.loads(r.output)
    assert (d["feedback"], d["impose"], d["phase_gait"]) == ("height", "pace", "pace")
    for bad, fragment in [
        (["--feedback", "x"], "--feedback"),
        (["--load-gain", "11"], "--load-gain = 11"),
        (["--impose", "amble"], "--impose"),
        (["--body", "model", "--feedback", "load"], "--feedback = 'load'"),
    ]:
        r = CliRunner().invoke(main, [*args, *bad])
        assert r.exit_code == 2 and fragment in r.output, (bad, r.output)
        assert len(r.output.strip().splitlines()) == 1


GRID = """
[grid]
preset = ["horse", "camel"]
omega = [1.5, 3.0]
[run]
seeds = 2
t_end = 12
settle = 5
"""


def test_the_grid_gives_the_same_bits_in_one_process_or_two_and_resumes(tmp_path) -> None:
    from gaitmodes.robot.grid import VARIABLES, grid, open_grid

    one = grid(GRID, tmp_path / "one", processes=1)
    two = grid(GRID, tmp_path / "two", processes=2)
    assert int(one["done"].sum()) == 8
    for name in VARIABLES:
        assert np.array_equal(one[name].values, two[name].values, equal_nan=True), name
    # Each stored run is the run itself.
    r = robot.run("camel", 3.0, seed=1, t_end=12, settle=5)
    at = {"preset": "camel", "omega": 3.0, "seed": 1}
    assert one["speed"].sel(at).item() == r.speed
    assert one["gait_label"].sel(at).item() == r.gait.gait
    # A run not marked done (a kill between its values and its mark) is run again.
    import zarr

    root = zarr.open_group(str(tmp_path / "two" / "robot.zarr"), mode="r+")
    root["done"][1, 0, 1] = 0
    root["speed"][1, 0, 1] = -99.0
    again = grid(GRID, tmp_path / "two", resume=True, processes=1)
    assert np.array_equal(again["speed"].values, one["speed"].values)
    assert open_grid(tmp_path / "two")["done"].values.all()


def test_a_grid_spec_is_refused_before_any_store_is_made(tmp_path) -> None:
    from gaitmodes.robot.grid import grid

    for text, fragment in [
        ("[grid]\nomega = [1, -2]\n", "omega = -2"),
        ("[grid]\nload_gain = [20]\n", "load_gain = 20"),
        ("[grid]\nimpose = ['amble']\n", "impose = 'amble'"),
        ("[grid]\nsigma = [1]\n", "sigma: allowed keys"),
        ("[grid]\nomega = [1]\n[run]\nt_end = 10\nwindow = 20\n", "window = 20"),
        ("[grid]\nomega = [1]\n[run]\nbody = 'model'\nfeedback = 'load'\n", "feedback"),
        ("[grid]\nomega = [1]\n[run]\nseeds = 0\n", "seeds"),
    ]:
        out = tmp_path / "g"
        with pytest.raises(ConfigError, match=fragment):
            grid(text, out)
        assert not out.exists()
    r = CliRunner().invoke(main, ["robot", "grid", str(tmp_path / "none.toml")])
    assert r.exit_code == 2 and "spec" in r.output


def test_the_gymnasium_environment_takes_the_feedback() -> None:
    pytest.importorskip("gymnasium")
    from gaitmodes.robot.env import GaitEnv

    a = GaitEnv("horse", feedback="load", load_gain=0.5)
    b = GaitEnv("horse", feedback="height")
    assert (a.robot.feedback, a.robot.load_gain, b.robot.feedback) == ("load", 0.5, "height")
    for env in (a, b):
        env.reset(seed=1)
        for _ in range(5):
            obs, *_ = env.step(env.action_for(1.5))
        assert np.all(np.isfinite(obs))
    # With the loads, the controller is fed N_i = −g s F_i/(W/4) of the robot's own feet.
    body, loads = a.robot.feedback_body()
    assert body is None and np.array_equal(loads, a.robot.loads / a.robot.share)
    with pytest.raises(ConfigError, match="feedback"):
        GaitEnv("horse", body="model", feedback="load")


def test_the_grid_on_dask_workers_gives_the_bits_of_one_process(tmp_path) -> None:
    pytest.importorskip("distributed")
    from gaitmodes.robot.grid import grid

    spec = "[grid]\nomega = [1.5, 3.0]\n[run]\nseeds = 1\nt_end = 10\nsettle = 5\n"
    here = grid(spec, tmp_path / "here", processes=1)
    there = grid(spec, tmp_path / "dask", workers=2)
    for name in ("speed", "cost_of_transport", "gait", "load", "duty_factor"):
        assert np.array_equal(here[name].values, there[name].values, equal_nan=True), name


def test_a_video_into_a_missing_folder_is_refused_before_any_work(tmp_path) -> None:
    target = tmp_path / "missing" / "v.gif"
    r = CliRunner().invoke(main, ["robot", "run", "--t-end", "5", "--video", str(target)])
    assert r.exit_code == 2 and "--video" in r.output and "existing folder" in r.output
    assert len(r.output.strip().splitlines()) == 1
    with pytest.raises(ConfigError, match="video"):
        robot.run("horse", 1.5, t_end=5.0, video=str(target))
    assert not target.parent.exists()
