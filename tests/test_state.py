"""Continue a run: a run split into parts equals one run, bit for bit, in every output."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes.model import ConfigError


def bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


def assert_same_result(part: gm.Simulation, whole: gm.Simulation) -> None:
    """Everything the last part reports is what the whole run reports."""
    assert json.dumps(part.to_dict(), sort_keys=True) == json.dumps(whole.to_dict(), sort_keys=True)
    for a, b in [
        (part.final_state, whole.final_state),
        (part.stance_fraction, whole.stance_fraction),
        (part.mode_amplitude, whole.mode_amplitude),
        (part.state.carry, whole.state.carry),
        (part.state.touchdown, whole.state.touchdown),
        (part.state.liftoff, whole.state.liftoff),
    ]:
        assert bits(a) == bits(b)
    for a, b in zip(
        part.touchdowns + part.liftoffs, whole.touchdowns + whole.liftoffs, strict=True
    ):
        assert bits(a) == bits(b)
    assert part.spec.window_span == whole.spec.window_span
    assert part.state.step == whole.state.step and part.state.time == whole.state.time


CASES = [
    # method, sigma, omega: noise with Euler and Heun, a ramp with Heun and RK4.
    ("euler", 0.1, 1.7),
    ("heun", 0.1, [(0.0, 0.6), (200.0, 2.6)]),
    ("rk4", 0.0, [(0.0, 2.6), (200.0, 0.6)]),
]


@pytest.mark.parametrize(("method", "sigma", "omega"), CASES)
@pytest.mark.parametrize("preset", ["horse", "camel"])
def test_two_halves_equal_one_run(method: str, sigma: float, omega: object, preset: str) -> None:
    kw = dict(method=method, sigma=sigma, dt=0.02, seed=4, record="all")
    whole = gm.simulate(preset, omega, t_end=200, window=150, **kw)
    # The window (from t = 50) begins in the first half and goes on.
    first = gm.simulate(preset, omega, t_end=90, window=40, **kw)
    rest = gm.simulate(preset, omega, t_end=200, window=150, state=first.state, **kw)
    assert_same_result(rest, whole)
    # The records: the second part starts with the first part's last state.
    joined = np.concatenate([first.theta_unwrapped[:-1], rest.theta_unwrapped])
    assert bits(joined) == bits(whole.theta_unwrapped)
    assert bits(np.concatenate([first.t[:-1], rest.t])) == bits(whole.t)
    for a, b in [(first.mu, whole.mu), (first.dmu, whole.dmu)]:
        assert bits(a) == bits(b[: len(a)])


@pytest.mark.parametrize(("method", "sigma", "omega"), CASES)
def test_many_parts_and_a_window_after_the_split(method: str, sigma: float, omega: object) -> None:
    kw = dict(method=method, sigma=sigma, dt=0.02, seed=9)
    whole = gm.simulate("horse", omega, t_end=200, window=60, **kw)
    # Five parts; the window (from t = 140) begins in the last one.
    sim = gm.simulate("horse", omega, t_end=30, **kw)
    for t_end in (70, 110, 150):
        window = None if t_end < 150 else 10  # from t = 140
        sim = gm.simulate("horse", omega, t_end=t_end, window=window, state=sim.state, **kw)
    sim = gm.simulate("horse", omega, t_end=200, window=60, state=sim.state, **kw)
    assert_same_result(sim, whole)


def test_an_ensemble_continued_equals_one_run_whole_or_streamed() -> None:
    kw = dict(n=37, dt=0.02, seed=2, sigma=0.05, method="heun", first_id=5)
    whole = gm.ensemble("camel", 1.2, t_end=300, window=200, **kw)
    first = gm.ensemble("camel", 1.2, t_end=150, window=50, **kw)
    kw.pop("n"), kw.pop("first_id")
    rest = gm.ensemble("camel", 1.2, t_end=300, window=200, state=first.state, **kw)
    assert rest.labels.tolist() == whole.labels.tolist()
    for key in whole.raw:
        if key not in ("records",):
            assert bits(np.asarray(rest.raw[key], dtype=float)) == bits(
                np.asarray(whole.raw[key], dtype=float)
            ), key
    streamed = gm.ensemble(
        "camel", 1.2, t_end=300, window=200, state=first.state, keep="summary", chunk=10, **kw
    )
    assert streamed.labels.tolist() == whole.labels.tolist()
    assert bits(streamed.duty_factor) == bits(np.array([g.duty_factor for g in whole.gaits]))
    # One trajectory of the ensemble goes on alone, to the same bits.
    one = gm.simulate("camel", 1.2, t_end=300, window=200, state=first.state[3], **kw_one(kw))
    assert bits(one.final_state) == bits(whole[3].final_state)


def kw_one(kw: dict) -> dict:
    return {k: v for k, v in kw.items() if k in ("dt", "seed", "sigma", "method")}


def test_the_state_holds_what_the_engine_holds() -> None:
    sim = gm.simulate("horse", 1.5, t_end=100, dt=0.01, init=0.3, method="rk4", seed=1)
    st = sim.state
    assert len(st) == 1 and st.step == 10_000 and st.time == 100.0
    assert st.method == "rk4" and st.seed == 1 and st.ids.tolist() == [0]
    assert np.all((st.theta >= 0) & (st.theta < 2 * np.pi))
    # The unwrapped state is the final state the run reports.
    assert bits(st.y[0]) == bits(sim.final_state)
    assert bits(st.mu[0]) == bits(sim.final_state[4:7])
    assert np.array_equal(st.in_stance[0], np.sin(sim.final_state[:4]) <= 0)
    assert st.window_start_step == 0  # the default window: the whole 100
    assert not st.failed.any()


def test_a_new_dt_starts_a_new_clock() -> None:
    first = gm.simulate("horse", 1.5, t_end=50, dt=0.02, method="rk4", record="all")
    rest = gm.simulate(
        "horse", 1.5, t_end=80, dt=0.01, method="rk4", record="all", state=first.state
    )
    assert rest.t[0] == 50.0 and rest.t[-1] == pytest.approx(80.0, abs=1e-12)
    assert np.allclose(np.diff(rest.t), 0.01)
    assert bits(rest.theta_unwrapped[0]) == bits(first.final_state[:4])
    # The clock goes on: the same dt again keeps the new origin.
    again = gm.simulate("horse", 1.5, t_end=90, dt=0.01, method="rk4", state=rest.state)
    assert again.state.origin == (2500, 50.0)
    assert again.state.time == pytest.approx(90.0, abs=1e-12)


def test_a_run_from_a_later_step() -> None:
    sim = gm.simulate("horse", 1.5, t_end=50, dt=0.01, step0=2000, init=0.1, record="all")
    assert sim.t[0] == 20.0 and sim.t[-1] == 50.0 and sim.state.step == 5000


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        (
            {"window": 100},
            "window = 100.0: allowed 0 < window <= t_end - 60 = 40, or window = 50 (the state's window, from t = 50)",
        ),
        ({"step0": 5}, "step0 = 5: allowed the state's step 6000"),
        ({"t_end": 60}, "t_end = 60.0: allowed t_end > 60"),
        ({"trajectory_id": 2}, "trajectory_id = 2: allowed left out"),
        ({"init": 0.5}, "init = 0.5: allowed left out"),
        ({"record": 50.0}, "record = 50.0: allowed a span 0 < record <= t_end - 60 = 40"),
    ],
)
def test_a_continued_run_refuses_what_cannot_go_on(kwargs: dict, fragment: str) -> None:
    first = gm.simulate("horse", 1.5, t_end=60, window=10, dt=0.01)
    args = {"t_end": 100, "window": 150, "dt": 0.01, **kwargs}
    if "window" in kwargs or "record" in kwargs:
        args["window"] = kwargs.get("window", 20)
    with pytest.raises(ConfigError, match=None) as err:
        gm.simulate("horse", 1.5, state=first.state, **args)
    assert fragment in str(err.value), str(err.value)


def test_state_type_and_size_are_checked() -> None:
    ens = gm.ensemble("horse", 1.5, n=3, t_end=20, dt=0.01)
    with pytest.raises(ConfigError, match="state = .*allowed the RunState of one trajectory"):
        gm.simulate("horse", 1.5, t_end=30, state=ens.state)
    with pytest.raises(ConfigError, match="state = .*allowed a RunState"):
        gm.ensemble("horse", 1.5, t_end=30, state={"step": 3})
    with pytest.raises(ConfigError, match="n = 4: allowed the state's 3 trajectories"):
        gm.ensemble("horse", 1.5, n=4, t_end=30, state=ens.state)
    with pytest.raises(ConfigError, match="first_id = 0: allowed left out"):
        gm.ensemble("horse", 1.5, first_id=0, t_end=30, state=ens.state)
    # A damaged row is refused by the engine, before any work.
    bad = ens.state
    carry = bad.carry.copy()
    carry[0, 0] = 9.0  # a wrapped phase outside [0, 2π)
    from dataclasses import replace

    with pytest.raises(ConfigError, match="carried state"):
        gm.ensemble("horse", 1.5, t_end=30, state=replace(bad, carry=carry))


def test_the_cli_saves_a_state_and_goes_on_from_it(tmp_path) -> None:
    from click.testing import CliRunner

    from gaitmodes.cli import main

    def cli(*args: object) -> tuple[int, str, str]:
        r = CliRunner().invoke(main, [str(a) for a in args])
        return r.exit_code, r.stdout, r.stderr

    common = ["simulate", "--sigma", "0.05", "--seed", "3", "--dt", "0.02", "--json"]
    code, out, _ = cli(*common, "--t-end", 100, "--window", 60, "--save-state", tmp_path / "a")
    assert code == 0 and json.loads(out)["state_file"] == str(tmp_path / "a.npz")
    # The seed comes from the state; --window reaches back into the first part.
    part = [*common[:3], *common[5:], "--t-end", 200, "--window", 160]
    code, out, _ = cli(*part, "--from-state", tmp_path / "a.npz")
    assert code == 0, out
    code, whole, _ = cli(*common, "--t-end", 200, "--window", 160)
    assert json.loads(out) == json.loads(whole)
    # A saved state loads back to the same arrays.
    st = gm.RunState.load(tmp_path / "a.npz")
    sim = gm.simulate("horse", 1.5, t_end=100, window=60, sigma=0.05, seed=3, dt=0.02)
    assert bits(st.carry) == bits(sim.state.carry) and st.origin == sim.state.origin
    # Damaged, missing or foreign files, and a window that cannot go on: one line, exit 2.
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not a zip")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    for path, fragment in [
        (tmp_path / "junk.npz", "allowed a state file gaitmodes saved"),
        (tmp_path / "other.npz", "allowed a state file gaitmodes saved"),
        (tmp_path / "none.npz", "allowed an existing file"),
    ]:
        code, out, err = cli(*part, "--from-state", path)
        assert code == 2 and out == "" and err.startswith("error: --from-state = "), err
        assert fragment in err and len(err.strip().splitlines()) == 1
    code, out, err = cli(*part[:-1], "120", "--from-state", tmp_path / "a.npz")
    assert code == 2 and err.startswith("error: --window = 120.0: allowed 0 < window <= t_end")
    code, out, err = cli(*common, "--t-end", 10, "--save-state", tmp_path / "a.txt")
    assert code == 2 and "error: --save-state = " in err and "ending in .npz" in err


def test_a_state_after_a_change_of_dt_saves_and_loads_equal_in_every_field(tmp_path) -> None:
    # A run continued with another dt starts a new clock: its state's origin
    # is not (0, 0), and every field must survive the file.
    import dataclasses

    a = gm.simulate("horse", 1.5, t_end=10.0, dt=0.01, sigma=0.02, seed=4, window=5.0)
    b = gm.simulate("horse", 1.5, t_end=12.5, dt=0.005, sigma=0.02, window=2.0, state=a.state)
    st = b.state
    assert st.origin != (0, 0.0) and st.dt == 0.005
    assert st.origin[1] + (st.step - st.origin[0]) * st.dt == pytest.approx(12.5)
    st.save(tmp_path / "s.npz")
    back = gm.RunState.load(tmp_path / "s.npz")
    for f in dataclasses.fields(gm.RunState):
        x, y = getattr(st, f.name), getattr(back, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        else:
            assert x == y and type(x) is type(y), f.name
    # Going on from the loaded state gives the bits of going on from the original.
    c1 = gm.simulate("horse", 1.5, t_end=15.0, dt=0.005, sigma=0.02, window=2.0, state=st)
    c2 = gm.simulate("horse", 1.5, t_end=15.0, dt=0.005, sigma=0.02, window=2.0, state=back)
    assert bits(c1.final_state) == bits(c2.final_state)
    assert c1.to_dict() == c2.to_dict()
