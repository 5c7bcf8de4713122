"""The MuJoCo quadruped: the model file, contact-based gaits, determinism, the CLI."""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

if not os.environ.get("DISPLAY"):
    # Offscreen rendering (the GIF test) by EGL, chosen before MuJoCo is imported.
    os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco", reason="the 'robot' extra is not installed")

from click.testing import CliRunner  # noqa: E402

from gaitmodes import robot  # noqa: E402
from gaitmodes.cli import main  # noqa: E402
from gaitmodes.model import ConfigError  # noqa: E402

LEGS = ("LF", "RF", "LH", "RH")


def parsed() -> ET.Element:
    return ET.parse(robot.model_path()).getroot()


def test_the_model_file_is_a_free_floating_quadruped_with_a_compliant_trunk() -> None:
    m = mujoco.MjModel.from_xml_path(robot.model_path())
    # Free-floating: the trunk's root body has a free joint, nothing welds it.
    root = m.body("pelvis")
    assert m.body_parentid[root.id] == 0
    assert m.jnt_type[m.body_jntadr[root.id]] == mujoco.mjtJoint.mjJNT_FREE
    assert m.neq == 0
    # Compliant roll, twist, pitch hinges about x, x and y.
    axes = {"roll": (1, 0, 0), "twist": (1, 0, 0), "pitch": (0, -1, 0)}
    for name, axis in axes.items():
        j = m.joint(name)
        assert m.jnt_type[j.id] == mujoco.mjtJoint.mjJNT_HINGE
        assert tuple(m.jnt_axis[j.id]) == axis
    # Four legs of hip, knee (and a passive ankle), a foot each with a touch sensor.
    for leg in LEGS:
        for j in ("hip", "knee", "ankle"):
            assert m.joint(f"{j}_{leg}").id >= 0
        assert m.sensor(f"touch_{leg}").type == mujoco.mjtSensor.mjSENS_TOUCH
        assert m.geom(f"foot_{leg}").contype == 1
    assert m.nu == 8


def test_masses_and_ranges_are_as_written() -> None:
    m = mujoco.MjModel.from_xml_path(robot.model_path())
    # The total mass against the file's own numbers, read without MuJoCo.
    root = parsed()
    defaults = {
        d.get("class"): float(g.get("mass"))
        for d in root.iter("default")
        for g in d.findall("geom")
        if g.get("mass")
    }
    total = 0.0
    for g in root.find("worldbody").iter("geom"):
        if g.get("name") == "floor":
            continue
        total += float(g.get("mass") or defaults[g.get("class")])
    assert mujoco.mj_getTotalmass(m) == pytest.approx(total, rel=1e-12)
    assert 5 < total < 30  # a dog-sized robot
    # Each knee's range lets it bend the way the joint map bends it, and no other.
    c = robot.Robot("horse", 1.5, settle=0)
    jm = c.controller.joint_map
    for i, leg in enumerate(LEGS):
        lo, hi = m.jnt_range[m.joint(f"knee_{leg}").id]
        sign = jm["fore_knee"] if i < 2 else jm["hind_knee"]
        assert (hi > 1.0 and lo > -0.2) if sign > 0 else (lo < -1.0 and hi < 0.2), leg
        # Every target of a stride lies inside the joints' ranges.
        for th in np.linspace(0, 2 * np.pi, 73):
            hip, knee = c.controller.targets(np.full(4, th))[i]
            hlo, hhi = m.jnt_range[m.joint(f"hip_{leg}").id]
            assert hlo < hip < hhi and lo < knee < hi, (leg, th)
    for name in robot.TRUNK_JOINTS:
        lo, hi = m.jnt_range[m.joint(name).id]
        assert lo < 0 < hi


