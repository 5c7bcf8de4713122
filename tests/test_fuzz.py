"""A fuzzing campaign over every input a user or a client controls (issue 26, §5).

Hypothesis draws CLI argument lists for every command, sweep specs (TOML
text), RunState files, WebSocket messages (the URL's run among them) and
the controller's and robot's arguments, from pools of hostile values:
huge, negative and non-finite numbers, wrong types, odd text, damaged
files. The property everywhere: an exit code in the documented set (or a
result / a ConfigError from the API), at most one line on stderr, no
traceback, no file left half-written, no hang past its budget.

``make test`` runs a short, seeded campaign (the ``ci`` profile: a few
hundred inputs); ``make fuzz`` a long one (the ``fuzz`` profile;
``GAITMODES_FUZZ_EXAMPLES`` sets its size). Every failure it found is kept
as a regular test (tests/test_fuzz_found.py).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import string
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gaitmodes as gm
from gaitmodes.cli import main

EXIT_CODES = {0, 1, 2, 3, 74}
"""What a command may end with for any input (130, 141 and 143 need a signal or a pipe)."""
BUDGET_S = 60
"""The most one input may take (the inputs keep valid runs short)."""

settings.register_profile(
    "ci",
    max_examples=40,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "fuzz",
    max_examples=int(os.environ.get("GAITMODES_FUZZ_EXAMPLES", "2000")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


class Hang(Exception):
    """An input ran past :data:`BUDGET_S` (the CLI then exits 70: the input is reported)."""


@contextlib.contextmanager
def budget(seconds: int = BUDGET_S) -> Iterator[None]:
    def alarm(signum, frame):
        raise Hang(f"past its budget of {seconds} s")

    before = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, before)


HOSTILE = [
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "-0",
    "0",
    "1e308",
    "-1e308",
    "1e-320",
    "1e400",
    "abc",
    "ω",
    "🐎",
    "1,2",
    "[[",
    "{}",
    "[1, 2, 3]",
    "0x10",
    "1_000",
    "True",
    "null",
    "\t",
    "--",
    "9" * 400,
]
"""Values for any option."""

CHEAP = {
    "--t-end": ["20", "40", "100.5", "0.01", "5"],
    "--dt": ["0.01", "0.005", "0.02", "0.6", "0.25"],
    "--window": ["10", "5", "1000", "0.01"],
    "--omega": ["1.5", "0.7", "3.0", "0:0.5,20:2.0", "0:1,5", "60"],
    "--n": ["1", "8", "3"],
    "--seed": ["0", "7", "18446744073709551615", "18446744073709551616"],
    "--sigma": ["0", "0.05", "5"],
    "--method": ["euler", "heun", "rk4", "RK4", "midpoint"],
    "--preset": ["horse", "camel", "dog", "HORSE"],
    "--init": ["random", "stance", "4.71", "7", "-1"],
    "--set": [
        "k_B=16",
        "gamma_P=1.9",
        "g=0",
        "k_B=1e308",
        "n=[[1,0,0]]",
        "x=1",
        "k_B",
        "n=" + "[" * 50,
    ],
    "--from": ["1.4", "1.0", "2.0", "5", "0.35"],
    "--to": ["1.6", "1.2", "2.2", "0.3"],
    "--from2": ["1.8", "1.9"],
    "--to2": ["2.0", "2.1"],
    "--gait": ["trot", "walk", "pace", "bound", "pronk", "gallop"],
    "--steps": ["100", "200", "3", "0"],
    "--segments": ["1", "4", "0"],
    "--step": ["0.1", "0.05", "20", "0"],
    "--param": ["omega", "g", "k_B", "gamma_T", "sigma"],
    "--threads": ["1", "2", "0", "999"],
    "--rate": ["0.05", "0.1", "1e-9", "2"],
    "--width": ["5", "10", "0", "1e9"],
    "--plot-span": ["30", "5", "0"],
    "--fail-at": ["1", "0.5", "0", "2"],
    "--body": ["physics", "model", "none"],
    "--feedback": ["load", "height", "force"],
    "--load-gain": ["1", "0", "100"],
    "--trunk": ["rigid", "flexible", "soft"],
    "--impose": ["trot", "walk", "none"],
    "--time-scale": ["0.02", "1", "0"],
    "--stiffness-scale": ["1", "0.5", "0"],
    "--damping-scale": ["1", "2", "-1"],
    "--video-seconds": ["1", "0"],
    "--fps": ["25", "0", "1000"],
    "--slow-motion": ["1", "4", "0"],
}
"""Valid (and cheap) values of each option, with a few that are just out of range."""

BASE = {
    "simulate": ["--t-end", "20", "--window", "10"],
    "ensemble": ["--t-end", "20", "--window", "10", "--n", "8"],
    "orbit": [],
    "continue": ["--from", "1.4", "--to", "1.6", "--no-switch", "--steps", "100"],
    "curves": ["--from", "1.4", "--to", "1.6", "--from2", "1.8", "--to2", "2.0", "--steps", "100"],
    "hysteresis": ["--rate", "0.05", "--from", "1.0", "--to", "2.0", "--width", "5", "--step", "5"],
    "robot run": ["--t-end", "2", "--body", "model"],
}
"""What keeps each command's valid runs short (the drawn options come after and win)."""

