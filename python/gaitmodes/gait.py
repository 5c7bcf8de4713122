r"""Gait analysis: events, stride period, duty factor, phase lags, the gait label.

Events
    A leg touches down when :math:`\theta_i \bmod 2\pi` crosses :math:`\pi`
    upwards (swing to stance) and lifts off when it crosses :math:`2\pi`.
    Crossing times are interpolated linearly inside the step. A phase that
    slips backwards makes no event until it passes its last crossing again.

Measures over an analysis window (all from the touchdowns and lift-offs in it)
    * stride period of a leg: mean interval between its touchdowns;
    * duty factor of a leg: stance time between its first and last touchdown
      in the window divided by that span (whole strides only);
    * phase lag of leg *i*: for each touchdown of *i*, the time since the
      latest LF touchdown as a fraction of that LF stride; the circular mean
      is the lag in [0, 1) (LF is 0) and the mean resultant length is the
      *lock* (1: perfectly locked, 0: drifting);
    * limb phase (Hildebrand): the fraction of the stride by which a fore
      touchdown follows the hind touchdown of its side, ``(lag_LF - lag_LH)
      mod 1`` and ``(lag_RF - lag_RH) mod 1``; their circular midpoint, so
      that naming the other side "left" gives the same number.

The classifier (tolerance ``tol`` on phase fractions, default 0.1; minimum
lock ``lock_min``, default 0.9; stride periods of all legs within
``period_tol``, default 5 %):

    1. ``stand`` – no leg makes two touchdowns in the window (the legs stopped).
    2. ``irregular`` – some legs stopped and others did not, or a lock below
       ``lock_min``, or stride periods differ by more than ``period_tol``.
    3. Each pair (fore LF–RF, hind LH–RH) is *in phase* (offset within
       ``tol`` of 0), *alternating* (within ``tol`` of ½) or *split*.
    4. Both pairs alternating: a symmetric gait, named by the limb phase
       λ — ``pace`` if λ is within ``tol`` of 0 (same-side legs together),
       ``trot`` if within ``tol`` of ½ (diagonal legs together), ``walk``
       otherwise, with ``sequence`` ``"lateral"`` for λ in (0, ½) (LH → LF →
       RH → RF) and ``"diagonal"`` for λ in (½, 1).
    5. Both pairs in phase: ``pronk`` if fore and hind are in phase too
       (the circular midpoint of the LF–LH and RF–RH offsets within ``tol``
       of 0), else ``bound``.
    6. One pair in phase, the other not: ``half-bound``.
    7. Otherwise an asymmetric gait with both pairs split: a ``gallop``, with
       the lead of each pair (the leg that lands second); leads on the same
       side give ``transverse-gallop``, on opposite sides ``rotary-gallop``.
    8. A state that step 2 calls irregular but whose legs make two locked
       pairs that are not locked to each other (:func:`classify_pairs`):
       ``fore-hind-unlocked`` (the fore pair and the hind pair each locked,
       e.g. forelegs in phase at one stride period and hind legs alternating
       at another, as near ω ≈ 2.2) or ``left-right-unlocked``.

Each leg pair (fore, hind, left, right) is also measured on its own: the
second leg's lag behind the first, its lock, and the ratio of the two
stride periods (``GaitSummary.pairs``).

The duty factor is reported beside the label but does not change it (the
vocabulary has no "running walk").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import _engine
from .model import LEGS

__all__ = [
    "GAITS",
    "GAIT_PATTERNS",
    "SEQUENCES",
    "GaitSummary",
    "analyse_events",
    "classify",
    "classify_batch",
    "classify_pairs",
    "events_from_phases",
    "gait_along",
    "limb_phase",
    "limb_phases",
    "mean_stride_period",
    "summarise",
]


def flag_runs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, end (exclusive) and value of each run of equal flags (stance, contact)."""
    edges = np.flatnonzero(np.diff(x.astype(np.int8))) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(x)]))
    return starts, ends, x[starts]


GAITS: tuple[str, ...] = (
    "stand",
    "walk",
    "trot",
    "pace",
    "bound",
    "half-bound",
    "pronk",
    "transverse-gallop",
    "rotary-gallop",
    "irregular",
    "fore-hind-unlocked",
    "left-right-unlocked",
)
"""The fixed vocabulary of gait labels, in code order. Stored datasets hold
codes: a new label is appended, never inserted."""

