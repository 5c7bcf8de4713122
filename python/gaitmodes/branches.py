r"""Pseudo-arclength continuation of periodic orbits in ω or any model parameter.

A branch is followed from an orbit of :func:`gaitmodes.orbits.orbit`. The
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
* ``pitchfork``: a fold of a branch at another branch's branch point (the
  same parameter, period and load): the branch is that branch point's
  symmetry-broken branch, and merges there into the symmetric one as its
  asymmetry goes to zero (the horse's walk into the trot at ω = 1.18403).
  ``joins`` names the symmetric branch;
* ``end``: the branch stops, with the reason (the period grows without
  bound, Newton fails at the smallest step, or the range or point budget
  is reached).
"""

from __future__ import annotations

import math
import threading
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .checks import count, real, refuse, renamed_span, span
from .errors import warn_deprecated
from .gait import classify
from .model import MODES, ConfigError, Params, as_params
from .orbits import (
    GUESSES,
    LAG_TOL,
    MAX_STEPS,
    ConvergenceError,
    Flow,
    Multipliers,
    Orbit,
    measures,
    orbit,
    symmetries,
)
from .outcome import Outcome, worst

__all__ = ["BIFURCATIONS", "LOCATE_TOL", "Bifurcation", "Branch", "Continuation", "continuation"]

_Followed = tuple["_Family", np.ndarray, "_Path"]
STOP = threading.Event()
"""Set on Ctrl-C: the branches being followed on other threads stop at their next point."""


@contextmanager
def stoppable_pool(threads: int) -> Iterator[Any]:
    """A thread pool whose tasks stop at their next point on Ctrl-C (:data:`STOP`)."""
    from concurrent.futures import ThreadPoolExecutor

    pool = ThreadPoolExecutor(threads)
    try:
        yield pool
    except KeyboardInterrupt:
        # Ctrl-C: every task in flight stops at its next point.
        STOP.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown()
        STOP.clear()