EXPENSIVE = {"--t-end": {"1e308"}, "--window": set()}
"""Hostile values that are valid and long for some option: not drawn for it."""


def _command(path: str):
    cmd = main
    for part in path.split():
        cmd = cmd.commands[part]
    return cmd


def _options(path: str) -> list[tuple[str, bool]]:
    import click

    out = []
    for p in _command(path).params:
        if not isinstance(p, click.Option) or p.opts[0] in ("--help",):
            continue
        out.append((p.opts[0], p.is_flag))
    return out


OUTPUTS = {"--plot", "--save-state", "--hildebrand", "--video", "--from-state", "--out"}


@st.composite
def arguments(draw, path: str, tmp: Path) -> list[str]:
    args = list(BASE.get(path, []))
    opts = _options(path)
    for _ in range(draw(st.integers(0, 4))):
        name, flag = draw(st.sampled_from(opts))
        if flag:
            args.append(name)
            continue
        if name in OUTPUTS:
            value = draw(
                st.sampled_from(
                    [
                        str(tmp / "out.png"),
                        str(tmp / "s.npz"),
                        str(tmp / "missing" / "x.png"),
                        str(tmp),
                        str(tmp / "x.exe"),
                        str(tmp / "garbage.npz"),
                        "/dev/full",
                        "",
                    ]
                )
            )
        else:
            pool = CHEAP.get(name, []) + [v for v in HOSTILE if v not in EXPENSIVE.get(name, ())]
            value = draw(st.sampled_from(pool))
        args += [name, value]
    return args


def _no_partial_files(tmp: Path) -> None:
    left = [p.name for p in tmp.rglob("*") if ".partial" in p.name]
    assert left == [], left


def check_cli(args: list[str], tmp: Path) -> None:
    with budget():
        r = CliRunner().invoke(main, args)
    assert isinstance(r.exception, SystemExit) or r.exception is None, (args, r.exception)
    assert r.exit_code in EXIT_CODES, (args, r.exit_code, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, (args, r.stderr)
    if r.exit_code != 0:
        lines = [s for s in r.stderr.splitlines() if s.strip()]
        assert len(lines) <= 1 or all(not s.startswith("error") for s in lines[:-1]), (
            args,
            r.stderr,
        )
        assert len([s for s in lines if s.startswith("error")]) <= 1, (args, r.stderr)
    _no_partial_files(tmp)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "garbage.npz").write_bytes(b"PK\x03\x04 not a zip at all")
    return tmp_path


@pytest.mark.parametrize("path", ["simulate", "ensemble", "orbit", "continue", "hysteresis"])
def test_fuzz_the_command_line(path, files):
    @given(args=arguments(path, files))
    def run(args):
        check_cli([*path.split(), *args], files)

    run()


def test_fuzz_the_robot_command_line(files):
    pytest.importorskip("mujoco")

    @settings(max_examples=min(settings().max_examples, 15))
    @given(args=arguments("robot run", files))
    def run(args):
        check_cli(["robot", "run", *args], files)

    run()


# --- sweep specs ---------------------------------------------------------------

KEYS = {
    "": ["preset", "params", "grid", "run", "extra"],
    "grid": ["omega", "gamma_P", "k_B", "sigma", "preset", "n", "bogus"],
    "run": ["seeds", "t_end", "window", "dt", "method", "seed", "init", "chunk", "bogus"],
    "params": ["omega", "g", "k_T", "sigma", "n", "bogus"],
}
TOML_VALUES = [
    "1",
    "0",
    "-1",
    "1.5",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "true",
    '"horse"',
    '"rk4"',
    '"random"',
    "[]",
    "[0.7, 1.5]",
    '["horse", "camel"]',
    "[1, true]",
    "{start = 0.5, stop = 3.0, num = 3}",
    "{start = 0.5, stop = 3.0, num = 100000000}",
    "{start = 3, stop = 0.5, num = 0}",
    "1979-05-27",
    '"' + "x" * 300 + '"',
]