def test_the_trunk_gains_follow_the_documented_rule() -> None:
    r = robot.Robot("camel", 1.5, settle=0)
    g = r.gains
    weight = r.mass * robot.GRAVITY
    c = r.controller.joint_map["clearance"]
    # The levers from the file: the hips' offsets.
    sites = {s.get("name"): [float(v) for v in s.get("pos").split()] for s in parsed().iter("site")}
    side = abs(sites["hip_LF"][1])
    along = abs(sites["hip_LF"][0])
    p = r.params
    for x, (k, gam, lever) in enumerate(
        [(p.k_P, p.gamma_P, side), (p.k_T, p.gamma_T, side), (p.k_B, p.gamma_B, along)]
    ):
        want_k = robot.TRUNK_STIFFENING * k * weight / 4 * lever**2 / c
        assert g.stiffness[x] == pytest.approx(want_k, rel=1e-12)
        assert g.damping[x] == pytest.approx(gam * math.sqrt(want_k * g.inertia[x] / k), rel=1e-12)
        # ... and MuJoCo holds them.
        jid = r.model.joint(robot.TRUNK_JOINTS[x]).id
        assert r.model.jnt_stiffness[jid] == pytest.approx(want_k)
    # The camel's roll is damped less than its twist, as its γ say.
    assert g.damping[0] / math.sqrt(g.stiffness[0] * g.inertia[0]) < g.damping[1] / math.sqrt(
        g.stiffness[1] * g.inertia[1]
    )


@pytest.mark.parametrize(
    ("preset", "omega"),
    [
        ("horse", 1.5),
        ("horse", 3.0),
        ("camel", 1.5),
        ("camel", 3.0),
        ("horse", 0.7),
        ("camel", 0.7),
    ],
)
def test_with_the_model_body_the_contacts_show_the_phases_gait(preset: str, omega: float) -> None:
    r = robot.run(preset, omega, t_end=200.0, body="model", seed=0)
    assert not r.fell
    assert (
        r.phase_gait.gait
        == {0.7: "walk", 1.5: {"horse": "trot", "camel": "pace"}[preset], 3.0: "bound"}[omega]
    )
    assert r.gait.gait == r.phase_gait.gait


def test_without_the_reach_reflex_the_walk_stands_but_its_hind_feet_touch_down_off_the_phases():
    # docs/robot.md, "The walk": the trunk tips, a stance foot loses its load
    # and the hind feet touch down three times a stride. The robot still
    # walks on its feet.
    r = robot.run("horse", 0.7, t_end=200.0, body="model", seed=0, reach=False)
    assert not r.reach and not r.fell
    assert r.phase_gait.gait == "walk"
    assert r.gait.gait != "walk"
    assert min(r.gait.n_touchdowns[2:]) > 2 * max(r.phase_gait.n_touchdowns[2:])


def test_the_reach_reflex_is_each_legs_own_and_bounded():
    # Recomputed here from each leg's own stance and touch alone: first on
    # the floor (the walk: feet loaded and unloaded), then with the floor's
    # contacts removed, where no foot is ever loaded, so that a leg in
    # stance reaches down at REACH_RATE up to REACH_MAX and lets go in swing.
    r0 = robot.Robot("horse", 0.7, body="model", settle=50)
    assert r0.reach and not robot.Robot("horse", 1.5, body="physics", settle=0).reach
    ext = np.zeros(4)
    h = r0.timestep
    seen = []
    for k in range(6000):
        if k == 3000:
            r0.model.geom_conaffinity[r0.model.geom("floor").id] = 0
        touch = r0.data.sensordata[:4].copy()
        out, _, _ = r0.step()
        unloaded = out.stance & (touch < r0.touch_on)
        rate = np.where(
            out.stance, np.where(unloaded, 0.0, 1.0 / robot.REACH_HOLD), 1.0 / robot.REACH_RELEASE
        )
        ext = np.clip(ext + h * (robot.REACH_RATE * unloaded - rate * ext), 0, robot.REACH_MAX)
        ext[ext < robot.REACH_MIN] = 0.0
        np.testing.assert_allclose(r0.extension, ext, rtol=0, atol=1e-12)
        # The drives' targets put each foot lower by its extension.
        for i in range(4):
            x0, z0 = r0.controller.forward_kinematics(*out.joints[i])
            x, z = r0.controller.forward_kinematics(*r0.data.ctrl[2 * i : 2 * i + 2])
            assert x == pytest.approx(x0, abs=1e-9) and z == pytest.approx(z0 - ext[i], abs=1e-9)
        seen.append(ext.copy())
    seen = np.array(seen)
    on_floor, lifted = seen[:3000], seen[3000:]
    # On the floor the walk's feet reach (the fore feet of a tipping trunk
    # to the limit) and let go again.
    assert on_floor.max() > 0 and (on_floor == 0).any(axis=0).all()
    assert lifted.max() == robot.REACH_MAX  # a stance long enough reaches the limit
    assert (lifted == 0).any(axis=0).all()  # and every leg let go in swing


