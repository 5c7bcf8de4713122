"""A robot grid on every core against one process, side by side in one run.

    python benches/robot_grid.py [--runs 8] [--t-end 40] [--rounds 3] [--write benches/RESULTS.md]

The same grid (the horse at ``runs`` values of ω, load feedback) run by
:func:`gaitmodes.robot.grid.grid` with one process and with one per core,
and, as a user's own loop would do it, ``robot.run`` called in a plain
``for`` loop. Each arm writes its own store; the stored results of all
three are compared bit for bit (the speed-up is only worth quoting if the
numbers are the same). Medians of ``rounds`` rounds; these machines are
noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tables import append

from gaitmodes import checks, robot
from gaitmodes.robot.grid import grid


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=40.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--write", type=Path)
    a = ap.parse_args()
    omegas = [round(float(w), 3) for w in np.linspace(0.7, 3.0, a.runs)]
    spec = {
        "grid": {"omega": omegas},
        "run": {"t_end": a.t_end, "settle": 20.0, "feedback": "load"},
    }
    cores = checks.cores()
    times: dict[str, list[float]] = {"loop": [], "grid, 1 process": [], f"grid, {cores}": []}
    speeds: dict[str, np.ndarray] = {}
    for _ in range(a.rounds):
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            loop = [
                robot.run("horse", w, t_end=a.t_end, settle=20.0, feedback="load").speed
                for w in omegas
            ]
            times["loop"].append(time.perf_counter() - t)
            speeds["loop"] = np.array(loop)
            for name, n in (("grid, 1 process", 1), (f"grid, {cores}", cores)):
                t = time.perf_counter()
                ds = grid(spec, Path(tmp) / name.replace(" ", "").replace(",", ""), processes=n)
                times[name].append(time.perf_counter() - t)
                speeds[name] = ds["speed"].values.ravel()
    same = all(np.array_equal(speeds["loop"], v) for v in speeds.values())
    base = statistics.median(times["grid, 1 process"])
    lines = [
        "",
        f"## Robot grid: {a.runs} physics runs of t_end {a.t_end:g} on {cores} cores",
        "",
        "| arm | median (s) | runs/s | ratio to one process |",
        "|---|---|---|---|",
    ]
    for name, ts in times.items():
        m = statistics.median(ts)
        lines.append(f"| {name} | {m:.2f} | {a.runs / m:.2f} | {base / m:.2f}× |")
    lines += ["", f"Stored speeds identical in all three arms: {'yes' if same else 'NO'}."]
    print("\n".join(lines))
    append(a.write, lines)
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