@st.composite
def specs(draw) -> str:
    base = {
        "grid": {"omega": "[0.7, 1.5]"},
        "run": {"seeds": "2", "t_end": "20", "window": "10"},
    }
    for _ in range(draw(st.integers(0, 5))):
        table = draw(st.sampled_from(["grid", "run", "params"]))
        key = draw(st.sampled_from(KEYS[table]))
        if draw(st.booleans()):
            base.setdefault(table, {})[key] = draw(st.sampled_from(TOML_VALUES))
        else:
            base.get(table, {}).pop(key, None)
    text = "".join(
        f"[{t}]\n" + "".join(f"{k} = {v}\n" for k, v in kv.items()) for t, kv in base.items()
    )
    if draw(st.integers(0, 9)) == 0:  # damaged text
        cut = draw(st.integers(0, len(text)))
        text = text[:cut] + draw(st.text(string.printable, max_size=20)) + text[cut:]
    return text


@given(text=specs())
def test_fuzz_sweep_specs(text):
    with budget():
        try:
            spec = gm.load_spec(text)
        except gm.ConfigError as exc:
            assert "\n" not in str(exc).strip(), str(exc)
            return
    assert spec.n_runs >= 1


def test_fuzz_the_sweep_command(tmp_path):
    counter = iter(range(10**9))

    @settings(max_examples=min(settings().max_examples, 25))
    @given(text=specs())
    def run(text):
        k = next(counter)
        spec = tmp_path / f"s{k}.toml"
        spec.write_text(text)
        check_cli(
            ["sweep", str(spec), "--out", str(tmp_path / f"out{k}"), "--no-progress"], tmp_path
        )

    run()


# --- state files -----------------------------------------------------------------

_STATE: dict[str, np.ndarray] = {}


def _valid_state(tmp: Path) -> dict[str, np.ndarray]:
    if not _STATE:
        gm.simulate("horse", 1.5, t_end=40.0, window=20.0).state.save(tmp / "ok.npz")
        with np.load(tmp / "ok.npz") as z:
            _STATE.update({k: z[k] for k in z.files})
    return dict(_STATE)


ARRAYS = [
    np.array(np.nan),
    np.array(np.inf),
    np.array(-1),
    np.array(2**62, dtype=np.int64),
    np.array("rk4"),
    np.array(""),
    np.zeros(0),
    np.zeros((1, 51)),
    np.full((1, 51), np.nan),
    np.full((1, 4, 3), np.inf),
    np.ones((2, 4, 3)),
    np.array([1.5, 2.5]),
    np.array('{"g": 1e400}'),
    np.array('{"g": 0.5}'),
]


@given(data=st.data())
def test_fuzz_state_files(data, tmp_path):
    d = _valid_state(tmp_path)
    for _ in range(data.draw(st.integers(1, 3))):
        key = data.draw(st.sampled_from([*sorted(d), "extra"]))
        if data.draw(st.integers(0, 4)) == 0:
            d.pop(key, None)
        else:
            d[key] = data.draw(st.sampled_from(ARRAYS))
    path = tmp_path / "fuzzed.npz"
    np.savez(path, **d)
    if data.draw(st.booleans()):
        raw = path.read_bytes()
        cut = data.draw(st.integers(0, len(raw)))
        path.write_bytes(raw[:cut] + data.draw(st.binary(max_size=16)))
    with budget():
        try:
            state = gm.RunState.load(path)
        except gm.ConfigError as exc:
            assert "\n" not in str(exc)
            return
        # A state that loads continues, or is refused as a state; never wrong bits silently.
        try:
            sim = gm.simulate("horse", 1.5, t_end=state.time + 5.0, state=state)
        except gm.ConfigError:
            return
    assert sim.status in ("ok", "non-finite")


# --- WebSocket messages (the URL's run among them) -------------------------------

