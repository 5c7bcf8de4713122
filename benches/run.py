"""Side-by-side benchmark: gaitmodes against the peers of benches/peers.py.

    python benches/run.py [--rounds 5] [--peers gaitmodes,numpy,numba,jax,diffrax]
                          [--write benches/RESULTS.md] [--smoke]

1. Check: every peer integrates one deterministic horse at ω = 1.5 from the
   same initial state; its gait label and mean duty factor must match the
   engine's (±0.01) or it is left out of the timing, with the reason printed.
2. Time: horse, ω = 1.5, dt = 0.01, Euler–Maruyama, σ ∈ {0, 0.05},
   B ∈ {1, 64, 4096} trajectories. Each round starts one fresh process per
   peer, in turn (interleaved), which runs every case once untimed (JIT
   compilation, caches) and then once timed. The table gives the median over
   rounds of trajectory-steps per second and the engine's ratio to each peer.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

# B = 4096 runs 2000 steps so that the fixed cost of a call (mostly the first
# touch of its 16 MB of event buffers, about 10 ms on a VM with slow page
# faults) does not dominate the rate being measured.
CASES = [(1, 100_000), (64, 10_000), (4096, 2_000)]
END_MARK = "<!-- end of the benches/run.py table; what follows is kept by --write -->"
SMOKE_CASES = [(1, 300), (8, 300)]
SIGMAS = [0.0, 0.05]
DT = 0.01


def initial(b: int) -> np.ndarray:
    from gaitmodes import _engine

    y0 = np.zeros((b, 10))
    y0[:, :4] = _engine.initial_phases(1, np.arange(b, dtype=np.uint64))
    return y0


def worker(name: str, cases: list[tuple[int, int]]) -> None:
    """In a fresh process: warm up every case, then time each once."""
    import peers

    run = peers.PEERS[name][0]
    out = []
    for b, steps in cases:
        for sigma in SIGMAS:
            y0 = initial(b)
            run(y0, steps, DT, sigma, 7)  # compile / warm caches
            t = time.perf_counter()
            y = run(y0, steps, DT, sigma, 7)
            el = time.perf_counter() - t
            if not np.all(np.isfinite(y)):
                raise SystemExit(f"{name}: non-finite result for B={b}, sigma={sigma}")
            out.append(
                {"B": b, "sigma": sigma, "steps": steps, "seconds": el, "rate": b * steps / el}
            )
    print(json.dumps(out))


def check(name: str, t_end: float, window: float) -> dict:
    """In a fresh process: the peer's gait and duty factor from one deterministic run."""
    import peers

    import gaitmodes as gm

    steps, last = round(t_end / DT), round(window / DT)
    th = np.asarray(peers.PEERS[name][1](initial(1), steps, DT, last))
    t = (np.arange(len(th)) + steps - len(th) + 1) * DT
    g = gm.analyse_events(*gm.events_from_phases(t, th), (t[0], t[-1]))
    print(
        json.dumps(
            {"gait": g.gait, "duty": float(np.mean(g.duty_factor)), "period": g.stride_period}
        )
    )


def subprocess_json(args: list[str]) -> object:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    r = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "failed")
    return json.loads(r.stdout.strip().splitlines()[-1])


def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from gaitmodes import __version__

    info = {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "gaitmodes": __version__,
    }
    info["simd"] = os.environ.get("GAITMODES_SIMD", "auto (best the CPU has)")
    for mod in ("numpy", "numba", "jax", "diffrax"):
        try:
            info[mod] = __import__(mod).__version__
        except ImportError:
            info[mod] = "not installed"
    return info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--peers", default="gaitmodes,numpy,numba,jax,diffrax")
    ap.add_argument("--write", type=Path, help="write the table as Markdown here")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: check that the harness works")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--check", help=argparse.SUPPRESS)
    ap.add_argument("--cases", help=argparse.SUPPRESS)
    args = ap.parse_args()
    import peers

    cases = SMOKE_CASES if args.smoke else CASES
    if args.worker:
        worker(args.worker, json.loads(args.cases))
        return
    if args.check:
        t_end, window = (200.0, 100.0) if args.smoke else (2000.0, 300.0)
        check(args.check, t_end, window)
        return

    names = [n for n in args.peers.split(",") if n]
    rounds = 1 if args.smoke else args.rounds
    print(f"machine: {json.dumps(machine())}")
    ok, notes = [], {}
    ref = None
    for name in names:
        if not peers.available(name):
            notes[name] = "not installed"
            continue
        try:
            res = subprocess_json(["--check", name, *(["--smoke"] if args.smoke else [])])
        except RuntimeError as exc:
            notes[name] = f"check failed: {exc}"
            continue
        if ref is None:
            ref = res
        good = res["gait"] == ref["gait"] and abs(res["duty"] - ref["duty"]) <= 0.01
        print(
            f"check {name:>10}: gait {res['gait']}, duty factor {res['duty']:.4f}, stride {res['period']:.4f}"
            + ("" if good else "  MISMATCH: left out")
        )
        if good:
            ok.append(name)
        else:
            notes[name] = f"check mismatch: {res}"
    rates: dict[tuple[str, int, float], list[float]] = {}
    for r in range(rounds):
        for name in ok:
            try:
                rows = subprocess_json(["--worker", name, "--cases", json.dumps(cases)])
            except RuntimeError as exc:
                notes[name] = f"timing failed: {exc}"
                continue
            for row in rows:
                rates.setdefault((name, row["B"], row["sigma"]), []).append(row["rate"])
        print(f"round {r + 1}/{rounds} done", flush=True)
    timed = [n for n in ok if any(k[0] == n for k in rates)]
    header = [
        "B",
        "σ",
        *[f"{n} (traj-steps/s)" for n in timed],
        *[f"gaitmodes / {n}" for n in timed if n != "gaitmodes"],
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for b, _ in cases:
        for sigma in SIGMAS:
            med = {
                n: statistics.median(rates[(n, b, sigma)]) for n in timed if (n, b, sigma) in rates
            }
            cells = [str(b), f"{sigma:g}", *[f"{med[n]:.3g}" if n in med else "—" for n in timed]]
            base = med.get("gaitmodes")
            cells += [
                f"{base / med[n]:.1f}×" if base and n in med else "—"
                for n in timed
                if n != "gaitmodes"
            ]
            lines.append("| " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    print(table)
    for n, why in notes.items():
        print(f"left out {n}: {why}")
    if args.write:
        info = machine()
        text = [
            "# Benchmark results",
            "",
            f"`make bench` on {time.strftime('%Y-%m-%d')}: {info['cpu']}, {info['cores']} cores, "
            f"Python {info['python']}, gaitmodes {info['gaitmodes']}, SIMD {info['simd']}; "
            f"numpy {info['numpy']}, numba {info['numba']}, jax {info['jax']}, diffrax {info['diffrax']}.",
            "",
            "Horse, ω = 1.5, dt = 0.01, Euler–Maruyama, float64; final state only (the engine also "
            "tracks events and statistics over the whole run). Median over "
            f"{rounds} rounds of one fresh process per implementation, interleaved; compilation excluded.",
            "",
            table,
            "",
            *[f"- left out {n}: {why}" for n, why in notes.items()],
            "",
            END_MARK,
        ]
        # Keep the sections other benchmarks (and people) wrote below the table.
        old = args.write.read_text() if args.write.exists() else ""
        tail = old.split(END_MARK, 1)[1] if END_MARK in old else ""
        args.write.write_text("\n".join(text) + tail)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