def test_the_reach_reflex_is_refused_unless_a_flag() -> None:
    with pytest.raises(ConfigError, match=r"^reach = 'yes': allowed True, False or None"):
        robot.Robot("horse", 1.5, reach="yes", settle=0)  # type: ignore[arg-type]


def test_stance_comes_from_the_contacts_not_the_phases() -> None:
    # Lift the floor's contacts away: the phases still step, the feet never touch.
    r0 = robot.Robot("horse", 1.5, body="model", settle=50)
    floor = r0.model.geom("floor").id
    r0.model.geom_conaffinity[floor] = 0
    stances = set()
    for _ in range(500):
        out, touch, _ = r0.step()
        assert not touch.any()
        stances.add(tuple(out.stance))
    assert len(stances) >= 3  # the phases went through their stances meanwhile
    flags = np.array(
        [[0, 0, 0, 0]] * 10 + [[1, 0, 0, 0]] * 3 + [[0] * 4] * 10 + [[1, 1, 1, 1]] * 20
    )
    t = np.arange(len(flags)) * 0.05
    td, lo = robot.contact_events(t, flags.astype(bool), np.full(len(t), 6.0))
    # A contact of 0.15 (under 10 % of a 1.05 stride) is a bounce; the long one counts.
    assert [len(x) for x in td] == [1, 1, 1, 1]
    assert td[0][0] == pytest.approx(t[23])
    assert [len(x) for x in lo] == [0, 0, 0, 0]


def test_a_run_is_deterministic_at_a_fixed_seed() -> None:
    a = robot.run("horse", 1.5, t_end=40.0, body="physics", seed=5)
    b = robot.run("horse", 1.5, t_end=40.0, body="physics", seed=5)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert a.trace_x.tobytes() == b.trace_x.tobytes()
    c = robot.run("horse", 1.5, t_end=40.0, body="physics", seed=6)
    assert c.trace_x.tobytes() != a.trace_x.tobytes()


