r"""Pseudo-arclength continuation of periodic orbits in ω or any model parameter.

A branch is followed from an orbit of :func:`gaitmodes.orbit.orbit`. The
unknowns are the orbit's state on the section (all but :math:`\theta_{LF}`),
its period and the parameter; the equations are the orbit's (lifted
periodicity) and the arclength condition
:math:`t \cdot (x - x_{\text{pred}}) = 0` along the tangent :math:`t` (the
null vector of the equations' Jacobian, oriented as the previous one). The
derivative in the parameter is a forward difference; the rest is the
engine's exact variational Jacobian. The step adapts to Newton's iterations.

At every point the Floquet multipliers give the stability. Between two
points the code locates, by bisection along the arclength:

* ``fold``: the parameter turns back (its tangent component changes sign);
* where a multiplier leaves the unit circle: ``period-doubling`` (through
  −1), ``torus`` (a complex pair: Neimark–Sacker), and through +1 either a
  ``fold`` (its eigenvector keeps the orbit's symmetries) or a
  ``branch-point`` (it breaks one: a symmetry-breaking bifurcation);
* ``end``: the branch stops, with the reason (the period grows without
  bound, Newton fails at the smallest step, or the range or point budget
  is reached).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .checks import count, real, refuse
from .gait import classify
from .model import MODES, ConfigError, Params, as_params
from .orbit import (
    GUESSES,
    MAX_STEPS,
    ConvergenceError,
    Orbit,
    _measures,
    _Model,
    _symmetries,
    orbit,
)

__all__ = ["BIFURCATIONS", "Branch", "Continuation", "continuation"]

STOP = threading.Event()
"""Set on Ctrl-C: the branches being followed on other threads stop at their next point."""
BIFURCATIONS = ("fold", "period-doubling", "torus", "branch-point", "end")
"""The bifurcation types a continuation reports."""
PARAMS = ("omega", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B")
"""The parameters a branch can be continued in."""


@dataclass
class Point:
    """One orbit on a branch."""

    value: float
    period: float
    multipliers: np.ndarray
    trivial_index: int
    amplitude: tuple[float, ...]
    load: float
    gait: str
    state: np.ndarray

    @property
    def leading(self) -> complex:
        """The non-trivial multiplier of largest modulus."""
        rest = np.delete(self.multipliers, self.trivial_index)
        return complex(rest[np.argmax(np.abs(rest))])

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return abs(self.leading) < 1.0


@dataclass
class Branch:
    """A branch of orbits followed from one start."""

    gait: str
    param: str
    points: list[Point] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the gait and every point."""
        return {
            "gait": self.gait,
            "points": [
                {
                    self.param: p.value,
                    "period": p.period,
                    "leading_multiplier": [p.leading.real, p.leading.imag],
                    "stable": p.stable,
                    "amplitude": dict(zip(MODES, p.amplitude, strict=True)),
                    "load": p.load,
                    "gait": p.gait,
                }
                for p in self.points
            ],
        }


