"""The array classifier against the module docs' rules, written out one row at a time.

``by_the_docs`` is a plain transcription of the eight steps in
``gaitmodes.gait``'s docstring, with Python floats and no NumPy: the
package's ``classify_batch`` (which every label comes from) must give the
same label and sequence on every row, including rows on the tolerance edges.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitmodes.gait import GAITS, SEQUENCES, classify_batch, summarise

TOL, LOCK_MIN, PERIOD_TOL = 0.1, 0.9, 0.05


def frac(x: float) -> float:
    return x % 1.0


def near0(x: float) -> float:
    return min(frac(x), 1.0 - frac(x))


def near_half(x: float) -> float:
    return abs(frac(x) - 0.5)


def mid(a: float, b: float) -> float:
    return frac(a + (frac(b - a + 0.5) - 0.5) / 2)


def by_the_docs(lag, lock, periods, pair_lock) -> tuple[str, str | None]:
    moving = [math.isfinite(p) for p in periods]
    if not any(moving):
        return "stand", None
    two_pairs = pairs_label(pair_lock, periods)
    if not all(moving) or max(periods) - min(periods) > PERIOD_TOL * sum(periods) / 4:
        return two_pairs or "irregular", None
    if not all(math.isfinite(x) for x in lag) or any(x < LOCK_MIN for x in lock):
        return two_pairs or "irregular", None
    fore, hind = lag[1] - lag[0], lag[3] - lag[2]

    def kind(x: float) -> str:
        return "sync" if near0(x) <= TOL else "alt" if near_half(x) <= TOL else "split"

    kf, kh = kind(fore), kind(hind)
    if kf == kh == "alt":
        lam = mid(frac(lag[0] - lag[2]), frac(lag[1] - lag[3]))
        if near0(lam) <= TOL:
            return "pace", None
        if near_half(lam) <= TOL:
            return "trot", None
        return "walk", "lateral" if lam < 0.5 else "diagonal"
    if kf == kh == "sync":
        fh = mid(frac(lag[2] - lag[0]), frac(lag[3] - lag[1]))
        return ("pronk" if near0(fh) <= TOL else "bound"), None
    if "sync" in (kf, kh):
        return "half-bound", None
    same = (frac(fore) < 0.5) == (frac(hind) < 0.5)
    return ("transverse-gallop" if same else "rotary-gallop"), None


def pairs_label(pair_lock, periods) -> str | None:
    legs = [(0, 1), (2, 3), (0, 2), (1, 3)]

    def locked(k: int) -> bool:
        a, b = (periods[i] for i in legs[k])
        if not (math.isfinite(a) and math.isfinite(b)):
            return False
        return abs(a - b) <= PERIOD_TOL * (a + b) / 2 and pair_lock[k] >= LOCK_MIN

    def drifts(k: int) -> bool:
        return pair_lock[k] < LOCK_MIN

    if locked(0) and locked(1) and drifts(2) and drifts(3):
        return "fore-hind-unlocked"
    if locked(2) and locked(3) and drifts(0) and drifts(1):
        return "left-right-unlocked"
    return None


def rows(n: int, seed: int) -> tuple[np.ndarray, ...]:
    """Lags on and off the gaits' points and the tolerance edges, with NaNs,
    low locks, spread periods and two-pair states mixed in."""
    rng = np.random.default_rng(seed)
    points = np.array([0.0, 0.25, 0.5, 0.75])
    lag = rng.choice(points, (n, 4)) + rng.choice([0.0, 0.1, -0.1, 0.0999, 0.1001], (n, 4))
    lag = np.where(rng.random((n, 4)) < 0.3, rng.random((n, 4)), lag) % 1.0
    lag[:, 0] = 0.0
    lag[rng.random((n, 4)) < 0.03] = np.nan
    lock = np.where(rng.random((n, 4)) < 0.1, rng.uniform(0.85, 0.95, (n, 4)), 1.0)
    periods = np.full((n, 4), 3.0) * rng.choice([1.0, 1.0, 1.3], (n, 1))
    periods[:, 2:] *= rng.choice([1.0, 1.0, 1.049, 1.051, 1.3], (n, 1))
    periods[rng.random((n, 4)) < 0.03] = np.nan
    periods[rng.random(n) < 0.02] = np.nan
    pair_lock = np.where(rng.random((n, 4)) < 0.5, rng.uniform(0.0, 1.0, (n, 4)), 0.99)
    return lag, lock, periods, pair_lock


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_arrays_follow_the_docs_row_by_row(seed: int) -> None:
    lag, lock, periods, pair_lock = rows(4000, seed)
    codes, seqs = classify_batch(lag, lock=lock, stride_periods=periods, pair_lock=pair_lock)
    seen = set()
    for j in range(len(lag)):
        want = by_the_docs(*(x[j].tolist() for x in (lag, lock, periods, pair_lock)))
        got = (GAITS[codes[j]], SEQUENCES[seqs[j]])
        assert got == want, (j, lag[j], lock[j], periods[j], pair_lock[j])
        seen.add(want[0])
    # The rows reach every label.
    assert seen == set(GAITS), set(GAITS) - seen


def test_one_row_through_summarise_is_the_same_classifier() -> None:
    lag, lock, periods, pair_lock = rows(300, 7)
    codes, _ = classify_batch(lag, lock=lock, stride_periods=periods, pair_lock=pair_lock)
    for j in range(len(lag)):
        g = summarise(
            periods[j], [0.5] * 4, lag[j], lock[j], [5] * 4, (0.0, 1.0), [0.0] * 4, pair_lock[j]
        )
        assert g.gait == GAITS[codes[j]]