def test_the_cli_gives_the_issues_json_and_refuses_bad_input() -> None:
    r = CliRunner().invoke(
        main,
        [
            "robot",
            "run",
            "--preset",
            "camel",
            "--omega",
            "1.5",
            "--t-end",
            "60",
            "--body",
            "model",
            "--seed",
            "3",
            "--json",
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    for key in (
        "gait",
        "duty_factor",
        "phase_lag",
        "stride_period",
        "fell",
        "speed",
        "cost_of_transport",
        "phase_gait",
        "mode_rms",
        "status",
        "success",
        "message",
        "trunk",
        "time_scale",
    ):
        assert key in d, key
    assert len(d["duty_factor"]) == 4 and d["body"] == "model" and d["seed"] == 3
    assert d["reach"] is True  # the model body's default
    for args, fragment in [
        (["--omega", "-1"], "--omega = -1.0: allowed"),
        (["--t-end", "nan"], "--t-end = nan"),
        (["--body", "rigid"], "--body = 'rigid'"),
        (["--time-scale", "1e9"], "--time-scale = 1000000000.0"),
        (["--video", "x.avi"], "--video = 'x.avi'"),
        (["--set", "k_B=-2"], "k_B = -2.0"),
        (["--stiffness-scale", "inf"], "--stiffness-scale = inf"),
        (["--set", "n=[[1,0,0],[1,0,0],[1,0,0],[1,0,0]]"], "n = [[1.0, 0.0, 0.0]"),
    ]:
        r = CliRunner().invoke(main, ["robot", "run", *args])
        assert r.exit_code == 2 and r.output.startswith(f"error: {fragment}"), (args, r.output)
        assert len(r.output.strip().splitlines()) == 1


def test_without_mujoco_the_cli_exits_3_with_the_install_command(monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)
    r = CliRunner().invoke(main, ["robot", "run"])
    assert r.exit_code == 3 and "pip install 'gaitmodes[robot]'" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1


def test_a_short_ramp_reports_as_hysteresis_does() -> None:
    r = CliRunner().invoke(
        main,
        [
            "robot",
            "ramp",
            "--preset",
            "horse",
            "--from",
            "1.5",
            "--to",
            "3.0",
            "--rate",
            "0.05",
            "--width",
            "12",
            "--step",
            "6",
            "--json",
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert {"transitions", "hysteresis", "windows", "trunk"} <= set(d)
    assert (d["status"], d["success"]) in {("ok", True), ("fell", True)}
    assert d["reach"] is False  # the physical body's default
    w = d["windows"]
    assert w[0]["direction"] == "up" and w[-1]["direction"] == "down"
    assert max(x["omega"] for x in w) <= 3.0 + 1e-9
    for tr in d["transitions"]:
        assert {"direction", "omega", "from", "to", "t"} <= set(tr)


def test_the_bad_ramps_are_refused() -> None:
    with pytest.raises(ConfigError, match="rate"):
        robot.ramp("horse", rate=0.0)
    with pytest.raises(ConfigError, match=r"omega_range = \(1.0, 1.0\): allowed \(a, b\)"):
        robot.ramp("horse", omega_range=(1.0, 1.0))
    # The old spelling, and the old name, for one release.
    with pytest.warns(DeprecationWarning, match="omega_from=, omega_to="):
        with pytest.raises(ConfigError, match="omega_range"):
            robot.ramp("horse", omega_from=1.0, omega_to=1.0)
    with pytest.warns(DeprecationWarning, match="gaitmodes.robot.sweep is deprecated"):
        with pytest.raises(ConfigError, match="rate"):
            robot.sweep("horse", rate=0.0)
    with pytest.warns(DeprecationWarning, match="RobotSweep"):
        assert robot.RobotSweep is robot.RobotRamp
    r = CliRunner().invoke(main, ["robot", "sweep", "--rate", "0"])
    assert r.exit_code == 2 and "deprecated" in r.output, r.output


def test_a_gif_of_the_run_is_written(tmp_path) -> None:
    from PIL import Image

    path = tmp_path / "r.gif"
    try:
        robot.run(
            "horse", 3.0, t_end=30.0, body="model", video=str(path), video_seconds=0.5, fps=20
        )
    except robot.MissingExtra as exc:  # no EGL: everything else still works (the tests above)
        pytest.skip(f"offscreen rendering is not available here: {exc}")
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 10  # 0.5 s of video at 20 fps
        assert im.size == (640, 480)
        assert im.info["duration"] == 50  # 20 fps
        im.seek(5)
        rgb = np.asarray(im.convert("RGB"))
    # The footfall strip under the picture: each leg's colour appears in it.
    strip = rgb[480 - robot.video.STRIP :]
    from gaitmodes.plot import LEG_COLORS

    for leg, c in LEG_COLORS.items():
        want = np.array([int(255 * x) for x in c])
        assert (np.abs(strip.astype(int) - want).sum(axis=-1) < 30).any(), leg
    assert not list(tmp_path.glob(".*partial*"))  # written aside, then renamed


def test_slow_motion_gives_a_stride_twelve_frames_or_more() -> None:
    for w, tau, fps in [(3.0, 0.05, 20), (1.5, 0.05, 25), (0.3, 0.05, 25), (4.0, 0.02, 10)]:
        s = robot.slow_motion(w, tau, fps)
        stride = 2 * math.pi / w * tau
        assert stride * fps * s >= 12
        assert s == 1 or stride * fps * (s - 1) < 12


def test_an_mp4_of_the_run_is_written(tmp_path) -> None:
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = tmp_path / "r.mp4"
    try:
        robot.run(
            "horse", 3.0, t_end=30.0, body="model", video=str(path), video_seconds=0.4, fps=20
        )
    except robot.MissingExtra as exc:
        pytest.skip(f"offscreen rendering is not available here: {exc}")
    frames, seconds = ffmpeg.count_frames_and_secs(str(path))
    assert frames == 8 and seconds == pytest.approx(0.4)  # 0.4 s at 20 fps
    reader = ffmpeg.read_frames(str(path))
    try:
        meta = next(reader)
        assert tuple(meta["size"]) == (640, 480) and meta["fps"] == 20
    finally:
        reader.close()


def test_the_gymnasium_environment_passes_gymnasiums_checks() -> None:
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import gaitmodes.robot.env as genv

    env = gym.make("gaitmodes/Quadruped-v0", preset="horse", settle=20)
    check_env(env.unwrapped, skip_render_check=True)

    def episode() -> list[bytes]:
        obs, _ = env.reset(seed=1)
        assert obs.shape == (len(genv.OBSERVATION),)
        seen = [obs.tobytes()]
        for _ in range(50):
            obs, reward, terminated, _truncated, info = env.step(env.unwrapped.action_for(3.0))
            assert not terminated and math.isfinite(reward)
            seen.append(obs.tobytes())
        assert info["omega"] == pytest.approx(3.0)
        return seen

    assert episode() == episode()  # the same seed and actions: the same observations
    env.close()
