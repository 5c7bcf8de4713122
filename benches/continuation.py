"""Every branch of one preset over ω ∈ [0.3, 5]: the continuation's wall time.

    python benches/continuation.py [--rounds 3] [--write benches/RESULTS.md]

Warm (the first call, with its imports, is not timed), the median of
``--rounds``, on the default 2 threads; the goal of issue 14 is ≤ 10 s.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from tables import append

import gaitmodes as gm


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    gm.continuation("horse", lo=1.4, hi=1.6, gaits=("trot",))  # warm
    lines = [
        "",
        "## Every branch of a preset (`python benches/continuation.py`)",
        "",
        "`gm.continuation(preset)`: walk, trot, pace, bound and pronk over ω ∈ [0.3, 5] "
        f"(rk4, 400 steps a period, 2 threads). Warm, median of {a.rounds}; goal ≤ 10 s.",
        "",
        "| preset | wall (s) | points | bifurcations (not ends) |",
        "| --- | ---: | ---: | ---: |",
    ]
    for preset in ("horse", "camel"):
        times = []
        for _ in range(a.rounds):
            t = time.perf_counter()
            c = gm.continuation(preset)
            times.append(time.perf_counter() - t)
        points = sum(len(b.points) for b in c.branches)
        bifs = sum(1 for x in c.bifurcations if x["type"] != "end")
        lines.append(f"| {preset} | {statistics.median(times):.1f} | {points} | {bifs} |")
        print(lines[-1], flush=True)
    append(a.write, lines)


if __name__ == "__main__":
    main()
