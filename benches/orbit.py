"""One periodic orbit with its Floquet multipliers: gaitmodes against a plain SciPy shooting.

    python benches/orbit.py [--rounds 5] [--write benches/RESULTS.md]

The SciPy script is what a user would write: Newton on the same unknowns
(the state on the section θ_LF = 0 but θ_LF, and the period), each
residual from ``solve_ivp`` (DOP853), the Jacobian of the residual and the
monodromy by forward differences (one more solve per unknown), the
multipliers from ``numpy.linalg.eigvals``. Its tolerances are the loosest
that give the orbit's period and leading multiplier to 1e-8 (checked here
against gaitmodes, whose own error at its default steps is below that).
Both start from the same state; warm timings (start-up excluded), the median
of ``--rounds``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from functools import partial
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from tables import append

import gaitmodes as gm

CASES = [
    ("horse", 0.7, "walk"),
    ("horse", 1.5, "trot"),
    ("camel", 1.5, "pace"),
    ("horse", 3.0, "bound"),
]
RTOL = 1e-11


def drift(p: gm.Params, omega: float):
    n = np.asarray(p.coupling, dtype=float)
    gamma, k = np.array(p.row()[1:4]), np.array(p.row()[4:7])

    def f(t, y):
        theta, mu, v = y[:4], y[4:7], y[7:]
        normal = -p.g + n @ mu
        return np.concatenate(
            [omega + normal * np.cos(theta), v, -gamma * v - k * mu + n.T @ np.sin(theta)]
        )

    return f


def scipy_orbit(
    p: gm.Params, omega: float, y0: np.ndarray, period: float
) -> tuple[float, complex, int, np.ndarray]:
    """Newton shooting with finite differences.

    Returns the period, the leading multiplier, the number of solves and the
    state on the section.
    """
    f = drift(p, omega)
    lift = np.r_[2 * np.pi * np.ones(4), np.zeros(6)]
    solves = 0

    def end(y, t):
        nonlocal solves
        solves += 1
        return solve_ivp(f, (0, t), y, method="DOP853", rtol=RTOL, atol=RTOL).y[:, -1]

    def residual(u):
        y = np.r_[0.0, u[:9]]
        return end(y, u[9]) - y - lift

    u = np.r_[y0[1:], period]
    for _ in range(20):
        r = residual(u)
        if np.abs(r).max() < 1e-10:
            break
        h = 1e-7
        jac = np.column_stack([(residual(u + h * e) - r) / h for e in np.eye(10)])
        u = u - np.linalg.solve(jac, r)
    y = np.r_[0.0, u[:9]]
    base = end(y, u[9])
    mono = np.column_stack([(end(y + 1e-7 * e, u[9]) - base) / 1e-7 for e in np.eye(10)])
    lam = np.linalg.eigvals(mono)
    rest = lam[np.argsort(np.abs(lam - 1))[1:]]
    return float(u[9]), complex(rest[np.argmax(np.abs(rest))]), solves, y


def median_time(fn, rounds: int) -> float:
    fn()  # warm
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    lines = [
        "",
        "## One orbit with its multipliers (`python benches/orbit.py`)",
        "",
        "gaitmodes: `gm.orbit(preset, omega, gait=...)` (rk4, 1000 steps a period, "
        "symmetries included). SciPy: Newton shooting with `solve_ivp` (DOP853, "
        f"rtol = atol = {RTOL:g}) and finite differences. Warm, median of "
        f"{a.rounds}; both from a perturbed orbit state.",
        "",
        "| case | gaitmodes (ms) | SciPy (ms) | ratio | SciPy solves | Δ period | Δ leading modulus |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for preset, omega, gait in CASES:
        o = gm.orbit(preset, omega, gait=gait)
        start = o.state.copy()
        start[1:4] += 1e-3  # both start a little off the orbit
        ours = median_time(partial(gm.orbit, preset, omega, init=start), a.rounds)
        got = scipy_orbit(o.params, omega, start, o.period)
        theirs = median_time(partial(scipy_orbit, o.params, omega, start, o.period), a.rounds)
        d_period = abs(got[0] - o.period)
        d_lead = abs(abs(got[1]) - abs(o.floquet.leading))
        lines.append(
            f"| {preset} ω = {omega:g} ({gait}) | {ours * 1e3:.1f} | {theirs * 1e3:.0f} | "
            f"{theirs / ours:.0f}× | {got[2]} | {d_period:.1e} | {d_lead:.1e} |"
        )
        print(lines[-1], flush=True)
    append(a.write, lines)


if __name__ == "__main__":
    main()