GAIT_PATTERNS: dict[str, tuple[float, float, float, float]] = {
    "walk": (0.0, 0.5, 0.75, 0.25),
    "trot": (0.0, 0.5, 0.5, 0.0),
    "pace": (0.0, 0.5, 0.0, 0.5),
    "bound": (0.0, 0.0, 0.5, 0.5),
    "pronk": (0.0, 0.0, 0.0, 0.0),
    "transverse-gallop": (0.0, 0.2, 0.5, 0.7),
    "rotary-gallop": (0.0, 0.2, 0.7, 0.5),
}
"""Each named gait's phase lags behind LF (fractions of a stride; LF, RF, LH,
RH), the offsets a robot's legs hold when a gait is imposed on them. The walk
is a lateral-sequence walk of quarter lags (LH, LF, RH, RF; limb phase ¼), the
gallops land the hind pair half a stride before the fore pair, the second leg
of each pair a fifth of a stride after the first (leads on the right). Each
pattern gets its own label from :func:`classify`."""

PAIRS: tuple[str, ...] = tuple(_engine.PAIRS)
"""Leg pairs: fore (LF, RF), hind (LH, RH), left (LF, LH), right (RF, RH)."""
PAIR_LEGS: tuple[tuple[int, int], ...] = ((0, 1), (2, 3), (0, 2), (1, 3))
"""The (first, second) legs of each pair of :data:`PAIRS` (as the engine's)."""

PHASE_TOL = 0.1
LOCK_MIN = 0.9
PERIOD_TOL = 0.05


