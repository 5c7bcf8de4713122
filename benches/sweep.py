"""Runs per second of a 10⁴-run sweep, locally and through a 2-worker LocalCluster.

    python benches/sweep.py [--runs 10000] [--t-end 500]

Prints runs/s and the peak resident memory of the driver process (and of the
workers, for Dask); each configuration runs in a fresh process.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time


def child(mode: str, runs: int, t_end: float) -> None:
    from gaitmodes.sweeps import sweep

    points = runs // 10
    spec = {
        "preset": "horse",
        "grid": {"omega": {"start": 0.4, "stop": 3.2, "num": points}},
        "run": {"seeds": 10, "t_end": t_end, "window": min(100.0, t_end), "chunk": 50},
    }
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        sweep(spec, d, workers=2 if mode == "dask" else None)
        el = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "mode": mode,
                "runs": points * 10,
                "seconds": el,
                "peak_mib": peak,
                "children_peak_mib": kids,
            }
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--t-end", type=float, default=500.0)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child, a.runs, a.t_end)
        return
    for mode in ("local", "dask"):
        out = subprocess.run(
            [
                sys.executable,
                __file__,
                "--child",
                mode,
                "--runs",
                str(a.runs),
                "--t-end",
                str(a.t_end),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(out.stdout.strip().splitlines()[-1])
        extra = f", workers' peak {r['children_peak_mib']:.0f} MiB" if mode == "dask" else ""
        print(
            f"{mode:>5}: {r['runs']} runs of {a.t_end / 0.01:.0f} steps in {r['seconds']:.1f} s = "
            f"{r['runs'] / r['seconds']:.0f} runs/s; driver peak {r['peak_mib']:.0f} MiB{extra}"
        )


if __name__ == "__main__":
    main()
