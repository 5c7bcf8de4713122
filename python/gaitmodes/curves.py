r"""Two-parameter continuation: where the gaits' branches lose stability, in a plane of parameters.

A stability change found by :func:`gaitmodes.branches.continuation` in
ω (a branch point, a torus or a period doubling) is a zero of the test
function :math:`g = |\lambda_c| - 1`, :math:`\lambda_c` the critical
Floquet multiplier (followed by continuity from point to point). In the
plane of ω and a second parameter the zeros of :math:`g` form curves, and
each is followed by pseudo-arclength continuation in that plane: a step
along the tangent :math:`(-g_y, g_x)` (its gradient by central differences),
then Newton along the gradient back onto :math:`g = 0`. Each evaluation of
:math:`g` is the orbit at that point, by Newton shooting from the last one
(the engine's variational flow).

The second parameter is any model parameter, or ``delta_gamma``: the roll
damping minus the twist damping, :math:`\gamma_P - \gamma_T`, at their
fixed sum. The horse (+0.2) and the camel (−0.2) lie on that line, so the
plane holds both presets and shows where the trot gives way to the pace.

Folds of the branches in ω (the parameter turning back) are not followed:
there the orbit at fixed parameters is not a function of them, and the
Newton solve at a fixed point of the plane fails on one side.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .branches import DEFAULT_STEPS, PARAMS, STARTS, STOP, continuation, stoppable_pool
from .checks import count, real, refuse, renamed_span, span
from .model import ConfigError, Params, as_params
from .orbits import GUESSES, ConvergenceError, Flow, orbit
from .outcome import Outcome, worst

__all__ = ["PLANE_PARAMS", "Curve", "Curves", "bifurcation_curves"]

PLANE_PARAMS = ("delta_gamma", *[p for p in PARAMS if p != "omega"])
"""The second parameters a plane can have (``delta_gamma``: γ_P − γ_T at their sum)."""
TRACKED = ("branch-point", "torus", "period-doubling")
"""The stability changes a curve follows."""


def params_at(base: Params, name: str, value: float) -> Params:
    """``base`` with the plane's second parameter ``name`` set to ``value``."""
    d = base.model_dump()
    if name == "delta_gamma":
        s = base.gamma_P + base.gamma_T
        d.update(gamma_P=(s + value) / 2, gamma_T=(s - value) / 2)
    else:
        d[name] = value
    return Params(**d)


def value_of(base: Params, name: str) -> float:
    """The plane's second parameter of ``base``."""
    if name == "delta_gamma":
        return float(base.gamma_P - base.gamma_T)
    return float(getattr(base, name))


@dataclass
class Curve(Outcome):
    """One curve of stability changes in the plane (ω, second parameter).

    Each of its two directions ends with an outcome (:attr:`end_statuses`,
    from :data:`gaitmodes.outcome.STATUSES`) and a reason (:attr:`ends`);
    ``status`` is the worse of the two, ``message`` both reasons.
    """

    gait: str
    """The branch on which the multiplier crosses."""
    kind: str
    """The kind of crossing where the curve was started (:data:`TRACKED`)."""
    omega: list[float] = field(default_factory=list)
    second: list[float] = field(default_factory=list)
    period: list[float] = field(default_factory=list)
    ends: list[str] = field(default_factory=list)
    """Why the curve stops, one reason for each of its two directions."""
    end_statuses: list[str] = field(default_factory=list)
    """The outcome of each direction (``ok``, ``out-of-range`` at the box's
    edge, ``no-convergence``, ``budget``)."""
    param: str = "second"
    """The plane's second parameter (the key of :attr:`second` in the JSON)."""

    @property
    def status(self) -> str:
        """The worse of its two ends' outcomes."""
        return worst(self.end_statuses)

    @property
    def message(self) -> str:
        """Why each direction stopped."""
        return "; ".join(self.ends)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "gait": self.gait,
            "type": self.kind,
            **self.outcome(),
            "omega": self.omega,
            self.param: self.second,
            "period": self.period,
            "ends": self.ends,
            "end_statuses": self.end_statuses,
        }


