"""Gait analysis of an ensemble: the engine's window measures against the Python reference.

    python benches/analysis.py [--n 20000] [--rounds 5]

Integrates one noisy horse ensemble (ω = 1.5, σ = 0.05, t_end = 100, window 50),
then times, interleaved, the ensemble's gait summaries as the package computes
them (``Ensemble.gaits``: window measures in Rust on all cores, labels by
``gait.classify``) and the same summaries from ``gait.analyse_events`` run by run
(NumPy), after checking that both give the same labels. Prints the median
microseconds per trajectory and the ratio.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    import gaitmodes as gm
    from gaitmodes.gait import analyse_events

    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20_000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    ens = gm.ensemble("horse", 1.5, n=a.n, t_end=100.0, window=50.0, seed=1, sigma=0.05)

    def engine():
        ens.__dict__.pop("gaits", None)  # a cached_property: measure it afresh
        return ens.gaits

    def reference():
        return [analyse_events(*ens.events(j), ens.analysis_window(j)) for j in range(len(ens))]

    labels = [g.gait for g in engine()]
    if labels != [g.gait for g in reference()]:
        raise SystemExit("the engine's and analyse_events' labels differ: not timed")
    times: dict[str, list[float]] = {"engine": [], "analyse_events": []}
    for _ in range(a.rounds):
        for name, f in (("engine", engine), ("analyse_events", reference)):
            t = time.perf_counter()
            f()
            times[name].append(time.perf_counter() - t)
    us = {k: 1e6 * statistics.median(v) / a.n for k, v in times.items()}
    print(
        f"n = {a.n}: engine {us['engine']:.1f} us/trajectory, analyse_events "
        f"{us['analyse_events']:.1f} us/trajectory, ratio {us['analyse_events'] / us['engine']:.1f}x"
        f" (median of {a.rounds}; labels {sorted(set(labels))})"
    )


if __name__ == "__main__":
    main()