JSONS = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
FIELDS = {
    "advance": {"span": st.sampled_from([0.01, 0.33, 5.0, 50.0, 1e9, -1.0, 0.0])},
    "set": {
        "omega": st.sampled_from([0.7, 1.5, 3.0, 1e3, 0.0, -1.0, 1e308]),
        "preset": st.sampled_from(["horse", "camel", "x"]),
        "dt": st.sampled_from([0.01, 1e-4, 0.1, 0.6, 1e-9]),
        "method": st.sampled_from(["euler", "rk4", "heun", "x"]),
        "sigma": st.sampled_from([0.0, 0.05, 10.0, 11.0]),
        "params": st.dictionaries(
            st.sampled_from(["g", "k_B", "gamma_P", "bogus"]),
            st.sampled_from([0.5, 16.0, 1e308, -1.0, 0.0]),
            max_size=2,
        ),
        "coupling": st.sampled_from([[[1.0, 0, 0]] * 4, [[1e200] * 3] * 4, [[0.0] * 3] * 3]),
    },
    "ramp": {
        "lo": st.sampled_from([0.35, 2.0, 0.0]),
        "hi": st.sampled_from([3.0, 0.5]),
        "rate": st.sampled_from([1e-3, 1.0, 1e-9]),
        "seed": st.sampled_from([None, 1, 2**63, -1]),
        "init": st.sampled_from([None, 4.71, 7.0]),
    },
    "skip": {"span": st.sampled_from([0.01, 9970.0, 1e4, 1e5, -1.0, 0.0])},
    "kick": {"size": st.sampled_from([1.0, -3.2, 3.3])},
    "reset": {
        "seed": st.sampled_from([0, 7, 2**63, -1]),
        "init": st.sampled_from([None, 4.71, 7.0]),
    },
    "ensemble": {"n": st.sampled_from([0, 8, 64, 65, 10**9])},
    "export": {"id": st.sampled_from([None, 0, 2**53, -1])},
}


@st.composite
def runs(draw) -> dict:
    """A run as an export (or the page's URL) carries it, mutated."""
    from gaitmodes.explore.session import Session

    run = Session().to_dict()
    run["step"] = draw(st.sampled_from([0, 100, 5000, 10**8, -1]))
    for _ in range(draw(st.integers(0, 3))):
        where = draw(st.sampled_from(["seed", "window", "format", "segments", "seg"]))
        if where == "seg":
            segs = run["segments"]
            if not (isinstance(segs, list) and segs and isinstance(segs[0], dict) and segs[0]):
                continue
            seg = dict(segs[0])
            key = draw(st.sampled_from(sorted(seg)))
            seg[key] = draw(JSONS)
            run["segments"] = [seg]
        else:
            run[where] = draw(JSONS)
    return run


@st.composite
def messages(draw) -> str:
    if draw(st.integers(0, 5)) == 0:
        return json.dumps(draw(JSONS))
    kind = draw(st.sampled_from([*FIELDS, "load", "bogus"]))
    body: dict = {"type": kind}
    if kind == "load":
        body["run"] = draw(runs())
    for name, values in FIELDS.get(kind, {}).items():
        if draw(st.booleans()):
            body[name] = draw(values)
    if draw(st.integers(0, 7)) == 0:
        body[draw(st.text(max_size=5))] = draw(JSONS)
    return json.dumps(body)


@given(texts=st.lists(messages(), min_size=1, max_size=6))
def test_fuzz_websocket_messages(texts):
    from gaitmodes.explore.protocol import Limits, parse
    from gaitmodes.explore.server import Connection

    # Small limits: the property is about what any message does, not about its size.
    conn = Connection(limits=Limits(n=64, span=5.0, work=4e5, frame_steps=2000))
    for text in texts:
        with budget():
            try:
                msg = parse(text)
                cost = conn.cost(msg)
                reply = conn.handle(msg)
            except (ValueError, gm.ConfigError, gm.IntegrationError) as exc:
                assert "\n" not in str(exc).strip(), str(exc)
                continue
        assert cost <= conn.limits.work
        json.dumps(reply, allow_nan=False)  # what the server sends


# --- the controller's arguments ----------------------------------------------------

NUMBERS = st.sampled_from([0.0, 0.01, 1.5, -1.0, 1e6, 1e300, -1e300, math.nan, math.inf, 3])
VECTORS = st.sampled_from(
    [None, [0.0] * 3, [0.0] * 4, [1e300, 0, 0], [math.nan] * 4, [0.1] * 5, "abc", [[0.0]], []]
)


@given(
    omega=NUMBERS,
    method=st.sampled_from(["euler", "heun", "rk4", "x"]),
    init=st.sampled_from(["random", "stance", 4.71, math.nan, [0.0] * 4, "x"]),
    load_gain=NUMBERS,
    steps=st.lists(st.tuples(NUMBERS, NUMBERS | st.none(), VECTORS, VECTORS), max_size=5),
)
def test_fuzz_the_controller(omega, method, init, load_gain, steps):
    with budget():
        try:
            c = gm.GaitController(
                "horse", omega=omega, method=method, init=init, load_gain=load_gain
            )
        except gm.ConfigError as exc:
            assert "\n" not in str(exc)
            return
        for dt, w, body, loads in steps:
            try:
                out = c.step(dt, omega=w, body=body, loads=None if body is not None else loads)
            except gm.ConfigError as exc:
                assert "\n" not in str(exc)
                continue
            # A step that was taken stays finite: never a silent ±inf or NaN phase.
            assert np.isfinite(out.phase).all() or out.failed, (dt, w, body, loads)
