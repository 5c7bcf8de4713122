"""Peak memory of statistics mode does not grow with the number of steps.

    python benches/memory.py [--n 100000]

Runs the same ensemble (horse, ω = 1.5, σ = 0.05, window 50) for two run
lengths in fresh processes and prints each one's peak resident memory.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys


def child(n: int, t_end: float) -> None:
    import gaitmodes as gm

    gm.ensemble("horse", 1.5, n=n, t_end=t_end, window=50.0, sigma=0.05, capacity=32)
    print(
        json.dumps(
            {"t_end": t_end, "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--child", nargs=2, type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(int(a.child[0]), a.child[1])
        return
    rows = []
    for t_end in (100.0, 1000.0):
        out = subprocess.run(
            [sys.executable, __file__, "--child", str(a.n), str(t_end)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(out.stdout))
        print(
            f"n = {a.n}, t_end = {t_end:g} ({t_end / 0.01:.0f} steps): peak {rows[-1]['peak_mib']:.0f} MiB"
        )
    print(f"ratio of peaks (10x the steps): {rows[1]['peak_mib'] / rows[0]['peak_mib']:.3f}")


if __name__ == "__main__":
    main()