@dataclass(frozen=True)
class GaitSummary:
    """What the gait analysis measured over one window.

    Attributes
    ----------
    gait : str
        Label from :data:`GAITS`.
    sequence : str or None
        ``"lateral"`` or ``"diagonal"`` for a walk, else None.
    stride_period : float
        Mean stride period over the legs (NaN when undefined).
    duty_factor : tuple of 4 floats
        Per leg (LF, RF, LH, RH).
    phase_lag : tuple of 4 floats
        Touchdown lag behind LF as a fraction of the stride, in [0, 1).
    lock : tuple of 4 floats
        Mean resultant length of each lag (1 = locked).
    limb_phase : float
        Hildebrand's limb phase: fore touchdown after the hind one of its
        side, fraction of a stride (:func:`limb_phase`).
    stride_periods : tuple of 4 floats
        Stride period per leg.
    n_touchdowns : tuple of 4 ints
        Touchdowns per leg in the window.
    window : tuple of 2 floats
        The analysed time window.
    """

    gait: str
    sequence: str | None
    stride_period: float
    duty_factor: tuple[float, ...]
    phase_lag: tuple[float, ...]
    lock: tuple[float, ...]
    limb_phase: float
    stride_periods: tuple[float, ...]
    n_touchdowns: tuple[int, ...]
    window: tuple[float, float]
    pair_lag: tuple[float, ...] = (math.nan,) * 4
    pair_lock: tuple[float, ...] = (0.0,) * 4
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def pairs(self) -> dict[str, dict[str, float]]:
        """Per leg pair of :data:`PAIRS`: lag, lock and period ratio.

        The second leg's lag behind the first, its lock, and the ratio of the
        two stride periods (first / second).
        """
        sp = self.stride_periods
        return {
            name: {
                "lag": self.pair_lag[k],
                "lock": self.pair_lock[k],
                "period_ratio": sp[a] / sp[b] if math.isfinite(sp[a] / sp[b]) else math.nan,
            }
            for k, (name, (a, b)) in enumerate(zip(PAIRS, PAIR_LEGS, strict=True))
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (NaN becomes None)."""
        from .jsonable import json_ready

        out: dict[str, Any] = json_ready({**asdict(self), "pairs": self.pairs})
        return out


def events_from_phases(
    t: np.ndarray, theta: np.ndarray
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Touchdown and lift-off times of each leg from sampled unwrapped phases.

    Parameters
    ----------
    t : array, shape (T,)
        Sample times.
    theta : array, shape (T, 4)
        Unwrapped phases.

    Returns
    -------
    touchdowns, liftoffs : list of 4 arrays
        Event times per leg, interpolated linearly between samples.
    """
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    tds: list[np.ndarray] = []
    los: list[np.ndarray] = []
    for i in range(theta.shape[1]):
        th = theta[:, i]
        h = np.floor(th / np.pi).astype(np.int64)
        hmax = np.maximum.accumulate(h)
        # Every new half-cycle level crossed between samples j-1 and j.
        inc = np.diff(hmax)
        j = np.repeat(np.arange(1, len(th)), inc)
        levels = hmax[j - 1] + (np.arange(len(j)) - np.repeat(np.cumsum(inc) - inc, inc)) + 1
        frac = np.clip((levels * np.pi - th[j - 1]) / (th[j] - th[j - 1]), 0.0, 1.0)
        te = t[j - 1] + frac * (t[j] - t[j - 1])
        odd = (levels % 2) != 0
        tds.append(te[odd])
        los.append(te[~odd])
    return tds, los


def _circ_mean(x: np.ndarray) -> tuple[float, float]:
    """Circular mean in [0, 1) and resultant length of fractions ``x`` (not empty)."""
    z = np.exp(2j * np.pi * np.asarray(x)).mean()
    return float(np.angle(z) / (2 * np.pi) % 1.0), float(abs(z))


def _lag_behind(ref: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Circular mean lag of touchdowns ``x`` behind the strides of ``ref``, and its lock.

    Each touchdown's fraction of the enclosing ``ref`` stride; ``(nan, 0)``
    where none falls inside one.
    """
    if len(ref) < 2:
        return math.nan, 0.0
    k = np.searchsorted(ref, x, side="right") - 1
    ok = (k >= 0) & (k < len(ref) - 1)
    if ok.sum() == 0:
        return math.nan, 0.0
    k = k[ok]
    return _circ_mean((x[ok] - ref[k]) / (ref[k + 1] - ref[k]))


def limb_phase(phase_lag: Sequence[float]) -> float:
    """Hildebrand's limb phase from the touchdown lags (LF, RF, LH, RH).

    The fraction of a stride by which each fore foot lands after the hind
    foot of its side, the circular midpoint of the left and right sides (the
    side with both lags known if only one has them; NaN if neither).

    >>> limb_phase([0.0, 0.5, 0.75, 0.25])  # a lateral-sequence walk
    0.25
    """
    return float(_limb_phase_array(_row(phase_lag))[0])


def classify(
    phase_lag: Sequence[float],
    *,
    lock: Sequence[float] | None = None,
    stride_periods: Sequence[float] | None = None,
    tol: float = PHASE_TOL,
    lock_min: float = LOCK_MIN,
    period_tol: float = PERIOD_TOL,
) -> tuple[str, str | None]:
    """The gait label and walk sequence for given lags behind LF (see module docs).

    One row of :func:`classify_batch` (steps 1 to 7; step 8 needs the pair
    locks, which :func:`summarise` passes).

    Examples
    --------
    >>> classify([0.0, 0.5, 0.5, 0.0])
    ('trot', None)
    >>> classify([0.0, 0.5, 0.0, 0.5])
    ('pace', None)
    >>> classify([0.0, 0.0, 0.5, 0.5])
    ('bound', None)
    >>> classify([0.0, 0.5, 0.75, 0.25])
    ('walk', 'lateral')
    """
    codes, seq = classify_batch(
        _row(phase_lag),
        lock=None if lock is None else _row(lock),
        stride_periods=None if stride_periods is None else _row(stride_periods),
        tol=tol,
        lock_min=lock_min,
        period_tol=period_tol,
    )
    return GAITS[codes[0]], SEQUENCES[seq[0]]


SEQUENCES: tuple[str | None, ...] = (None, "lateral", "diagonal")
"""Walk sequences by code (:func:`classify_batch`): none, lateral, diagonal."""
_CODE = {g: np.int8(c) for c, g in enumerate(GAITS)}


def _row(x: Sequence[float] | np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).reshape(1, -1)


def _mod1(x: np.ndarray) -> np.ndarray:
    return np.mod(x, 1.0)


def _d0_array(x: np.ndarray) -> np.ndarray:
    x = _mod1(x)
    return np.minimum(x, 1.0 - x)


def _midpoint_array(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _mod1(a + (_mod1(b - a + 0.5) - 0.5) / 2)


def limb_phases(phase_lag: np.ndarray) -> np.ndarray:
    """:func:`limb_phase` of each row of ``phase_lag`` (B, 4)."""
    return _limb_phase_array(np.asarray(phase_lag, dtype=np.float64))


def _limb_phase_array(lag: np.ndarray) -> np.ndarray:
    """:func:`limb_phase` of each row of ``lag`` (B, 4)."""
    left = _mod1(lag[:, 0] - lag[:, 2])
    right = _mod1(lag[:, 1] - lag[:, 3])
    ok_l, ok_r = np.isfinite(left), np.isfinite(right)
    with np.errstate(invalid="ignore"):
        both = _midpoint_array(left, right)
    return np.where(ok_l & ok_r, both, np.where(ok_l, left, np.where(ok_r, right, np.nan)))


def classify_batch(
    phase_lag: np.ndarray,
    *,
    lock: np.ndarray | None = None,
    stride_periods: np.ndarray | None = None,
    pair_lock: np.ndarray | None = None,
    tol: float = PHASE_TOL,
    lock_min: float = LOCK_MIN,
    period_tol: float = PERIOD_TOL,
) -> tuple[np.ndarray, np.ndarray]:
    """The classifier of the module docs on arrays: one row per trajectory.

    ``phase_lag``, ``lock``, ``stride_periods`` and ``pair_lock`` are (B, 4)
    (legs LF, RF, LH, RH; pairs as :data:`PAIRS`). Returns the gait codes
    (B,) int8 (indices into :data:`GAITS`) and the walk sequence codes (B,)
    int8 (indices into :data:`SEQUENCES`). Step 8 (:func:`classify_pairs`)
    applies where ``pair_lock`` is given and ``stride_periods`` too.
    """
    lag = np.asarray(phase_lag, dtype=np.float64)
    b = lag.shape[0]
    code = np.full(b, -1, dtype=np.int8)  # -1: not decided yet
    seq = np.zeros(b, dtype=np.int8)

    def decide(mask: Any, label: str) -> None:
        code[(code < 0) & mask] = _CODE[label]

    errs = np.errstate(invalid="ignore")
    with errs:
        if stride_periods is not None:
            sp = np.asarray(stride_periods, dtype=np.float64)
            moving = np.isfinite(sp)
            decide(~moving.any(axis=1), "stand")
            decide(~moving.all(axis=1), "irregular")
            spread = sp.max(axis=1) - sp.min(axis=1)
            decide(spread > period_tol * (sp.sum(axis=1) / sp.shape[1]), "irregular")
        decide(~np.isfinite(lag).all(axis=1), "irregular")
        if lock is not None:
            decide((np.asarray(lock, dtype=np.float64) < lock_min).any(axis=1), "irregular")
        fore = lag[:, 1] - lag[:, 0]
        hind = lag[:, 3] - lag[:, 2]
        f_sync, h_sync = _d0_array(fore) <= tol, _d0_array(hind) <= tol
        f_alt = ~f_sync & (np.abs(_mod1(fore) - 0.5) <= tol)
        h_alt = ~h_sync & (np.abs(_mod1(hind) - 0.5) <= tol)
        limb = _limb_phase_array(lag)
        alt = f_alt & h_alt
        decide(alt & (_d0_array(limb) <= tol), "pace")
        decide(alt & (np.abs(_mod1(limb) - 0.5) <= tol), "trot")
        walk = (code < 0) & alt
        seq[walk] = np.where(limb[walk] < 0.5, 1, 2)
        decide(alt, "walk")
        sync = f_sync & h_sync
        fore_hind = _midpoint_array(_mod1(lag[:, 2] - lag[:, 0]), _mod1(lag[:, 3] - lag[:, 1]))
        decide(sync & (_d0_array(fore_hind) <= tol), "pronk")
        decide(sync, "bound")
        decide(f_sync | h_sync, "half-bound")
        # The lead of a pair is the leg that lands second: the right leg when
        # the right-after-left offset is below one half.
        same_lead = (_mod1(fore) < 0.5) == (_mod1(hind) < 0.5)
        decide(same_lead, "transverse-gallop")
        decide(np.ones(b, dtype=bool), "rotary-gallop")
        if pair_lock is not None and stride_periods is not None:
            pairs = _pairs_codes(pair_lock, stride_periods, lock_min, period_tol)
            irregular = (code == _CODE["irregular"]) & (pairs >= 0)
            code[irregular] = pairs[irregular]
    return code, seq


def mean_stride_period(stride_periods: np.ndarray) -> np.ndarray:
    """The stride period of each row (B, 4): the mean over the legs that move (NaN if none)."""
    sp = np.asarray(stride_periods, dtype=np.float64)
    moving = np.isfinite(sp)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(moving, sp, 0.0).sum(axis=1) / moving.sum(axis=1)


def _pairs_codes(
    pair_lock: np.ndarray | Sequence[float],
    stride_periods: np.ndarray | Sequence[float],
    lock_min: float,
    period_tol: float,
) -> np.ndarray:
    """:func:`classify_pairs` on rows: a gait code, or -1 for none."""
    pl = np.asarray(pair_lock, dtype=np.float64).reshape(-1, 4)
    sp = np.asarray(stride_periods, dtype=np.float64).reshape(-1, 4)
    with np.errstate(invalid="ignore"):
        locked = []
        for k, (a, b) in enumerate(PAIR_LEGS):
            pa, pb = sp[:, a], sp[:, b]
            same = np.abs(pa - pb) <= period_tol * (pa + pb) / 2
            ok = np.isfinite(pa) & np.isfinite(pb) & same & (pl[:, k] >= lock_min)
            locked.append(ok)
        drifts = [pl[:, k] < lock_min for k in range(4)]
    out = np.full(len(pl), -1, dtype=np.int8)
    out[locked[2] & locked[3] & drifts[0] & drifts[1]] = _CODE["left-right-unlocked"]
    out[locked[0] & locked[1] & drifts[2] & drifts[3]] = _CODE["fore-hind-unlocked"]
    return out


def classify_pairs(
    pair_lock: Sequence[float],
    stride_periods: Sequence[float],
    *,
    lock_min: float = LOCK_MIN,
    period_tol: float = PERIOD_TOL,
) -> str | None:
    """The label of a state that is not one gait but two locked pairs, or None.

    A pair is *locked* when its second leg's lag behind the first has a lock
    of at least ``lock_min`` and the two stride periods agree within
    ``period_tol``; it *drifts* when its lock is below ``lock_min``.
    ``fore-hind-unlocked``: the fore pair and the hind pair are each locked
    and the left and right pairs both drift (the fore legs run at one rhythm,
    the hind legs at another). ``left-right-unlocked``: likewise with the
    sides.
    """
    c = int(_pairs_codes(pair_lock, stride_periods, lock_min, period_tol)[0])
    return None if c < 0 else GAITS[c]


def analyse_events(
    touchdowns: Sequence[np.ndarray],
    liftoffs: Sequence[np.ndarray],
    window: tuple[float, float],
    *,
    tol: float = PHASE_TOL,
    lock_min: float = LOCK_MIN,
    period_tol: float = PERIOD_TOL,
) -> GaitSummary:
    """Gait measures and label from the events of the four legs in ``window``.

    Parameters
    ----------
    touchdowns, liftoffs : sequence of 4 arrays
        Event times per leg (LF, RF, LH, RH); events outside ``window`` are ignored.
    window : (t0, t1)
        The analysis window.
    tol, lock_min, period_tol : float
        Classifier tolerances (see module docs).
    """
    t0, t1 = float(window[0]), float(window[1])
    td = [np.sort(np.asarray(x, dtype=float)) for x in touchdowns]
    lo = [np.sort(np.asarray(x, dtype=float)) for x in liftoffs]
    td = [x[np.isfinite(x) & (x >= t0) & (x <= t1)] for x in td]
    lo = [x[np.isfinite(x) & (x >= t0) & (x <= t1)] for x in lo]
    n_legs = len(td)
    periods = np.full(n_legs, np.nan)
    duty = np.full(n_legs, np.nan)
    for i in range(n_legs):
        tdi, loi = td[i], lo[i]
        if len(tdi) >= 2:
            span = tdi[-1] - tdi[0]
            periods[i] = span / (len(tdi) - 1)
            # Stance of each whole stride: touchdown to the next lift-off, or to
            # the next touchdown if the leg never lifted off in between.
            nxt = np.searchsorted(loi, tdi[:-1], side="right")
            # (A leg with no lift-off at all stays in stance: np.inf pads.)
            lift = np.append(loi, np.inf)[nxt]
            stance = np.minimum(lift, tdi[1:]) - tdi[:-1]
            duty[i] = float(stance.sum() / span)
    lags = np.full(n_legs, np.nan)
    locks = np.zeros(n_legs)
    if len(td[0]) >= 2:
        lags[0], locks[0] = 0.0, 1.0
        for i in range(1, n_legs):
            lags[i], locks[i] = _lag_behind(td[0], td[i])
    pairs = [_lag_behind(td[a], td[b]) for a, b in PAIR_LEGS]
    return summarise(
        periods,
        duty,
        lags,
        locks,
        [len(x) for x in td],
        (t0, t1),
        [p[0] for p in pairs],
        [p[1] for p in pairs],
        tol=tol,
        lock_min=lock_min,
        period_tol=period_tol,
    )


def summarise(
    periods: Sequence[float] | np.ndarray,
    duty: Sequence[float] | np.ndarray,
    lags: Sequence[float] | np.ndarray,
    locks: Sequence[float] | np.ndarray,
    n_touchdowns: Sequence[int],
    window: tuple[float, float],
    pair_lag: Sequence[float] | np.ndarray = (math.nan,) * 4,
    pair_lock: Sequence[float] | np.ndarray = (0.0,) * 4,
    *,
    tol: float = PHASE_TOL,
    lock_min: float = LOCK_MIN,
    period_tol: float = PERIOD_TOL,
) -> GaitSummary:
    """The :class:`GaitSummary` of a window's per-leg measures (label included).

    :func:`analyse_events` measures one window in Python; the engine's
    ``measure_windows`` measures a whole ensemble's in Rust (the same
    definitions, compared in the tests), and both end here.
    """
    # Plain floats (the same arithmetic as NumPy's on four numbers, faster).
    periods = tuple(float(x) for x in periods)
    lags = tuple(float(x) for x in lags)
    locks = tuple(float(x) for x in locks)
    pair_lag = tuple(float(x) for x in pair_lag)
    pair_lock = tuple(float(x) for x in pair_lock)
    codes, seqs = classify_batch(
        _row(lags),
        lock=_row(locks),
        stride_periods=_row(periods),
        pair_lock=_row(pair_lock),
        tol=tol,
        lock_min=lock_min,
        period_tol=period_tol,
    )
    gait, seq = GAITS[codes[0]], SEQUENCES[seqs[0]]
    return GaitSummary(
        gait=gait,
        sequence=seq,
        stride_period=float(mean_stride_period(_row(periods))[0]),
        duty_factor=tuple(float(x) for x in duty),
        phase_lag=lags,
        lock=locks,
        limb_phase=limb_phase(lags),
        stride_periods=periods,
        n_touchdowns=tuple(int(x) for x in n_touchdowns),
        window=(float(window[0]), float(window[1])),
        pair_lag=pair_lag,
        pair_lock=pair_lock,
    )


MAX_WINDOWS = 100_000
"""The most windows one windowed analysis (:func:`gait_along`) may have."""


def check_windows(span: float, width: float, step: float) -> None:
    """Refuse a ``step`` that cuts ``span`` into more than :data:`MAX_WINDOWS` windows."""
    from .checks import refuse

    n = (span - width) / step + 1 if step > 0 else math.inf
    if not n <= MAX_WINDOWS:
        least = (span - width) / (MAX_WINDOWS - 1)
        raise refuse("step", step, f"step >= {least:.3g} (at most {MAX_WINDOWS} windows)")


def gait_along(
    touchdowns: Sequence[np.ndarray],
    liftoffs: Sequence[np.ndarray],
    t_start: float,
    t_end: float,
    width: float,
    step: float | None = None,
    **classifier: Any,
) -> list[GaitSummary]:
    """Windowed analysis along a long run: windows of ``width`` every ``step``.

    Windows are ``[t_start + j·step, t_start + j·step + width]`` that fit in
    ``[t_start, t_end]``; use it for runs with a slowly changing ω(t).
    """
    step = width if step is None else step
    if not (width > 0 and step > 0):
        raise ValueError(f"width = {width}, step = {step}: both must be > 0")
    check_windows(t_end - t_start, width, step)
    # Sorted once; each window then gets only its own events (a long sweep
    # has thousands of windows, and sorting every leg's whole run in each
    # one made the analysis quadratic).
    td = [np.sort(np.asarray(x, dtype=float)) for x in touchdowns]
    lo = [np.sort(np.asarray(x, dtype=float)) for x in liftoffs]

    def within(xs: list[np.ndarray], a: float, b: float) -> list[np.ndarray]:
        return [x[np.searchsorted(x, a, "left") : np.searchsorted(x, b, "right")] for x in xs]

    out = []
    a = float(t_start)
    while a + width <= t_end + 1e-9:
        b = a + width
        out.append(analyse_events(within(td, a, b), within(lo, a, b), (a, b), **classifier))
        a += step
    return out


LEG_INDEX = {name: i for i, name in enumerate(LEGS)}