BIFURCATIONS = ("fold", "pitchfork", "period-doubling", "torus", "branch-point", "end")
"""The bifurcation types a continuation reports."""
LOCATE_TOL = 1e-7
"""A bifurcation is *located* when the two orbits that bracket it, one on each
side, are within this arclength of each other."""
DEFAULT_STEPS = 200
"""Steps per period of the continuation (rk4): its bifurcations agree with 400 steps to 1e-5
in ω wherever the period is below about 60 (docs/stability.md)."""
PARAMS = ("omega", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B")
"""The parameters a branch can be continued in."""


@dataclass
class Point:
    """One orbit on a branch."""

    value: float
    period: float
    multipliers: np.ndarray
    trivial_index: int
    mode_amplitude: tuple[float, ...]
    """Half the peak-to-peak range of each body mode over the period."""
    load: float
    gait: str
    state: np.ndarray

    @property
    def amplitude(self) -> tuple[float, ...]:
        """Deprecated: ``mode_amplitude`` (as an Orbit's and a Simulation's)."""
        warn_deprecated("Point.amplitude", "Point.mode_amplitude")
        return self.mode_amplitude

    @property
    def floquet(self) -> Multipliers:
        """The multipliers as the one value orbits and branch points share."""
        return Multipliers(self.multipliers, self.trivial_index)

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return self.floquet.stable

    @property
    def leading(self) -> complex:
        """Deprecated: ``floquet.leading`` (the name an Orbit uses too)."""
        warn_deprecated("Point.leading", "Point.floquet.leading")
        return self.floquet.leading

    @property
    def unstable_count(self) -> int:
        """Deprecated: ``floquet.unstable_count``."""
        warn_deprecated("Point.unstable_count", "Point.floquet.unstable_count")
        return self.floquet.unstable_count

    @property
    def critical(self) -> complex:
        """Deprecated: ``floquet.critical``."""
        warn_deprecated("Point.critical", "Point.floquet.critical")
        return self.floquet.critical


@dataclass
class Branch(Outcome):
    """A branch of orbits followed from one start.

    ``status`` is the worse of its two ends' (see :class:`Bifurcation`), and
    ``message`` says how each end came.
    """

    gait: str
    param: str
    points: list[Point] = field(default_factory=list)
    parent: int | None = None
    """The branch this one was switched from at a branch point (None: found from a gait)."""
    switched_at: float | None = None
    """The parameter value of that branch point."""
    status: str = "ok"
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the gait, the outcome and every point."""
        return {
            "gait": self.gait,
            **self.outcome(),
            "parent": self.parent,
            "switched_at": self.switched_at,
            "points": [
                {
                    self.param: p.value,
                    "period": p.period,
                    "leading_multiplier": [p.floquet.leading.real, p.floquet.leading.imag],
                    "stable": p.stable,
                    "mode_amplitude": dict(zip(MODES, p.mode_amplitude, strict=True)),
                    "load": p.load,
                    "gait": p.gait,
                }
                for p in self.points
            ],
        }


@dataclass
class Bifurcation(Outcome):
    """A bifurcation on a branch of a :class:`Continuation`, or the branch's end.

    Bisection brackets it between two corrected orbits, one on each side;
    ``located`` says whether they are within :data:`LOCATE_TOL` of arclength
    of each other. Where a Newton correction fails first (beside a singular
    point of the equations), the bracket stays wider, ``located`` is False,
    and ``value`` is the best estimate inside it.
    """

    type: str
    """One of :data:`BIFURCATIONS`."""
    param: str
    """The continuation's parameter."""
    value: float
    """The parameter's value there."""
    period: float | None = None
    """The orbit's period there (None for an end)."""
    branch: int = -1
    """The index of its branch in :attr:`Continuation.branches`."""
    bracket: tuple[float, float] | None = None
    """The parameter values of the two orbits that bracket it (None for an end)."""
    width: float | None = None
    """The arclength between those two orbits."""
    located: bool = True
    """Whether ``width`` is within :data:`LOCATE_TOL`."""
    reason: str | None = None
    """Why the branch ends (``end`` only)."""
    joins: int | None = None
    """The branch this one runs into at its end (``end`` only), if any."""
    switches_to: int | None = None
    """The branch switched to at this branch point, if one was found."""
    switch: str | None = None
    """Why no branch was switched to at this branch point."""
    load: float | None = None
    """The orbit's load there (None for an end)."""
    end_status: str = "ok"
    """An end's outcome (``ok``, ``out-of-range``, ``no-convergence``, ``budget``)."""

    @property
    def status(self) -> str:
        """An end's outcome; a bifurcation's: ``ok`` if located, else ``no-convergence``."""
        if self.type == "end":
            return self.end_status
        return "ok" if self.located else "no-convergence"

    @property
    def message(self) -> str:
        """One line: an end's reason, or where the bifurcation is and how closely."""
        if self.type == "end":
            return self.reason or ""
        where = f"{self.type} at {self.param} = {self.value:.8g}"
        if self.width is None or not math.isfinite(self.width):
            return where
        if self.located:
            return f"{where} (bracket {self.width:.1e} wide)"
        return f"{where}, not located: its bracket is {self.width:.1e} wide (> {LOCATE_TOL:g})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``type``, the parameter's name with its value, and the rest that is set."""
        out: dict[str, Any] = {
            "type": self.type,
            self.param: self.value,
            "branch": self.branch,
            "status": self.status,
            "success": self.success,
        }
        if self.type != "end":
            out.update(
                period=self.period,
                bracket=None if self.bracket is None else list(self.bracket),
                width=self.width,
                located=self.located,
            )
        for key in ("reason", "joins", "switches_to", "switch"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out

    def __getitem__(self, key: str) -> Any:
        """The dict a bifurcation used to be (deprecated: use the attributes)."""
        attr = "value" if key == self.param else key
        warn_deprecated(f"a bifurcation's [{key!r}]", f"Bifurcation.{attr} (or .to_dict())")
        return self.to_dict()[key]

    def __contains__(self, key: str) -> bool:
        return key in self.to_dict()


@dataclass
class Continuation(Outcome):
    """Branches of orbits against a parameter, with their bifurcations.

    ``status`` is the worst of its branches' and bifurcations' outcomes
    (``ok`` when every branch ended naturally and every bifurcation was
    located), and ``message`` names the first that was not.
    """

    def _repr_html_(self) -> str:
        """How it shows itself in Jupyter (:mod:`gaitmodes.notebook`)."""
        from .notebook import continuation_html

        return continuation_html(self)

    param: str
    branches: list[Branch]
    bifurcations: list[Bifurcation]
    method: str = "rk4"
    steps: int = DEFAULT_STEPS
    """The method and steps per period of every orbit on the branches."""

    @property
    def _outcomes(self) -> list[tuple[str, str]]:
        out = [(b.status, f"the {b.gait} branch: {b.message}") for b in self.branches]
        return out + [(x.status, x.message) for x in self.bifurcations if x.type != "end"]

    @property
    def status(self) -> str:
        """The worst outcome of its branches and bifurcations."""
        return worst(s for s, _ in self._outcomes)

    @property
    def message(self) -> str:
        """One line: how many branches and bifurcations, and the first that failed."""
        n_bif = sum(x.type != "end" for x in self.bifurcations)
        head = f"{len(self.branches)} branches in {self.param}, {n_bif} bifurcations"
        bad = [m for s, m in self._outcomes if s == self.status and not self.success]
        return f"{head}; {bad[0]}" if bad else head

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the fields of ``gaitmodes continue --json``."""
        return {
            **self.outcome(),
            "param": self.param,
            "method": self.method,
            "steps": self.steps,
            "branches": [b.to_dict() for b in self.branches],
            "bifurcations": [b.to_dict() for b in self.bifurcations],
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
                "leading_modulus": (
                    ("point",),
                    np.array([abs(p.floquet.leading) for _, p in rows]),
                ),
                "stable": (("point",), np.array([p.stable for _, p in rows])),
                "mode_amplitude": (
                    ("point", "mode"),
                    np.array([p.mode_amplitude for _, p in rows]),
                ),
                "load": (("point",), np.array([p.load for _, p in rows])),
            },
            coords={"mode": list(MODES)},
            attrs={
                "param": self.param,
                "branch_gaits": " ".join(b.gait for b in self.branches),
                "branch_parents": np.array(
                    [-1 if b.parent is None else b.parent for b in self.branches], dtype=np.int32
                ),
                "branch_switched_at": np.array(
                    [math.nan if b.switched_at is None else b.switched_at for b in self.branches]
                ),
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

    def model(self, value: float) -> Flow:
        if self.param == "omega":
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"omega = {value}: allowed > 0")
            return Flow(self.p, value, self.method, self.steps)
        q = self.p.replace(**{self.param: value})
        return Flow(q, self.omega, self.method, self.steps)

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
        g = self.model(x[10] + eps).flow(y, period, variations=False)["end"] - y - lift
        jac = np.column_stack([(f["monodromy"] - np.eye(10))[:, 1:], f["d_period"], (g - r) / eps])
        return r, jac


def _tangent(jac: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    _, _, vt = np.linalg.svd(jac)
    t = vt[-1]
    if prev is not None and t @ prev < 0:
        t = -t
    out: np.ndarray = t / np.linalg.norm(t)
    return out


def _correct(
    fam: _Family,
    guess: np.ndarray,
    t: np.ndarray,
    anchor: np.ndarray,
    lift: np.ndarray,
    hasty: bool = False,
) -> tuple[np.ndarray, int, np.ndarray] | None:
    try:
        return _newton(fam, guess, t, anchor, lift, hasty)
    except ConfigError:  # a Newton iterate outside the parameter's range
        return None


def _newton(
    fam: _Family,
    guess: np.ndarray,
    t: np.ndarray,
    anchor: np.ndarray,
    lift: np.ndarray,
    hasty: bool = False,
) -> tuple[np.ndarray, int, np.ndarray] | None:
    """Newton on the orbit equations plus ``t · (x − anchor) = 0``.

    Returns the point, the iterations, and the equations' Jacobian there
    (for the next tangent), or None if Newton fails.
    """
    x = guess.copy()
    last = math.inf
    for k in range(1, 12):
        try:
            r, jac = fam.residual(x, lift)
        except ConvergenceError:
            return None
        assert jac is not None
        big = np.vstack([jac, t])
        rhs = -np.r_[r, t @ (x - anchor)]
        size = float(np.abs(rhs).max())
        if size < 1e-10:
            return x, k, jac
        # Diverging (the residual grows past the third iterate): give up
        # early, so that a step is halved sooner. Not near a bifurcation,
        # where Newton converges slowly and bisection needs every point.
        if hasty and k > 2 and size > last:
            return None
        last = size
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
    floquet = Multipliers.of(np.linalg.eigvals(f["monodromy"]))
    period = float(x[9])
    lags, _, amp, load = measures(m.p, f["samples"], period, np.rint(lift[:4] / (2 * np.pi)))
    gait, _ = classify(lags, tol=LAG_TOL)
    return Point(float(x[10]), period, floquet.values, floquet.trivial_index, amp, load, gait, y)


def _symmetries_at(fam: _Family, x: np.ndarray, lift: np.ndarray) -> tuple[Point, list[Any]]:
    """The point at ``x`` and its orbit's symmetries (each sorting the multipliers)."""
    p = _point(fam, x, lift)
    m = fam.model(x[10])
    y = np.r_[0.0, x[:9]]
    f = m.flow(y, p.period, sample=True)
    return p, symmetries(m, y, f["samples"], p.period, f["monodromy"])


def _crossing_type(
    fam: _Family, xc: np.ndarray, x: np.ndarray, lift: np.ndarray
) -> tuple[str, frozenset[str]]:
    """The kind of the stability change at ``xc`` (a bisected point), ``x`` the step past it.

    The multiplier on the unit circle at ``xc`` gives the kind: complex
    (``torus``), −1 (``period-doubling``) or +1. Through +1, the crossing
    multiplier at ``x`` (the non-trivial one nearest 1) is sorted by the
    orbit's symmetries there: a ``branch-point`` where it breaks one, a
    ``fold`` where it keeps them all. (At ``xc`` itself the equations are
    near singular in the breaking direction, and Newton leaves the orbit
    asymmetric by about the residual over that distance: too much to test.)
    Also returns the names of the symmetries at ``x``.
    """
    p, syms = _symmetries_at(fam, x, lift)
    names = frozenset(s.name for s in syms)
    kind = _point(fam, xc, lift).floquet.crossing
    if kind != "+1":
        return kind, names
    trivial = p.floquet.trivial
    rest = p.floquet.nontrivial
    w = complex(rest[np.argmin(np.abs(rest - 1.0))])
    for s in syms:
        keeps = list(s.keeps)
        keeps.pop(int(np.argmin(np.abs(np.array(keeps) - trivial))))
        if min(abs(v - w) for v in s.breaks) < min((abs(v - w) for v in keeps), default=np.inf):
            return "branch-point", names
    return "fold", names


@dataclass
class _Crossing:
    """A located stability change: where, and the branch's tangent there."""

    kind: str
    x: np.ndarray
    tangent: np.ndarray
    value: float
    period: float
    load: float = math.nan
    symmetries: frozenset[str] = frozenset()
    """The names of the branch's symmetries there."""
    bracket: tuple[float, float] | None = None
    """The parameter values of the bracketing orbits (see :class:`Bifurcation`)."""
    width: float = math.nan
    """The arclength between them."""
    record: Bifurcation | None = None
    """Its entry in the bifurcations."""

    def bifurcation(self, param: str) -> Bifurcation:
        """Its entry in the bifurcations (made once)."""
        if self.record is None:
            self.record = Bifurcation(
                self.kind,
                param,
                self.value,
                self.period,
                bracket=self.bracket,
                width=self.width,
                located=bool(self.width <= LOCATE_TOL),
                load=self.load,
            )
        return self.record


@dataclass
class _Path:
    """What following a branch one way gives."""

    points: list[Point]
    bifurcations: list[Bifurcation]
    crossings: list[_Crossing]
    meets: int | None = None
    """The key of the known branch point it ended at, if any."""


def _follow(
    fam: _Family,
    x: np.ndarray,
    t: np.ndarray,
    lift: np.ndarray,
    lo: float,
    hi: float,
    step: float,
    max_points: int,
    known: _Known | None = None,
) -> _Path:
    """Follow a branch from ``x`` along the tangent ``t``.

    Returns its points, its bifurcations (``branch`` not yet set) and the
    located stability changes. A branch stops where it meets a ``known``
    branch point or joins a known branch (its ``end`` records which as
    ``joins``, and the path the branch point's key as ``meets``).
    """
    known = known or _Known()
    armed = False
    points = [_point(fam, x, lift)]
    bifurcations: list[Bifurcation] = []
    crossings: list[_Crossing] = []
    h, h_min, h_max = step, step / 64, step * 8
    period0 = float(x[9])
    reason = f"reached the end of the range ({lo:g}, {hi:g})"
    status = "ok"
    met: tuple[float, str, int | None, int] | None = None
    while len(points) < max_points and met is None:
        if STOP.is_set():
            raise KeyboardInterrupt
        guess = x + h * t
        if not fam.valid(guess[10]):
            if h / 2 < h_min:
                reason = f"{fam.param} leaves its allowed range (at {guess[10]:.4g})"
                status = "out-of-range"
                break
            h /= 2
            continue
        got = _correct(fam, guess, t, guess, lift, hasty=True)
        if got is None:
            if h / 2 < h_min:
                reason = "Newton's iteration fails at the smallest step"
                status = "no-convergence"
                break
            h /= 2
            continue
        x_new, its, jac = got
        x_prev = x
        t_new = _tangent(jac, t)
        p = _point(fam, x_new, lift)
        a = points[-1]
        if t[10] * t_new[10] < 0:
            # The parameter turns back: a fold, where the tangent's parameter
            # component changes sign.
            f, near = _bisect(fam, x, x_new, t, h, lift, _heading(t), multiplier=False)
            at = f if f is not None else _Crossing("", x_new, t, p.value, p.period, p.load)
            at.kind = "fold"
            bifurcations.append(at.bifurcation(fam.param))
            # A branch that arrives at a branch point of another turns back
            # there as its own mirror image: it meets that branch.
            met = _meeting(known, [*points[-2:], *near, p])
        if a.floquet.unstable_count != p.floquet.unstable_count:
            c, bracket = _bisect(fam, x, x_new, t, h, lift, _unstable(a.floquet.unstable_count))
            if c is not None:
                c.kind, c.symmetries = _crossing_type(fam, c.x, x_new, lift)
                crossings.append(c)
                bifurcations.append(c.bifurcation(fam.param))
                met = met or _meeting(known, [a, *bracket, p])
            points += bracket
        points.append(p)
        x, t = x_new, t_new
        if known.paths and met is None:
            # On a known branch (off its branch points): joined it. Armed
            # once the branch has left the one it started on.
            d, k = known.nearest(points[0], p)
            if armed and d < 1e-3:
                gait, branch = known.paths[k][0], known.paths[k][1]
                # Near one of that branch's branch points: met there.
                bp = _meeting(known, points[-3:], branch=branch, tol=1e-2)
                met = bp or (p.value, gait, None, branch)
            armed = armed or d > 5e-3
        # Back where the branch has been, or at a mirror image of it (the
        # same parameter, period and load): a closed loop of orbits.
        if _returns(points):
            reason = "the branch closes on itself (a loop of orbits, up to symmetry)"
            break
        if p.period > 20 * period0:
            reason = f"the period grows without bound ({p.period:.3g}, from {period0:.3g})"
            break
        # Out of the range: the branch ends on its edge, and nothing past it is kept.
        if not lo <= p.value <= hi:
            points, bifurcations, crossings = _within(points, bifurcations, crossings, lo, hi)
            edge = _at_value(fam, x_prev, x_new, hi if p.value > hi else lo, lift)
            if edge is not None and (not points or edge[10] != points[-1].value):
                points.append(_point(fam, edge, lift))
            break
        h = min(h_max, h * 1.5) if its <= 3 else max(h_min, h / 2) if its > 6 else h
    else:
        if met is None:
            reason = f"the point budget ({max_points}) is spent"
            status = "budget"
    end = Bifurcation("end", fam.param, points[-1].value)
    key = None
    if met is not None:
        value, gait, key, end.joins = met
        where = "at its branch point " if key is not None else ""
        reason = f"meets the {gait} branch {where}({fam.param} = {value:.5g})"
    end.reason, end.end_status = reason, status
    bifurcations.append(end)
    return _Path(points, bifurcations, crossings, key)


def _within(
    points: list[Point],
    bifurcations: list[Bifurcation],
    crossings: list[_Crossing],
    lo: float,
    hi: float,
) -> tuple[list[Point], list[Bifurcation], list[_Crossing]]:
    """What of a path lies inside ``[lo, hi]``."""
    return (
        [q for q in points if lo <= q.value <= hi],
        [b for b in bifurcations if lo <= b.value <= hi],
        [c for c in crossings if lo <= c.value <= hi],
    )


def _at_value(
    fam: _Family, x0: np.ndarray, x1: np.ndarray, value: float, lift: np.ndarray
) -> np.ndarray | None:
    """The orbit at ``param = value`` between the points ``x0`` and ``x1`` (None: not found).

    Newton from the secant's point there, the parameter held (a natural
    parameter step: the range's edge is not at a fold).
    """
    s = (value - x0[10]) / (x1[10] - x0[10])
    guess = x0 + s * (x1 - x0)
    guess[10] = value
    pin = np.zeros_like(guess)
    pin[10] = 1.0
    got = _correct(fam, guess, pin, guess, lift)
    return None if got is None else got[0]


def _path_distance(path: np.ndarray, here: np.ndarray) -> float:
    """The distance from ``here`` to the polyline through the rows of ``path``."""
    a, ab = path[:-1], np.diff(path, axis=0)
    s = np.einsum("ij,ij->i", here - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    near = a + np.clip(s, 0.0, 1.0)[:, None] * ab
    return float(np.min(np.linalg.norm(near - here, axis=1)))


def _invariants(points: list[Point]) -> np.ndarray:
    """Each point's parameter, period and load: the same for an orbit and its mirror images."""
    return np.array([(p.value, p.period, p.load) for p in points])


@dataclass
class _Known:
    """What a switched branch may run into: the branch points and branches found before it."""

    points: tuple[tuple[float, float, float, str, int, int], ...] = ()
    """Each branch point's parameter value, period, load, branch gait, key and branch index."""
    paths: tuple[tuple[str, int, np.ndarray], ...] = ()
    """Each branch's gait, index and invariants (:func:`_invariants`) along it."""

    def nearest(self, origin: Point, p: Point) -> tuple[float, int]:
        """The distance of ``p`` from the nearest path (relative to ``origin``'s invariants)."""
        scale = np.maximum(np.abs(_invariants([origin])[0]), 1e-12)
        here = _invariants([p])[0] / scale
        d = [_path_distance(path / scale, here) for _, _, path in self.paths]
        k = int(np.argmin(d))
        return d[k], k


def _meeting(
    known: _Known, last: list[Point], branch: int | None = None, tol: float = 1e-3
) -> tuple[float, str, int, int] | None:
    """The known branch point (of ``branch``, or any) that one of the ``last`` points is at.

    At: the parameter, period and load all within ``tol`` (relative; the
    branch point is a located crossing, the points are steps or bisected
    points near it). Returns its value, branch gait, key and branch index.
    """
    inv = _invariants(last)
    for value, period, load, gait, key, on in known.points:
        if branch is not None and on != branch:
            continue
        ref = np.array([value, period, load])
        if np.min(np.max(np.abs(inv - ref) / np.maximum(np.abs(ref), 1e-12), axis=1)) < tol:
            return value, gait, key, on
    return None


def _returns(points: list[Point], skip: int = 10) -> bool:
    """Whether the last point lies on the branch's path before its last ``skip`` points.

    The path is drawn in the symmetry-blind invariants (parameter, period,
    load): a mirror image of an orbit lies where the orbit does. Near means
    within a quarter of the last step there.
    """
    if len(points) <= skip + 1:
        return False
    inv = _invariants(points)
    step = float(np.linalg.norm(inv[-1] - inv[-2]))
    return _path_distance(inv[:-skip], inv[-1]) < 0.25 * step


def _heading(t: np.ndarray) -> Callable[[Point, np.ndarray], bool]:
    """Whether a point's tangent (from its Jacobian) heads the parameter the way ``t`` does."""
    return lambda p, jac: bool(_tangent(jac, t)[10] * t[10] > 0)


def _unstable(n: int) -> Callable[[Point, np.ndarray], bool]:
    """Whether a point has ``n`` unstable multipliers."""
    return lambda p, jac: p.floquet.unstable_count == n


def _bisect(
    fam: _Family,
    x: np.ndarray,
    x_end: np.ndarray,
    t: np.ndarray,
    h: float,
    lift: np.ndarray,
    same: Callable[[Point, np.ndarray], bool],
    multiplier: bool = True,
) -> tuple[_Crossing | None, list[Point]]:
    """Where ``same`` (of a point and the Jacobian there) turns false between ``x`` and ``x_end``.

    ``x_end`` is the corrected point of the step ``x + h·t``. Bisection along
    the arclength, to :data:`LOCATE_TOL` of it: each midpoint is corrected on
    its plane ``t·(y − (x + s·t)) = 0`` from the chord between the two
    bracketing corrected points (off the chord by the branch's curvature over
    the bracket only). Where that correction fails (beside a singular point
    of the equations), a point a third of the way in from either end is
    tried before giving up with the bracket it has. Returns the crossing
    (None where no correction succeeded) and the two points that bracket it
    closest (one on each side). ``multiplier``: ``same`` counts the
    multipliers outside the unit circle (else it is a fold's heading).
    """
    a, b = 0.0, h
    xa, xb = x, x_end
    near: dict[bool, tuple[Point, np.ndarray]] = {}
    best: np.ndarray | None = None
    while b - a > LOCATE_TOL:
        got = None
        for frac in (0.5, 1 / 3, 2 / 3):
            mid = a + frac * (b - a)
            if not a < mid < b:
                continue
            guess = xa + frac * (xb - xa)
            got = _correct(fam, guess, t, x + mid * t, lift)
            if got is not None:
                break
        if got is None:
            break
        p = _point(fam, got[0], lift)
        side = same(p, got[2])
        near[side] = (p, got[0])
        best = got[0]
        if side:
            a, xa = mid, got[0]
        else:
            b, xb = mid, got[0]
    bracket = [near[k][0] for k in (True, False) if k in near]
    if best is None:
        return None, bracket
    # The tangent there is the step's: at a branch point the null space is
    # two-dimensional, and the SVD picks any mix of the two directions.
    crossing = _Crossing("", best, t, float(best[10]), float(best[9]))
    crossing.load = near[True][0].load if True in near else math.nan
    crossing.width = b - a
    crossing.bracket = (float(xa[10]), float(xb[10]))
    if multiplier and True in near and False in near:
        # Between the two sides: where the critical multiplier's modulus
        # reaches 1, linearly in the parameter (exact to the bracket's
        # square).
        ma = abs(near[True][0].floquet.critical) - 1.0
        mb = abs(near[False][0].floquet.critical) - 1.0
        va, vb = crossing.bracket
        if ma * mb < 0:
            crossing.value = va + (vb - va) * (ma / (ma - mb))
    return crossing, bracket


def _switch(
    fam: _Family, c: _Crossing, lift: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The first point and tangent of the branch that crosses at the branch point ``c``.

    At a branch point the equations' Jacobian has a two-dimensional null
    space: the branch's own tangent and the new branch's direction ``φ``
    (the symmetry-breaking eigenvector). The new branch is corrected from
    ``x + δφ`` on the plane ``φ · (x − x_c) = δ``; its mirror image (from
    ``−δ``) is the same branch under the broken symmetry.
    """
    _, jac = fam.residual(c.x, lift)
    assert jac is not None
    _, _, vt = np.linalg.svd(jac)
    null = vt[-2:]
    # The direction in the null space orthogonal to the branch's tangent.
    a = null @ c.tangent
    phi = a[1] * null[0] - a[0] * null[1]
    phi /= np.linalg.norm(phi)
    for delta in (step / 2, step / 4, step / 8):
        guess = c.x + delta * phi
        got = _correct(fam, guess, phi, guess, lift)
        if got is None:
            continue
        x_new, _, jac_new = got
        # Not back on the branch it left: the new orbit has lost a symmetry.
        _, syms = _symmetries_at(fam, x_new, lift)
        if not c.symmetries <= {s.name for s in syms}:
            return x_new, _tangent(jac_new, phi)
    return None


STARTS = {"walk": 0.7, "trot": 1.5, "pace": 1.5, "bound": 3.0, "pronk": 1.5}
"""Where each gait's branch starts in ω (the paper's values)."""


def continuation(
    model: Params | str = "horse",
    *,
    param: str = "omega",
    param_range: tuple[float, float] | None = None,
    gaits: tuple[str, ...] = ("walk", "trot", "pace", "bound", "pronk"),
    start: float | None = None,
    omega: float = 1.5,
    step: float = 0.1,
    max_points: int = 400,
    method: str = "rk4",
    steps: int = DEFAULT_STEPS,
    threads: int = 2,
    switch: bool = True,
    lo: float | None = None,
    hi: float | None = None,
    **overrides: Any,
) -> Continuation:
    """Follow the branch of each gait in ``gaits`` both ways, within ``param_range``.

    ``param_range = (lo, hi)`` bounds ``param`` (default (0.3, 5.0));
    ``lo=``/``hi=`` are its deprecated spelling.

    In ω, each gait's orbit is found at its :data:`STARTS` value (or
    ``start``); in another parameter, at the model's value (or ``start``) with
    ω = ``omega``; a start outside ``param_range`` is moved to its nearer end,
    so that every branch reported lies inside the range (a branch that
    reaches an end stops on it). A gait with no orbit there is skipped, and
    one found to be another gait is followed once. With ``switch``, the branch that crosses
    each of these at a branch point is followed too (one level: from the
    gaits' own branches), once even where it joins two of them. Branches run
    on ``threads`` threads (the engine releases the GIL), each the same
    whatever the count.
    """
    if param not in PARAMS:
        raise refuse("param", param, ", ".join(map(repr, PARAMS)))
    lo, hi = span(
        "param_range",
        renamed_span("param_range", param_range, {"lo": lo, "hi": hi}, (0.3, 5.0), "continuation"),
        low=0.0,
        high=1e3,
    )
    step = real("step", step, low=0.0, low_open=True, high=10.0)
    max_points = count("max_points", max_points, low=2, high=100_000)
    steps = count("steps", steps, low=8, high=MAX_STEPS)
    threads = count("threads", threads, low=1, high=64)
    if not isinstance(switch, bool):
        raise refuse("switch", switch, "True or False")
    if start is not None:
        start = real("start", start, low=lo, high=hi)
    for g in gaits:
        if g not in GUESSES:
            raise refuse("gaits", g, ", ".join(map(repr, GUESSES)))
    base = as_params(model, dict(overrides))

    def start_of(g: str) -> float:
        if start is not None:
            return float(start)
        v = STARTS.get(g, 1.5) if param == "omega" else float(getattr(base, param))
        # Inside the range asked for: a branch is found, and reported, there only.
        return min(max(v, lo), hi)

    def found(g: str) -> Orbit | None:
        v = start_of(g)
        p = base if param == "omega" else base.replace(**{param: v})
        try:
            o = orbit(
                p,
                v if param == "omega" else omega,
                gait=g,
                method=method,
                steps=int(steps),
                throw=True,
            )
        except ConvergenceError:
            return None
        return o if o.gait == g else None

    def follow(task: tuple[Orbit, float]) -> _Followed:
        o, direction = task
        fam = _Family(o.params, o.omega, param, method, int(steps))
        lift = np.r_[2 * np.pi * np.asarray(o.winding), np.zeros(6)]
        value = o.omega if param == "omega" else float(getattr(o.params, param))
        x = np.r_[o.state[1:], o.period, value]
        _, jac = fam.residual(x, lift)
        assert jac is not None
        t = _tangent(jac, None)
        if t[10] * direction < 0:
            t = -t
        return fam, lift, _follow(fam, x, t, lift, lo, hi, step, max_points)

    def branch_off(task: tuple[_Family, np.ndarray, _Crossing, _Known]) -> Any:
        fam, lift, c, known = task
        first = _switch(fam, c, lift, step)
        if first is None:
            return None
        return _follow(fam, *first, lift, lo, hi, step, max_points, known)

    with stoppable_pool(threads) as pool:
        starts = list(pool.map(found, gaits))
        todo = [(g, o) for g, o in zip(gaits, starts, strict=True) if o is not None]
        # Each branch's two directions are tasks of their own.
        done = list(pool.map(follow, [(o, d) for _, o in todo for d in (+1.0, -1.0)]))
        primaries = [
            done[2 * k + 1][2].points[::-1] + done[2 * k][2].points[1:] for k in range(len(todo))
        ]
        # Then the branches that cross them at their branch points.
        points_of: list[tuple[int, _Family, np.ndarray, _Crossing]] = [
            (k // 2, fam, lift, c)
            for k, (fam, lift, path) in enumerate(done)
            for c in path.crossings
            if c.kind == "branch-point"
        ]
        bps = tuple(
            (c.value, c.period, c.load, todo[k][0], j, k)
            for j, (k, _, _, c) in enumerate(points_of)
        )
        paths = tuple(
            (g, k, _invariants(pts))
            for k, ((g, _), pts) in enumerate(zip(todo, primaries, strict=True))
        )
        tasks = [
            (fam, lift, c, _Known(tuple(b for b in bps if b[4] != j), paths))
            for j, (_, fam, lift, c) in enumerate(points_of)
        ]
        switched = list(pool.map(branch_off, tasks)) if switch else [None] * len(tasks)
    branches: list[Branch] = []
    bifurcations: list[Bifurcation] = []

    def add(b: Branch, bifs: list[Bifurcation]) -> None:
        for x in bifs:
            x.branch = len(branches)
        ends = [x for x in bifs if x.type == "end"]
        b.status = worst(x.status for x in ends)
        b.message = "; ".join(f"{x.param} = {x.value:.5g}: {x.reason}" for x in ends)
        branches.append(b)
        bifurcations.extend(bifs)

    for k, (g, _) in enumerate(todo):
        both = done[2 * k][2].bifurcations + done[2 * k + 1][2].bifurcations
        add(Branch(g, param, primaries[k]), both)
    # A branch that runs between two branch points is found from both: kept once.
    ends = [got.meets if got else None for got in switched]
    into: dict[int, int] = {}  # branch point key -> the switched branch off it
    for j, (got, (k, _, _, c)) in enumerate(zip(switched, points_of, strict=True)):
        if got is None:
            if switch:  # (not asked for: nothing to say)
                c.bifurcation(param).switch = "no branch found off it"
            continue
        meets = ends[j]
        if meets is not None and meets < j and ends[meets] == j and meets in into:
            c.bifurcation(param).switches_to = into[j] = into[meets]
            continue
        pts, bifs = got.points, got.bifurcations
        c.bifurcation(param).switches_to = into[j] = len(branches)
        label = Counter(p.gait for p in pts).most_common(1)[0][0]
        add(Branch(label, param, pts, parent=k, switched_at=c.value), bifs)
    _pitchforks(bifurcations)
    return Continuation(param, branches, bifurcations, method, int(steps))


PITCHFORK_TOL = 1e-6
"""A fold is at a branch point when their parameter, period and load agree to this (relative)."""


def _pitchforks(bifurcations: list[Bifurcation]) -> None:
    """Call a fold that lies at another branch's branch point a pitchfork, joining that branch.

    Both are located to :data:`LOCATE_TOL`, so the same point agrees to
    about that; two distinct bifurcations of the model are far further apart.
    """
    points = [b for b in bifurcations if b.type == "branch-point" and b.period is not None]
    for f in bifurcations:
        if f.type != "fold" or f.period is None:
            continue
        for bp in points:
            if bp.branch == f.branch:
                continue
            if f.load is None or bp.load is None:
                continue
            a = np.array([f.value, f.period, f.load])
            b = np.array([bp.value, bp.period, bp.load])
            if np.all(np.abs(a - b) <= PITCHFORK_TOL * np.maximum(np.abs(b), 1.0)):
                f.type, f.joins = "pitchfork", bp.branch
                break
