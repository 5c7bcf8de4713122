"""Every branch of one preset over ω ∈ [0.3, 5]: the continuation's wall time, and SciPy's.

    python benches/continuation.py [--rounds 3] [--write benches/RESULTS.md]

Warm (the first call, with its imports, is not timed), the median of
``--rounds``, on the default 2 threads; the goal of issue 14 is ≤ 10 s.

The SciPy baseline is what a user would write: the trot's branch over
ω ∈ [1.2, 2.4] on a grid of 0.05, each orbit by the plain shooting of
``benches/orbit.py`` (``solve_ivp``, finite differences) from the last one,
stable or not from its multipliers. It is set beside gaitmodes following
the same branch over the same range (pseudo-arclength, its stability
changes bisected to 1e-7).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from orbit import scipy_orbit
from tables import append

import gaitmodes as gm
from gaitmodes.branches import DEFAULT_STEPS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    gm.continuation("horse", param_range=(1.4, 1.6), gaits=("trot",))  # warm
    lines = [
        "",
        "## Every branch of a preset (`python benches/continuation.py`)",
        "",
        "`gm.continuation(preset)`: walk, trot, pace, bound and pronk over ω ∈ [0.3, 5] "
        f"(rk4, {DEFAULT_STEPS} steps a period, 2 threads), with the "
        f"branches off their branch points. Warm, median of {a.rounds}; goal ≤ 10 s.",
        "",
        "| preset | wall (s) | points | bifurcations (not ends) | branches |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for preset in ("horse", "camel"):
        times = []
        for _ in range(a.rounds):
            t = time.perf_counter()
            c = gm.continuation(preset)
            times.append(time.perf_counter() - t)
        points = sum(len(b.points) for b in c.branches)
        bifs = sum(1 for x in c.bifurcations if x.type != "end")
        lines.append(
            f"| {preset} | {statistics.median(times):.1f} | {points} | {bifs} | {len(c.branches)} |"
        )
        print(lines[-1], flush=True)
    lines += scipy_lines()
    append(a.write, lines)


def scipy_lines() -> list[str]:
    """The trot's branch over [1.2, 2.4]: SciPy's grid against gaitmodes' continuation."""
    p = gm.Params.preset("horse")
    grid = np.arange(1.2, 2.4 + 1e-9, 0.05)
    o = gm.orbit(p, grid[0], gait="trot")
    y, period = o.state, o.period
    t = time.perf_counter()
    stable = []
    for w in grid:
        period, lead, _, y = scipy_orbit(p, float(w), y, period)
        stable.append(abs(lead) < 1)
    scipy_s = time.perf_counter() - t
    t = time.perf_counter()
    c = gm.continuation(p, param_range=(1.2, 2.4), gaits=("trot",), switch=False)
    ours_s = time.perf_counter() - t
    edge = next((float(w) for w, s in zip(grid, stable, strict=True) if not s), None)
    ours_edge = max(q.value for q in c.branches[0].points if q.stable)
    return [
        "",
        "SciPy beside it (the horse's trot, ω ∈ [1.2, 2.4], one run each):",
        "",
        "| | wall (s) | orbits | where the trot loses stability |",
        "| --- | ---: | ---: | --- |",
        f"| SciPy, grid of 0.05 | {scipy_s:.1f} | {len(grid)} | between grid points, "
        f"first unstable at {edge:g} |",
        f"| gaitmodes | {ours_s:.2f} | {len(c.branches[0].points)} | {ours_edge:.7f} (bisected) |",
        f"| ratio | {scipy_s / ours_s:.0f}× | | |",
    ]


if __name__ == "__main__":
    main()