@dataclass
class Continuation:
    """Branches of orbits against a parameter, with their bifurcations."""

    param: str
    branches: list[Branch]
    bifurcations: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the fields of ``gaitmodes continue --json``."""
        return {
            "param": self.param,
            "branches": [b.to_dict() for b in self.branches],
            "bifurcations": self.bifurcations,
        }

    def to_xarray(self) -> Any:
        """Every point of every branch as an xarray Dataset (dimension ``point``)."""
        import xarray as xr

        rows = [(k, p) for k, b in enumerate(self.branches) for p in b.points]
        return xr.Dataset(
            {
                "branch": (("point",), np.array([k for k, _ in rows], dtype=np.int32)),
                self.param: (("point",), np.array([p.value for _, p in rows])),
                "period": (("point",), np.array([p.period for _, p in rows])),
                "leading_modulus": (("point",), np.array([abs(p.leading) for _, p in rows])),
                "stable": (("point",), np.array([p.stable for _, p in rows])),
                "amplitude": (("point", "mode"), np.array([p.amplitude for _, p in rows])),
                "load": (("point",), np.array([p.load for _, p in rows])),
            },
            coords={"mode": list(MODES)},
            attrs={
                "param": self.param,
                "branch_gaits": " ".join(b.gait for b in self.branches),
            },
        )


class _Family:
    """The orbit equations at any value of one parameter."""

    def __init__(self, p: Params, omega: float, param: str, method: str, steps: int) -> None:
        self.p, self.omega, self.param, self.method, self.steps = p, omega, param, method, steps
        self.last: tuple[np.ndarray, dict[str, np.ndarray]] | None = None
        """The last flow with its variations and samples, and the x it was at."""

    def valid(self, value: float) -> bool:
        """Whether the parameter may take ``value`` (the model's own checks)."""
        try:
            self.model(value)
        except ConfigError:
            return False
        return True

    def model(self, value: float) -> _Model:
        if self.param == "omega":
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"omega = {value}: allowed > 0")
            return _Model(self.p, value, self.method, self.steps)
        q = Params(**{**self.p.model_dump(), self.param: value})
        return _Model(q, self.omega, self.method, self.steps)

    def residual(
        self, x: np.ndarray, lift: np.ndarray, variations: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The orbit equations at ``x = (y[1:], T, value)`` and their Jacobian (10 × 11)."""
        y = np.r_[0.0, x[:9]]
        m = self.model(x[10])
        period = x[9]
        f = m.flow(y, period, sample=True)
        self.last = (x.copy(), f)
        r = f["end"] - y - lift
        if not variations:
            return r, None
        eps = 1e-7 * max(1.0, abs(x[10]))
        g = self.model(x[10] + eps).flow(y, period)["end"] - y - lift
        jac = np.column_stack([(f["monodromy"] - np.eye(10))[:, 1:], f["d_period"], (g - r) / eps])
        return r, jac


def _tangent(jac: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    _, _, vt = np.linalg.svd(jac)
    t = vt[-1]
    if prev is not None and t @ prev < 0:
        t = -t
    return t / np.linalg.norm(t)


def _correct(
    fam: _Family, guess: np.ndarray, t: np.ndarray, anchor: np.ndarray, lift: np.ndarray
) -> tuple[np.ndarray, int, np.ndarray] | None:
    try:
        return _newton(fam, guess, t, anchor, lift)
    except ConfigError:  # a Newton iterate outside the parameter's range
        return None


def _newton(
    fam: _Family, guess: np.ndarray, t: np.ndarray, anchor: np.ndarray, lift: np.ndarray
) -> tuple[np.ndarray, int, np.ndarray] | None:
    """Newton on the orbit equations plus ``t · (x − anchor) = 0``.

    Returns the point, the iterations, and the equations' Jacobian there
    (for the next tangent), or None if Newton fails.
    """
    x = guess.copy()
    for k in range(1, 12):
        try:
            r, jac = fam.residual(x, lift)
        except ConvergenceError:
            return None
        assert jac is not None
        big = np.vstack([jac, t])
        rhs = -np.r_[r, t @ (x - anchor)]
        if np.abs(rhs).max() < 1e-10:
            return x, k, jac
        try:
            x = x + np.linalg.solve(big, rhs)
        except np.linalg.LinAlgError:
            return None
        if not (1e-3 < x[9] < 1e6 and np.all(np.isfinite(x))):
            return None
    return None


def _point(fam: _Family, x: np.ndarray, lift: np.ndarray) -> Point:
    m = fam.model(x[10])
    y = np.r_[0.0, x[:9]]
    # The corrector's last flow was at this very point: its monodromy and
    # samples are the point's.
    if fam.last is not None and np.array_equal(fam.last[0], x):
        f = fam.last[1]
    else:
        f = m.flow(y, x[9], sample=True)
    mult = np.linalg.eigvals(f["monodromy"])
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    trivial = int(np.argmin(np.abs(mult - 1.0)))
    period = float(x[9])
    lags, _, amp, load = _measures(m.p, f["samples"], period, np.rint(lift[:4] / (2 * np.pi)))
    gait, _ = classify(lags)
    return Point(float(x[10]), period, mult, trivial, amp, load, gait, y)


def _crossing_type(fam: _Family, x: np.ndarray, a: Point, b: Point, lift: np.ndarray) -> str:
    """The kind of a stability change between two points: by the multiplier that crossed."""
    z = b.leading if abs(b.leading) >= 1 else a.leading
    if abs(z.imag) > 1e-6:
        return "torus"
    if z.real < 0:
        return "period-doubling"
    # Through +1: does the crossing eigenvector keep the orbit's symmetries?
    m = fam.model(x[10])
    y = np.r_[0.0, x[:9]]
    period = float(x[9])
    f = m.flow(y, period, sample=True)
    for s in _symmetries(m, y, f["samples"], period, f["monodromy"]):
        if any(abs(w - z) < 1e-3 for w in s.breaks) and not any(abs(w - z) < 1e-3 for w in s.keeps):
            return "branch-point"
    return "fold"


def _follow(
    fam: _Family,
    start: Orbit,
    lo: float,
    hi: float,
    direction: float,
    step: float,
    max_points: int,
    bifurcations: list[dict[str, Any]],
    branch_id: int,
) -> list[Point]:
    lift = np.r_[2 * np.pi * np.asarray(start.winding), np.zeros(6)]
    value = start.omega if fam.param == "omega" else float(getattr(start.params, fam.param))
    x = np.r_[start.state[1:], start.period, value]
    _, jac = fam.residual(x, lift)
    assert jac is not None
    t = _tangent(jac, None)
    if t[10] * direction < 0:
        t = -t
    points = [_point(fam, x, lift)]
    h, h_min, h_max = step, step / 64, step * 8
    period0 = start.period
    visited = [x.copy()]
    reason = f"reached the end of the range ({lo:g}, {hi:g})"
    while len(points) < max_points:
        if STOP.is_set():
            raise KeyboardInterrupt
        guess = x + h * t
        if not fam.valid(guess[10]):
            if h / 2 < h_min:
                reason = f"{fam.param} leaves its allowed range (at {guess[10]:.4g})"
                break
            h /= 2
            continue
        got = _correct(fam, guess, t, guess, lift)
        if got is None:
            if h / 2 < h_min:
                reason = "Newton's iteration fails at the smallest step"
                break
            h /= 2
            continue
        x_new, its, jac = got
        t_new = _tangent(jac, t)
        p = _point(fam, x_new, lift)
        a = points[-1]
        if t[10] * t_new[10] < 0:
            bifurcations.append(
                {"type": "fold", fam.param: p.value, "branch": branch_id, "period": p.period}
            )
        if a.stable != p.stable:
            kind = _crossing_type(fam, x_new, a, p, lift)
            value, bracket = _bisect_stability(fam, x, t, h, lift, a.stable)
            bifurcations.append(
                {"type": kind, fam.param: value, "branch": branch_id, "period": p.period}
            )
            points += bracket
        points.append(p)
        x, t = x_new, t_new
        visited.append(x.copy())
        # Back where the branch has been (a closed loop of orbits): stop.
        if len(visited) > 10:
            old = np.array(visited[:-10])
            if np.min(np.linalg.norm(old - x, axis=1)) < 0.5 * h:
                reason = "the branch closes on itself (a loop of orbits)"
                break
        if p.period > 20 * period0:
            reason = f"the period grows without bound ({p.period:.3g}, from {period0:.3g})"
            break
        # Out of the range and heading further out (a start outside it comes in).
        if (p.value > hi and t[10] > 0) or (p.value < lo and t[10] < 0):
            break
        h = min(h_max, h * 1.5) if its <= 3 else max(h_min, h / 2) if its > 6 else h
    else:
        reason = f"the point budget ({max_points}) is spent"
    bifurcations.append(
        {"type": "end", fam.param: points[-1].value, "branch": branch_id, "reason": reason}
    )
    return points


def _bisect_stability(
    fam: _Family, x: np.ndarray, t: np.ndarray, h: float, lift: np.ndarray, stable_at_a: bool
) -> tuple[float, list[Point]]:
    """Where stability changes between ``x`` and ``x + h·t``, by bisection.

    Returns the parameter and the two points that bracket it closest (one
    on each side; none where a correction failed), which join the branch so
    that its stability windows end where the stability changes.
    """
    a, b = 0.0, h
    value = float((x + h * t)[10])
    near: dict[bool, Point] = {}
    for _ in range(30):
        mid = (a + b) / 2
        got = _correct(fam, x + mid * t, t, x + mid * t, lift)
        if got is None:
            break
        p = _point(fam, got[0], lift)
        value = p.value
        near[p.stable] = p
        if p.stable == stable_at_a:
            a = mid
        else:
            b = mid
        if b - a < 1e-7:
            break
    return value, [near[k] for k in (stable_at_a, not stable_at_a) if k in near]


STARTS = {"walk": 0.7, "trot": 1.5, "pace": 1.5, "bound": 3.0, "pronk": 1.5}
"""Where each gait's branch starts in ω (the paper's values)."""


def continuation(
    model: Params | str = "horse",
    *,
    param: str = "omega",
    lo: float = 0.3,
    hi: float = 5.0,
    gaits: tuple[str, ...] = ("walk", "trot", "pace", "bound", "pronk"),
    start: float | None = None,
    omega: float = 1.5,
    step: float = 0.1,
    max_points: int = 400,
    method: str = "rk4",
    steps: int = 400,
    threads: int = 2,
    **overrides: Any,
) -> Continuation:
    """Follow the branch of each gait in ``gaits`` both ways, within ``[lo, hi]``.

    In ω, each gait's orbit is found at its :data:`STARTS` value (or
    ``start``); in another parameter, at the model's value (or ``start``) with
    ω = ``omega``. A gait with no orbit there is skipped, and one found to be
    another gait is followed once. Branches run on ``threads`` threads (the
    engine releases the GIL), each the same whatever the count.
    """
    from concurrent.futures import ThreadPoolExecutor

    if param not in PARAMS:
        raise refuse("param", param, ", ".join(map(repr, PARAMS)))
    lo = real("lo", lo, low=0.0, high=1e3)
    hi = real("hi", hi, low=lo, low_open=True, high=1e3)
    step = real("step", step, low=0.0, low_open=True, high=10.0)
    max_points = count("max_points", max_points, low=2, high=100_000)
    steps = count("steps", steps, low=8, high=MAX_STEPS)
    threads = count("threads", threads, low=1, high=64)
    if start is not None:
        start = real("start", start, low=lo, high=hi)
    for g in gaits:
        if g not in GUESSES:
            raise refuse("gaits", g, ", ".join(map(repr, GUESSES)))
    base = as_params(model, dict(overrides))

    def start_of(g: str) -> float:
        if start is not None:
            return float(start)
        if param == "omega":
            return STARTS.get(g, 1.5)
        return float(getattr(base, param))

    def found(g: str) -> Orbit | None:
        v = start_of(g)
        p = base if param == "omega" else Params(**{**base.model_dump(), param: v})
        try:
            o = orbit(p, v if param == "omega" else omega, gait=g, method=method, steps=int(steps))
        except ConvergenceError:
            return None
        return o if o.gait == g else None

    def follow(task: tuple[int, Orbit, float]) -> tuple[list[Point], list[dict[str, Any]]]:
        k, o, direction = task
        fam = _Family(o.params, o.omega, param, method, int(steps))
        bif: list[dict[str, Any]] = []
        return _follow(fam, o, lo, hi, direction, step, max_points, bif, k), bif

    pool = ThreadPoolExecutor(threads)
    try:
        starts = list(pool.map(found, gaits))
        todo = [(g, o) for g, o in zip(gaits, starts, strict=True) if o is not None]
        # Each branch's two directions are tasks of their own.
        tasks = [(k, o, d) for k, (_, o) in enumerate(todo) for d in (+1.0, -1.0)]
        done = list(pool.map(follow, tasks))
    except KeyboardInterrupt:
        # Ctrl-C: every branch in flight stops at its next point.
        STOP.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown()
        STOP.clear()
    branches: list[Branch] = []
    bifurcations: list[dict[str, Any]] = []
    for k, (g, _) in enumerate(todo):
        (up, b_up), (down, b_down) = done[2 * k], done[2 * k + 1]
        branches.append(Branch(g, param, down[::-1] + up[1:]))
        bifurcations += b_up + b_down
    return Continuation(param, branches, bifurcations)
