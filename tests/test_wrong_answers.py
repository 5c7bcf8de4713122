"""No silent wrong answer (issue 26, §4): each case refused, or answered truly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.cli import main
from gaitmodes.ramps import find_transitions, loop_widths


def cli(*args, **kwargs):
    return CliRunner().invoke(main, [str(a) for a in args], **kwargs)


def test_a_continuation_reports_branches_inside_the_range_asked_for_only():
    c = gm.continuation("horse", param_range=(1.2, 2.4), switch=False)
    assert c.branches, "the trot and bound branches lie in (1.2, 2.4)"
    for b in c.branches:
        values = [p.value for p in b.points]
        assert 1.2 <= min(values) and max(values) <= 2.4, (b.gait, min(values), max(values))
    # The horse's walk ends at 1.184 by its fold: not in this range, so not reported.
    assert "walk" not in {b.gait for b in c.branches}
    for x in c.bifurcations:
        assert 1.2 <= x.value <= 2.4
    # A branch that reaches an end of the range stops on it, and says so.
    trot = next(b for b in c.branches if b.gait == "trot")
    ends = sorted(
        x.value for x in c.bifurcations if x.type == "end" and c.branches[x.branch] is trot
    )
    assert ends == pytest.approx([1.2, 2.4], abs=1e-9)
    for x in c.bifurcations:
        if x.type == "end" and c.branches[x.branch] is trot:
            assert x.reason == "reached the end of the range (1.2, 2.4)"


def test_a_ramp_that_goes_down_first_labels_its_legs_by_the_sign_of_d_omega():
    # Synthetic windows: ω from 3 down to 0.4 and back; bound above 1.8 going
    # down, trot below; on the way up trot until 2.2, then bound.
    t = np.arange(40.0)
    turn = 19.5
    omega = np.where(t <= turn, 3.0 - 0.13 * t, 3.0 - 0.13 * (39 - t))
    labels = [
        ("bound" if w > 1.8 else "trot") if tt <= turn else ("bound" if w > 2.2 else "trot")
        for tt, w in zip(t, omega, strict=True)
    ]
    tr = find_transitions(t, omega, labels, turn, first="down")
    assert [(x.direction, x.from_gait, x.to_gait) for x in tr] == [
        ("down", "bound", "trot"),
        ("up", "trot", "bound"),
    ]
    [w] = loop_widths(tr)
    assert w["gaits"] == "trot/bound" and w["width"] > 0
    with pytest.raises(gm.ConfigError, match="first = 'sideways'"):
        find_transitions(t, omega, labels, turn, first="sideways")


def test_the_robot_ramp_from_a_higher_omega_goes_down_first():
    pytest.importorskip("mujoco")
    from gaitmodes.robot import ramp

    r = ramp("horse", omega_range=(2.0, 1.0), rate=0.05, width=4.0, step=2.0, body="model")
    assert r.first == "down"
    early = r.t_mid <= r.t_turn
    assert set(r.direction[early]) == {"down"} and set(r.direction[~early]) == {"up"}
    # ω falls before the turn and rises after it.
    assert np.all(np.diff(r.omega_mid[early]) < 0) and np.all(np.diff(r.omega_mid[~early]) > 0)
    d = r.to_dict()
    assert [w["direction"] for w in d["windows"]] == list(r.direction)
    for x in r.transitions:
        assert x.direction == ("down" if x.t <= r.t_turn else "up")


def _saved(tmp_path, **changes):
    st = gm.simulate("horse", 1.5, t_end=100.0, window=50.0).state
    st.save(tmp_path / "s.npz")
    with np.load(tmp_path / "s.npz") as z:
        d = {k: z[k] for k in z.files}
    for k, f in changes.items():
        d[k] = f(d[k])
    np.savez(tmp_path / "bad.npz", **d)
    return tmp_path / "bad.npz"


def test_a_state_whose_rings_were_edited_is_refused_on_loading(tmp_path):
    def with_inf(td):
        td = td.copy()
        td[0, 0, 0] = np.inf
        return td

    def reordered(td):
        td = td.copy()
        td[0, 0, :2] = td[0, 0, 1::-1]
        return td

    def after_padding(td):
        td = td.copy()
        td[0, 1, -1] = 50.0
        return td

    def in_the_future(td):
        td = td.copy()
        last = int(np.isfinite(td[0, 2]).sum()) - 1
        td[0, 2, last] = 1e6
        return td

    for name, edit, why in (
        ("inf", with_inf, "an infinite touchdown time"),
        ("order", reordered, "touchdown times out of order"),
        ("padding", after_padding, "an event after its padding"),
        ("future", in_the_future, "outside the window"),
    ):
        bad = _saved(tmp_path, touchdown=edit)
        with pytest.raises(gm.ConfigError, match=why):
            gm.RunState.load(bad)
        r = cli("simulate", "--t-end", 200, "--from-state", bad)
        assert r.exit_code == 2 and why in r.stderr, (name, r.stderr)

    # A phase outside [0, 2π) or a flag that is neither 0 nor 1: refused too.
    def bad_phase(c):
        c = c.copy()
        c[0, 0] = 7.0
        return c

    with pytest.raises(gm.ConfigError, match=r"a phase outside"):
        gm.RunState.load(_saved(tmp_path, carry=bad_phase))
    # The file as saved loads.
    assert len(gm.RunState.load(tmp_path / "s.npz")) == 1


def test_a_state_remembers_its_model_and_continues_it(tmp_path):
    one = gm.simulate("camel", 1.5, t_end=400.0, window=100.0)
    half = gm.simulate("camel", 1.5, t_end=200.0, window=100.0)
    assert half.state.model == gm.Params.preset("camel")
    half.state.save(tmp_path / "camel.npz")
    assert gm.RunState.load(tmp_path / "camel.npz").model == gm.Params.preset("camel")
    saved = tmp_path / "camel.npz"

    def cont(*more):
        return cli("simulate", "--t-end", 400, "--window", 100, "--from-state", saved, *more)

    # The CLI, without --preset, continues the camel as a camel: one run's bits.
    r = cont("--json")
    assert r.exit_code == 0 and r.stderr == "", r.stderr
    d = json.loads(r.stdout)
    assert d["gait"] == one.gait.gait
    assert d["duty_factor"] == pytest.approx(list(one.gait.duty_factor), abs=0)
    # Asked for another model: it says so, and does as asked.
    r = cont("--preset", "horse")
    assert r.exit_code == 0
    assert r.stderr == (
        "note: --from-state was saved from a run of camel; continuing with horse, as asked\n"
    )
    # The API warns.
    with pytest.warns(gm.ModelChangeWarning, match="saved from a run of camel"):
        gm.simulate("horse", 1.5, t_end=300.0, state=half.state)


def test_indexing_a_state_past_its_end_raises():
    st = gm.ensemble("horse", 1.5, n=8, t_end=20.0, window=10.0).state
    assert len(st[7]) == 1 and len(st[-8]) == 1
    np.testing.assert_array_equal(st[-1].carry, st[7].carry)
    for j in (8, -9, 100):
        with pytest.raises(IndexError, match="the state holds 8"):
            st[j]


def test_the_controller_refuses_what_simulate_refuses():
    with pytest.raises(gm.ConfigError, match="omega = -1"):
        gm.GaitController("horse", omega=-1.0)
    c = gm.GaitController("horse", omega=1.5)
    with pytest.raises(gm.ConfigError, match="omega = 1000000"):
        c.step(0.01, omega=1e6)
    with pytest.raises(gm.ConfigError, match="omega"):
        c.step(0.01, omega=math.nan)
    with pytest.raises(gm.ConfigError, match=r"body mode 0 = 1e300: allowed a finite number"):
        c.step(0.01, body=[1e300, 0.0, 0.0])
    with pytest.raises(gm.ConfigError, match="body height 2"):
        c.step(0.01, body=[0.0, 0.0, -math.inf, 0.0])
    out = c.step(0.01, omega=50.0)  # ω·dt = 0.5: the bound itself
    assert np.isfinite(out.phase).all()
    for _ in range(100):
        out = c.step(0.01, body=[0.1, -0.1, 0.05])
    assert np.isfinite(out.phase).all() and np.isfinite(c.y).all()


def test_the_gym_environment_refuses_bad_actions_and_weights():
    pytest.importorskip("mujoco")
    pytest.importorskip("gymnasium")
    from gaitmodes.robot.env import OMEGA_RANGE, GaitEnv

    assert GaitEnv.omega_of([1.0]) == OMEGA_RANGE[1]
    assert GaitEnv.omega_of(np.array([7.0])) == OMEGA_RANGE[1]  # clipped to the box
    for bad in ([0.1, 0.2], np.zeros((1, 2)), [], "fast", [math.nan]):
        with pytest.raises(gm.ConfigError, match="action"):
            GaitEnv.omega_of(bad)
    with pytest.raises(gm.ConfigError, match="omega = -1"):
        GaitEnv.action_for(-1.0)
    a = GaitEnv.action_for(2.5)
    assert -1.0 <= a[0] <= 1.0 and GaitEnv.omega_of(a) == pytest.approx(2.5)
    with pytest.raises(gm.ConfigError, match="energy_weight = nan"):
        GaitEnv(energy_weight=math.nan)


@pytest.mark.parametrize(
    ("setting", "fragment"),
    [
        ("k_B=1e308", "--dt = 0.01: allowed dt < 1.49012e-162"),
        ("k_B=1e200", "--dt = 0.01: allowed dt < "),
        ("gamma_B=1e308", "--dt = 0.01: allowed dt < 2e-308"),
        ("k_P=1e300", "stability limit of mode P"),
    ],
)
def test_a_stiffness_that_makes_the_step_unstable_is_refused_naming_dt(setting, fragment):
    r = cli("simulate", "--t-end", 1e5, "--set", setting)
    assert r.exit_code == 2, r.stderr
    assert fragment in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr


def test_the_robot_states_one_limit_of_its_run_length():
    pytest.importorskip("mujoco")
    a = cli("robot", "run", "--t-end", 1e9)
    b = cli("robot", "run", "--t-end", 1e6)
    assert a.exit_code == b.exit_code == 2
    tail = lambda s: s.split(": allowed ", 1)[1]  # noqa: E731
    assert tail(a.stderr) == tail(b.stderr)
    assert "model units at this time scale" in a.stderr
