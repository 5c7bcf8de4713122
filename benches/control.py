"""The controller's cost per step, side by side with what a user would write instead.

    python benches/control.py [--steps 200000] [--write benches/RESULTS.md]

- ``GaitController.step``: one call from Python, the engine's kernel on one
  trajectory, the joint map, the output object (goal: ≤ 5 µs).
- ``gaitmodes.simulate`` asked for one step at a time (state=..., the
  continue-a-run API): what the package offered before the stepper.
- A plain-Python Euler step of the same equations (floats and ``math``, the
  fastest a script gets without NumPy's per-call cost), and the same with
  NumPy arrays: a user's own loop, with no events, no joint map.
- With the robot: physics steps a second (MuJoCo's step, the controller,
  the touch sensors), and the controller's share of that time.

Medians of repeated rounds; these machines are noisy.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tables import append

import gaitmodes as gm

N = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [-1.0, 1.0, 1.0], [1.0, -1.0, 1.0]])


def per_call(fn, calls: int, rounds: int) -> float:
    """Median seconds per call of ``fn`` over ``rounds`` rounds of ``calls`` calls."""
    fn(calls // 10)
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn(calls)
        times.append((time.perf_counter() - t) / calls)
    return statistics.median(times)


def stepper(calls: int) -> None:
    """The controller, one step a call."""
    c = gm.GaitController("horse", omega=1.5, seed=1)
    step = c.step
    for _ in range(calls):
        step(0.01)


def simulate_per_step(calls: int) -> None:
    """``gaitmodes.simulate`` one step at a time from the last state."""
    sim = gm.simulate("horse", omega=1.5, t_end=0.01, seed=1, window=0.01, record="none")
    state = sim.state
    for n in range(2, calls + 2):
        sim = gm.simulate(
            "horse", omega=1.5, t_end=n * 0.01, state=state, window=0.01, record="none"
        )
        state = sim.state


def python_floats(calls: int) -> None:
    """A user's Euler step in plain Python floats (no events, no joints)."""
    g, gam, k = 0.5, (2.0, 1.8, 4.0), (3.9, 4.0, 16.0)
    n = N.tolist()
    th = [0.3, 2.0, 4.0, 5.5]
    mu = [0.0, 0.0, 0.0]
    v = [0.0, 0.0, 0.0]
    dt, w = 0.01, 1.5
    cos, sin = math.cos, math.sin
    for _ in range(calls):
        s = [sin(x) for x in th]
        dth = [
            w + (-g + n[i][0] * mu[0] + n[i][1] * mu[1] + n[i][2] * mu[2]) * cos(th[i])
            for i in range(4)
        ]
        dv = [
            -gam[x] * v[x] - k[x] * mu[x] + sum(n[i][x] * s[i] for i in range(4)) for x in range(3)
        ]
        th = [th[i] + dt * dth[i] for i in range(4)]
        mu = [mu[x] + dt * v[x] for x in range(3)]
        v = [v[x] + dt * dv[x] for x in range(3)]


def numpy_arrays(calls: int) -> None:
    """The same step with NumPy arrays."""
    g, gam, k = 0.5, np.array([2.0, 1.8, 4.0]), np.array([3.9, 4.0, 16.0])
    th = np.array([0.3, 2.0, 4.0, 5.5])
    mu = np.zeros(3)
    v = np.zeros(3)
    dt, w = 0.01, 1.5
    for _ in range(calls):
        dth = w + (-g + N @ mu) * np.cos(th)
        dv = -gam * v - k * mu + N.T @ np.sin(th)
        th = th + dt * dth
        mu = mu + dt * v
        v = v + dt * dv


def main() -> None:
    """Time each and print the table."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    ours = per_call(stepper, a.steps, a.rounds)
    rows = [
        ("GaitController.step (Rust stepper)", ours),
        ("gaitmodes.simulate, one step a call", per_call(simulate_per_step, 2000, a.rounds)),
        ("plain Python floats, Euler, no events", per_call(python_floats, a.steps // 4, a.rounds)),
        ("NumPy arrays, Euler, no events", per_call(numpy_arrays, a.steps // 4, a.rounds)),
    ]
    lines = [
        "",
        "## Controller step (benches/control.py)",
        "",
        "| implementation | µs per step | ratio to ours |",
        "|---|---|---|",
    ]
    lines += [f"| {name} | {t * 1e6:.2f} | {t / ours:.1f}x |" for name, t in rows]
    try:
        from gaitmodes import robot
    except ImportError:
        robot = None
    if robot is not None:
        try:
            r = robot.Robot("horse", 1.5, body="physics", seed=0)
        except Exception as exc:  # the extra is missing
            lines += ["", f"(robot not timed: {exc})"]
        else:
            steps = 5000
            times, ctrl = [], []
            for _ in range(a.rounds):
                t = time.perf_counter()
                for _ in range(steps):
                    r.step()
                times.append((time.perf_counter() - t) / steps)
                c = r.controller
                t = time.perf_counter()
                for _ in range(steps):
                    c.step(r.dt, None, r.heights())
                ctrl.append((time.perf_counter() - t) / steps)
            per = statistics.median(times)
            lines += [
                "",
                f"Robot, body physics: {1 / per:,.0f} physics steps a second "
                f"({per * 1e6:.1f} µs a step: MuJoCo's step, the touch sensors and the "
                f"controller with the measured heights, {statistics.median(ctrl) * 1e6:.1f} µs "
                f"of it); {1 / per * 0.001:.0f}x real time at the 1 ms physics step.",
            ]
    print("\n".join(lines))
    append(a.write, lines)


if __name__ == "__main__":
    main()
