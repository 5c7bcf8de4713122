"""Peak memory of `gaitmodes ensemble`, which streams its trajectories.

    python benches/memory_cli.py [--write benches/RESULTS.md]

Runs the command of the hardening issue in fresh processes under
`/usr/bin/time -v` (its "Maximum resident set size") for 10⁵ and 10⁶
trajectories at the default window, against the goals 400 MB and 1 GB.
The run length does not change the peak (benches/memory.py shows it for the
engine), so 10⁶ runs 100 time units rather than 1000, to finish in minutes.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

from tables import append

EXE = Path(sys.executable).parent / "gaitmodes"
CASES = [(100_000, 1000.0, 400), (1_000_000, 100.0, 1000)]


def peak_mb(n: int, t_end: float) -> tuple[float, float]:
    out = subprocess.run(
        [
            "/usr/bin/time",
            "-v",
            str(EXE),
            "ensemble",
            "--n",
            str(n),
            "--t-end",
            str(t_end),
            "--json",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", out.stderr)[1])
    wall = re.search(r"Elapsed \(wall clock\) time .*: (\S+)", out.stderr)[1]
    parts = [float(x) for x in wall.split(":")]
    seconds = sum(p * 60**k for k, p in enumerate(reversed(parts)))
    return kb * 1024 / 1e6, seconds


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    lines = [
        "",
        "## Peak memory of `gaitmodes ensemble` (`python benches/memory_cli.py`)",
        "",
        "| n | t_end | peak RSS (MB) | goal (MB) | wall (s) |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for n, t_end, goal in CASES:
        mb, s = peak_mb(n, t_end)
        lines.append(f"| {n:,} | {t_end:g} | {mb:.0f} | ≤ {goal} | {s:.0f} |")
        print(lines[-1], flush=True)
    append(a.write, lines)


if __name__ == "__main__":
    main()