@dataclass
class Curves(Outcome):
    """The curves of one preset's stability changes in a plane (``status``: the worst curve's)."""

    param: str
    base: float
    curves: list[Curve]

    @property
    def status(self) -> str:
        """The worst outcome of its curves."""
        return worst(c.status for c in self.curves)

    @property
    def message(self) -> str:
        """How many curves, and the first that failed."""
        head = f"{len(self.curves)} curves in (omega, {self.param})"
        bad = [c for c in self.curves if not c.success]
        return f"{head}; the {bad[0].gait} {bad[0].kind}: {bad[0].message}" if bad else head

    def to_xarray(self) -> Any:
        """Every point of every curve (``point``) and each curve's gait, type, outcome (``curve``).

        The variable ``curve`` of a point is the index of its curve.
        """
        import xarray as xr

        idx = [k for k, c in enumerate(self.curves) for _ in c.omega]

        def cat(name: str) -> np.ndarray:
            return np.array([x for c in self.curves for x in getattr(c, name)], dtype=float)

        return xr.Dataset(
            {
                "curve": (("point",), np.array(idx, dtype=np.int32)),
                "omega": (("point",), cat("omega")),
                self.param: (("point",), cat("second")),
                "period": (("point",), cat("period")),
                "gait": (("curve",), np.array([c.gait for c in self.curves], dtype=str)),
                "type": (("curve",), np.array([c.kind for c in self.curves], dtype=str)),
                "status": (("curve",), np.array([c.status for c in self.curves], dtype=str)),
            },
            attrs={"param": self.param, "base": self.base, "status": self.status},
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the second parameter's name, the preset's value and each curve."""
        return {
            **self.outcome(),
            "param": self.param,
            "base": self.base,
            "curves": [c.to_dict() for c in self.curves],
        }


class _Plane:
    """The orbit and its critical multiplier at any point of the plane."""

    def __init__(self, base: Params, name: str, method: str, steps: int, winding: np.ndarray):
        self.base, self.name, self.method, self.steps = base, name, method, steps
        self.lift = np.r_[2 * np.pi * winding, np.zeros(6)]

    def solve(self, omega: float, second: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The orbit ``(y[1:], T)`` near ``x`` here, and its multipliers (the trivial one first)."""
        if not (math.isfinite(omega) and omega > 0):
            raise ConvergenceError(f"omega = {omega}: outside the model")
        try:
            p = params_at(self.base, self.name, second)
        except (ConfigError, ValueError) as exc:
            raise ConvergenceError(str(exc)) from None
        m = Flow(p, omega, self.method, self.steps)
        x = x.copy()
        for _ in range(12):
            y = np.r_[0.0, x[:9]]
            f = m.flow(y, x[9])
            r = f["end"] - y - self.lift
            if np.abs(r).max() < 1e-10:
                mult = np.linalg.eigvals(f["monodromy"])
                k = int(np.argmin(np.abs(mult - 1.0)))
                return x, np.r_[mult[k], np.delete(mult, k)]
            jac = np.column_stack([(f["monodromy"] - np.eye(10))[:, 1:], f["d_period"]])
            x = x + np.linalg.solve(jac, -r)
            if not (np.all(np.isfinite(x)) and 1e-3 < x[9] < 1e6):
                break
        raise ConvergenceError("no orbit here")

    def g(self, z: np.ndarray, x: np.ndarray, crit: complex) -> tuple[float, np.ndarray, complex]:
        """The test function ``|λ_c| − 1`` at ``z = (ω, second)``, the orbit, and ``λ_c``."""
        x, mult = self.solve(float(z[0]), float(z[1]), x)
        rest = mult[1:]
        lam = complex(rest[np.argmin(np.abs(rest - crit))])
        return abs(lam) - 1.0, x, lam


def _correct(
    plane: _Plane, z: np.ndarray, x: np.ndarray, crit: complex, grad: np.ndarray
) -> tuple[np.ndarray, np.ndarray, complex] | None:
    """Newton from ``z`` along the gradient onto ``g = 0``: the point, its orbit and ``λ_c``."""
    for _ in range(8):
        try:
            gv, x, crit = plane.g(z, x, crit)
        except ConvergenceError:
            return None
        if abs(gv) < 1e-8:
            return z, x, crit
        z = z - gv * grad / (grad @ grad)
    return None


def _trace(
    plane: _Plane,
    z0: np.ndarray,
    x0: np.ndarray,
    crit0: complex,
    box: tuple[float, float, float, float],
    step: float,
    max_points: int,
    direction: float,
) -> tuple[list[tuple[float, float, float]], str, str]:
    """Follow ``g = 0`` from ``z0`` one way: the points (ω, second, T), the outcome and why."""
    lo, hi, lo2, hi2 = box
    scale = np.array([hi - lo, hi2 - lo2])  # the plane in units of the box
    z, x, crit = z0.copy(), x0.copy(), crit0
    out: list[tuple[float, float, float]] = []
    prev_t: np.ndarray | None = None
    h = 1e-6 * scale
    h_step = step
    for _ in range(max_points):
        if STOP.is_set():
            raise KeyboardInterrupt
        try:
            grad = np.array(
                [
                    (plane.g(z + e, x, crit)[0] - plane.g(z - e, x, crit)[0]) / (2 * e[k])
                    for k, e in enumerate(np.diag(h))
                ]
            )
        except ConvergenceError:
            return out, "no-convergence", "no orbit near the curve"
        grad_s = grad * scale  # in box units
        t = np.array([-grad_s[1], grad_s[0]])
        if not np.any(t):
            return out, "no-convergence", "the test function is flat (a degenerate point)"
        t /= np.linalg.norm(t)
        if prev_t is None:
            t *= direction
        elif t @ prev_t < 0:
            t = -t
        prev_t = t
        out.append((float(z[0]), float(z[1]), float(x[9])))
        if not (lo <= z[0] <= hi and lo2 <= z[1] <= hi2):
            return out, "out-of-range", "leaves the plane's box"
        if len(out) > 5 and np.linalg.norm((z - np.array(out[0][:2])) / scale) < step / 2:
            return out, "ok", "closes on itself"
        # Predict along the curve, correct along the gradient; halve the
        # step where that fails, and grow it back after a success.
        while True:
            got = _correct(plane, z + h_step * t * scale, x, crit, grad)
            if got is not None:
                break
            if h_step / 2 < step / 16:
                return out, "no-convergence", "Newton fails on the curve at the smallest step"
            h_step /= 2
        z, x, crit = got
        h_step = min(step, 1.5 * h_step)
    return out, "budget", f"the point budget ({max_points}) is spent"


def bifurcation_curves(
    model: Params | str = "horse",
    *,
    param: str = "delta_gamma",
    omega_range: tuple[float, float] | None = None,
    param_range: tuple[float, float] | None = None,
    gaits: tuple[str, ...] = ("walk", "trot", "pace", "bound", "pronk"),
    step: float = 0.02,
    max_points: int = 200,
    scan: int = 9,
    method: str = "rk4",
    steps: int = DEFAULT_STEPS,
    threads: int = 2,
    lo: float | None = None,
    hi: float | None = None,
    lo2: float | None = None,
    hi2: float | None = None,
    **overrides: Any,
) -> Curves:
    """The curves in the plane (ω, ``param``) where the gaits' branches change stability.

    Started from the stability changes of a continuation in ω at the
    model's own ``param``, and from the changes along ``param`` at each
    gait's :data:`~gaitmodes.branches.STARTS` ω (``scan`` values from
    ``lo2`` to ``hi2``), each then followed both ways within the box
    ``omega_range × param_range`` (default (0.5, 4.5) × (−0.4, 0.4); the
    second must hold the model's own ``param``) in steps of ``step`` (a
    fraction of the box). ``**overrides`` change the model's parameters, as
    everywhere. ``lo``/``hi`` and ``lo2``/``hi2`` are the ranges' deprecated
    spelling.
    """
    if param not in PLANE_PARAMS:
        raise refuse("param", param, ", ".join(map(repr, PLANE_PARAMS)))
    where = "bifurcation_curves"
    lo, hi = span(
        "omega_range",
        renamed_span("omega_range", omega_range, {"lo": lo, "hi": hi}, (0.5, 4.5), where),
        low=1e-9,
        high=1e3,
    )
    lo2, hi2 = span(
        "param_range",
        renamed_span("param_range", param_range, {"lo2": lo2, "hi2": hi2}, (-0.4, 0.4), where),
        low=-1e3,
        high=1e3,
    )
    step = real("step", step, low=0.0, low_open=True, high=0.5)
    max_points = count("max_points", max_points, low=2, high=100_000)
    scan = count("scan", scan, low=2, high=1000)
    threads = count("threads", threads, low=1, high=64)
    for g in gaits:
        if g not in GUESSES:
            raise refuse("gaits", g, ", ".join(map(repr, GUESSES)))
    base = as_params(model, dict(overrides))
    v0 = value_of(base, param)
    if not lo2 <= v0 <= hi2:
        raise refuse(
            "param_range", (lo2, hi2), f"a range that holds the model's own {param} = {v0:g}"
        )
    cont = continuation(
        base,
        param_range=(lo, hi),
        gaits=gaits,
        method=method,
        steps=steps,
        threads=threads,
        switch=False,
    )
    starts: list[tuple[str, str, np.ndarray, np.ndarray, complex, np.ndarray]] = []
    for k, b in enumerate(cont.branches):
        for bif in cont.bifurcations:
            if bif.branch != k or bif.type not in TRACKED:
                continue
            near = min(b.points, key=lambda p: abs(p.value - bif.value))
            if not lo <= near.value <= hi:
                continue
            winding = np.ones(4)
            starts.append(
                (
                    b.gait,
                    bif.type,
                    np.array([near.value, v0]),
                    np.r_[near.state[1:], near.period],
                    near.floquet.critical,
                    winding,
                )
            )
    # Changes along the second parameter, at each gait's own ω.
    grid = np.linspace(lo2, hi2, scan)
    for g in gaits:
        w = STARTS.get(g, 1.5)
        try:
            o = orbit(base, w, gait=g, method=method, steps=steps, throw=True)
        except ConvergenceError:
            continue
        if o.gait != g:
            continue
        plane = _Plane(base, param, method, steps, np.asarray(o.winding, dtype=float))
        x = np.r_[o.state[1:], o.period]
        values = []
        # Outward from the model's own value, each solve from the last.
        for side in (grid[grid >= v0], grid[grid < v0][::-1]):
            xs, crit = x, o.floquet.leading
            for v in side:
                try:
                    xs, mult = plane.solve(w, float(v), xs)
                except ConvergenceError:
                    break
                rest = mult[1:]
                crit = complex(rest[np.argmax(np.abs(rest))])
                values.append((float(v), abs(crit) - 1.0, xs, crit))
        values.sort(key=lambda r: r[0])
        for (va, ga, xa, ca), (vb, gb, _, _) in itertools.pairwise(values):
            if ga * gb < 0:
                # Bisect the change along the second parameter.
                left, right, xm, cm = va, vb, xa, ca
                for _ in range(40):
                    mid = (left + right) / 2
                    try:
                        gv, xm, cm = plane.g(np.array([w, mid]), xm, cm)
                    except ConvergenceError:
                        break
                    if (gv < 0) == (ga < 0):
                        left = mid
                    else:
                        right = mid
                z0 = np.array([w, (left + right) / 2])
                starts.append((g, "exchange", z0, xm, cm, np.ones(4)))

    box = (lo, hi, lo2, hi2)

    def follow(s: tuple[str, str, np.ndarray, np.ndarray, complex, np.ndarray]) -> Curve:
        gait, kind, z0, x0, crit, winding = s
        plane = _Plane(base, param, method, steps, winding)
        c = Curve(gait, kind, param=param)
        halves = []
        for d in (1.0, -1.0):
            pts, status, why = _trace(plane, z0, x0, crit, box, step, max_points, d)
            halves.append(pts)
            c.ends.append(why)
            c.end_statuses.append(status)
        joined = halves[1][::-1] + halves[0][1:]
        c.omega = [p[0] for p in joined]
        c.second = [p[1] for p in joined]
        c.period = [p[2] for p in joined]
        return c

    with stoppable_pool(threads) as pool:
        curves = list(pool.map(follow, starts))
    return Curves(param, v0, curves)
