r"""Periodic orbits of the deterministic model and their Floquet stability.

A gait is a periodic orbit on which each phase winds by :math:`2\pi k_i` per
stride (:math:`k = (1, 1, 1, 1)` for every gait of the paper). :func:`orbit`
finds one by Newton shooting on the Poincaré section
:math:`\theta_{LF} \equiv 0 \pmod{2\pi}`: the unknowns are the other nine
state variables and the period :math:`T`, the equations
:math:`y(T) = y(0) + 2\pi k` (phases lifted, so that winding is part of the
equations, not a wrap-around). The flow and its variational equations are
integrated in the Rust engine (``orbit_flow``: the analytic Jacobian of the
drift, ``steps`` equal steps of the method over one period); the Jacobian
of the discrete map is exact, so Newton converges quadratically.

The Floquet multipliers are the eigenvalues of the monodromy matrix. One of
them is 1 (a shift along the orbit); it is identified, and its distance
from 1 is reported as computed, never deflated first: a check of the
integration (below 1e-8 with rk4 at the default steps; for euler and heun
it shrinks at the method's order as ``steps`` grows). The orbit is stable
when every other multiplier lies inside the unit circle.

Symmetry: the body's coupling is unchanged by the left↔right, fore↔hind and
diagonal swaps of legs (each flips the sign of some modes). An orbit has a
spatio-temporal symmetry :math:`(\sigma, s)` when
:math:`\theta_{\sigma(i)}(t + sT) \equiv \theta_i(t)` and
:math:`\mu_X(t + sT) = \pm\mu_X(t)`, with :math:`s \in \{0, \tfrac12\}`;
e.g. the trot has the left↔right and fore↔hind swaps with half a period and
the diagonal swap with none. Each multiplier is sorted by whether its
eigenvector keeps the symmetry or breaks it: for a half-period symmetry,
:math:`M = G^2` with :math:`G = S\,\Phi(T/2)`, and an eigenvalue
:math:`\gamma` of :math:`G` gives the multiplier :math:`\gamma^2`, kept when
:math:`\operatorname{Re}\gamma > 0`; for a symmetry without shift, :math:`M`
commutes with :math:`S` and the multipliers of its even and odd subspaces
are kept and broken. A symmetry-breaking bifurcation is then told apart
from a fold.

The leg load of the orbit is the time mean over one period of
:math:`\sum_i |r_i|^2/2`, :math:`r_i = (-\cos\theta_i, N_i - \sin\theta_i)`
(``load``), and its integral over the stride (``load_per_stride``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _engine
from .checks import count, real, refuse
from .errors import ConvergenceError, IntegrationError, warn_deprecated
from .gait import classify
from .model import LEGS, MODES, Params, as_params
from .outcome import Outcome

__all__ = [
    "GUESSES",
    "MAX_SEGMENTS",
    "SWAPS",
    "ConvergenceError",
    "Multipliers",
    "Orbit",
    "orbit",
    "product_eigvals",
]

ORBIT_METHODS = ("rk4", "heun", "euler")
"""The methods an orbit is computed with (deterministic), the default first."""
MAX_STEPS = 100_000
"""The most steps per period: one flow with its variations then takes about 0.2 s
(an engine call is not interrupted inside; Ctrl-C stops between calls)."""
MAX_SECTION_TIME = 2000.0
"""How long the search for the section waits for the front left leg to come round."""
LAG_TOL = 1e-3
"""The classifier's phase tolerance for an orbit (``tol`` of :func:`~gaitmodes.gait.classify`).

An orbit is exact: a lag its symmetry fixes is 0 or ½ to the precision of
the interpolated crossings (with an even number of steps, to rounding), so
a pair within 1e-3 of in phase or alternating is, and a larger offset is a
real asymmetry. With the simulations' tolerance (0.1) an orbit on an
asymmetric branch near a trot, e.g. lags (0, 0.526, 0.553, 0.094), was
labelled ``trot``; with this one its label follows from its symmetry."""
LAG_SNAP = 1e-5
"""Lags within this of 1 are reported as 0 (the precision of the interpolated crossings)."""
MAX_SEGMENTS = 64
"""The most segments of multiple shooting (its Newton system has 10 rows a segment)."""
DEFAULT_STEPS = 1000
"""Steps per period of the orbit solver (rk4: trivial multiplier within 1e-8)."""

GUESSES: dict[str, tuple[float, float, float, float]] = {
    "walk": (0.0, 0.5, 0.75, 0.25),
    "trot": (0.0, 0.5, 0.5, 0.0),
    "pace": (0.0, 0.5, 0.0, 0.5),
    "bound": (0.0, 0.0, 0.5, 0.5),
    "pronk": (0.0, 0.0, 0.0, 0.0),
    "half-bound": (0.0, 0.0, 0.4, 0.6),
    "transverse-gallop": (0.0, 0.1, 0.5, 0.6),
    "rotary-gallop": (0.0, 0.1, 0.6, 0.5),
}
"""Symmetric starting guesses: each leg's touchdown lag behind LF (a fraction of the stride)."""

SWAPS: dict[str, tuple[int, int, int, int]] = {
    "left-right": (1, 0, 3, 2),
    "fore-hind": (2, 3, 0, 1),
    "diagonal": (3, 2, 1, 0),
}
"""The leg swaps of the body (leg ``i`` goes to ``SWAPS[name][i]``), in leg order LF, RF, LH, RH."""


@dataclass(frozen=True)
class Symmetry:
    """A spatio-temporal symmetry of an orbit and the multipliers it sorts."""

    swap: str
    """The leg swap (a key of :data:`SWAPS`)."""
    shift: float
    """The time shift as a fraction of the period (0 or 0.5)."""
    keeps: list[complex]
    """Multipliers whose eigenvectors keep the symmetry."""
    breaks: list[complex]
    """Multipliers whose eigenvectors break it."""

    @property
    def name(self) -> str:
        """E.g. ``"left-right, half period"``."""
        return f"{self.swap}, {'half period' if self.shift else 'no shift'}"


@dataclass(frozen=True)
class Multipliers:
    """An orbit's Floquet multipliers: sorted once, the trivial one named.

    The one value an :class:`Orbit` and every point of a continuation's
    branch carry (``.floquet``).
    """

    values: np.ndarray
    """Every multiplier, the trivial one included, by decreasing modulus."""
    trivial_index: int
    """Index into ``values`` of the trivial one (nearest 1: a shift along the orbit)."""

    @classmethod
    def of(cls, raw: Any) -> Multipliers:
        """The multipliers ``raw`` (any order) sorted by decreasing modulus, ties kept in order."""
        mult = np.asarray(raw, dtype=complex)
        mult = mult[np.argsort(-np.abs(mult), kind="stable")]
        return cls(mult, int(np.argmin(np.abs(mult - 1.0))))

    @property
    def trivial(self) -> complex:
        """The trivial multiplier (nearest 1)."""
        return complex(self.values[self.trivial_index])

    @property
    def trivial_error(self) -> float:
        """``|λ_trivial − 1|``, as computed: a check of the integration."""
        return abs(self.trivial - 1.0)

    @property
    def nontrivial(self) -> np.ndarray:
        """The multipliers without the trivial one (by decreasing modulus)."""
        return np.delete(self.values, self.trivial_index)

    @property
    def leading(self) -> complex:
        """The non-trivial multiplier of largest modulus."""
        rest = self.nontrivial
        return complex(rest[np.argmax(np.abs(rest))])

    @property
    def critical(self) -> complex:
        """The non-trivial multiplier nearest the unit circle."""
        rest = self.nontrivial
        return complex(rest[np.argmin(np.abs(np.abs(rest) - 1.0))])

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return bool(abs(self.leading) < 1.0)

    @property
    def unstable_count(self) -> int:
        """How many non-trivial multipliers lie outside the unit circle."""
        return int(np.sum(np.abs(self.nontrivial) > 1.0))

    @property
    def crossing(self) -> str:
        """Where the critical multiplier meets the circle.

        ``torus`` (a complex pair), ``period-doubling`` (−1) or ``+1`` (a
        fold or a branch point, told apart by the orbit's symmetries).
        """
        z = self.critical
        if abs(z.imag) > 1e-6:
            return "torus"
        return "period-doubling" if z.real < 0 else "+1"


@dataclass(frozen=True)
class Orbit(Outcome):
    """A periodic orbit with its stability, symmetry, gait and load.

    ``status`` is ``ok`` for an orbit found (stable or not), and
    ``no-convergence`` (or ``non-finite``, when the settling run from a
    random start blew up) when there is none: then ``message`` says why,
    ``state`` is where Newton's iteration started, the measures are NaN, and
    reading the multipliers raises :class:`ConvergenceError` with the
    message.
    """

    params: Params
    omega: float
    method: str
    steps: int
    segments: int
    """How many segments the period was shot in (1: single shooting)."""
    state: np.ndarray
    """The state on the section (θ_LF = 0), phases in [0, 2π)."""
    period: float
    winding: tuple[int, ...]
    multipliers: np.ndarray
    """Every Floquet multiplier, the trivial one included, by decreasing modulus."""
    trivial_index: int
    """Index into ``multipliers`` of the trivial one (nearest 1)."""
    newton_iterations: int
    residual: float
    """The largest equation residual at the end of Newton's iteration."""
    gait: str
    sequence: str | None
    phase_lag: tuple[float, ...]
    duty_factor: tuple[float, ...]
    mode_amplitude: tuple[float, ...]
    """Half the peak-to-peak range of each body mode over the period (as
    :attr:`Simulation.mode_amplitude <gaitmodes.Simulation.mode_amplitude>`)."""
    load: float
    load_per_stride: float
    symmetries: list[Symmetry] = field(default_factory=list)
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 10)), repr=False)
    """The states at ``steps + 1`` equally spaced times over one period (lifted)."""
    status: str = "ok"
    """An outcome of :data:`gaitmodes.outcome.STATUSES`."""
    message: str = "converged"
    """One line: how Newton's iteration ended."""

    @property
    def amplitude(self) -> tuple[float, ...]:
        """Deprecated: ``mode_amplitude`` (the name a Simulation uses for the same measure)."""
        warn_deprecated("Orbit.amplitude", "Orbit.mode_amplitude")
        return self.mode_amplitude

    @property
    def floquet(self) -> Multipliers:
        """The multipliers as the one value orbits and branch points share.

        Raises :class:`ConvergenceError` (with :attr:`message`) on an orbit
        that was not found.
        """
        if not self.success:
            raise ConvergenceError(self.message)
        return Multipliers(self.multipliers, self.trivial_index)

    @property
    def trivial_multiplier(self) -> complex:
        """Deprecated: ``floquet.trivial``."""
        warn_deprecated("Orbit.trivial_multiplier", "Orbit.floquet.trivial")
        return self.floquet.trivial

    @property
    def trivial_multiplier_error(self) -> float:
        """``|λ_trivial − 1|``, as computed: a check of the integration."""
        return self.floquet.trivial_error

    @property
    def nontrivial(self) -> np.ndarray:
        """Deprecated: ``floquet.nontrivial``."""
        warn_deprecated("Orbit.nontrivial", "Orbit.floquet.nontrivial")
        return self.floquet.nontrivial

    @property
    def leading_multiplier(self) -> complex:
        """Deprecated: ``floquet.leading`` (the name a continuation's points use too)."""
        warn_deprecated("Orbit.leading_multiplier", "Orbit.floquet.leading")
        return self.floquet.leading

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return self.floquet.stable

    @property
    def decay_rate(self) -> float:
        """The slowest decay rate ``−ln|λ_leading| / T`` (negative: growth)."""
        return -math.log(abs(self.floquet.leading)) / self.period

    @property
    def times(self) -> np.ndarray:
        """The times of :attr:`samples`."""
        return np.linspace(0.0, self.period, self.steps + 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the fields of ``gaitmodes orbit --json`` (none found: the outcome)."""

        def pair(z: complex) -> list[float]:
            return [float(z.real), float(z.imag)]

        head = {"status": self.status, "success": self.success, "message": self.message}
        setting = {
            "omega": self.omega,
            "method": self.method,
            "steps": self.steps,
            "segments": self.segments,
            "params": self.params.as_dict(),
            "legs": list(LEGS),
        }
        if not self.success:
            return {**head, "gait": self.gait, "state": self.state.tolist(), **setting}
        return {
            **head,
            "gait": self.gait,
            "sequence": self.sequence,
            "period": self.period,
            "winding": list(self.winding),
            "multipliers": [pair(z) for z in self.multipliers],
            "leading_multiplier": pair(self.floquet.leading),
            "leading_modulus": abs(self.floquet.leading),
            "trivial_multiplier_error": self.trivial_multiplier_error,
            "stable": self.stable,
            "decay_rate": self.decay_rate,
            "symmetry": [
                {
                    "swap": s.swap,
                    "shift": s.shift,
                    "keeps": [pair(z) for z in s.keeps],
                    "breaks": [pair(z) for z in s.breaks],
                }
                for s in self.symmetries
            ],
            "phase_lag": list(self.phase_lag),
            "duty_factor": list(self.duty_factor),
            "mode_amplitude": dict(zip(MODES, self.mode_amplitude, strict=True)),
            "load": self.load,
            "load_per_stride": self.load_per_stride,
            "state": self.state.tolist(),
            "newton_iterations": self.newton_iterations,
            "residual": self.residual,
            **setting,
        }

    def to_xarray(self) -> Any:
        """The orbit over one period and its multipliers as an xarray Dataset."""
        import xarray as xr

        if not self.success:
            raise ConvergenceError(self.message)
        s = self.samples
        return xr.Dataset(
            {
                "theta": (("time", "leg"), s[:, :4], {"units": "rad", "long_name": "lifted phase"}),
                "mu": (("time", "mode"), s[:, 4:7], {"long_name": "body mode"}),
                "dmu": (("time", "mode"), s[:, 7:10], {"long_name": "body mode velocity"}),
                "multiplier": (
                    ("k",),
                    self.multipliers,
                    {"long_name": "Floquet multiplier (by decreasing modulus)"},
                ),
            },
            coords={"time": self.times, "leg": list(LEGS), "mode": list(MODES)},
            attrs={
                "status": self.status,
                "gait": self.gait,
                "period": self.period,
                "stable": int(self.stable),
                "trivial_multiplier_error": self.trivial_multiplier_error,
                "omega": self.omega,
                "method": self.method,
                "steps": self.steps,
                "segments": self.segments,
                "load": self.load,
            },
        )


class _Model:
    """One parameter set at one ω, as the engine's orbit functions take it."""

    def __init__(self, p: Params, omega: float, method: str, steps: int) -> None:
        self.p, self.omega, self.method, self.steps = p, omega, method, steps
        self.table = p.row().reshape(1, -1)
        self.coupling = np.asarray(p.coupling, dtype=float).reshape(1, 4, 3)

    def flow(
        self,
        y: np.ndarray,
        period: float,
        steps: int | None = None,
        sample: bool = False,
        variations: bool = True,
    ) -> dict[str, np.ndarray]:
        """The flow over ``period``; without ``variations`` only ``end`` (and ``samples``)."""
        return _no_orbit_if_nonfinite(
            _engine.orbit_flow,
            self.table,
            self.coupling,
            self.omega,
            np.ascontiguousarray(y, dtype=float),
            float(period),
            self.steps if steps is None else steps,
            method=self.method,
            variations=variations,
            sample=sample,
        )

    def section(self, y: np.ndarray, max_time: float) -> tuple[np.ndarray, float] | None:
        return _no_orbit_if_nonfinite(
            _engine.orbit_section,
            self.table,
            self.coupling,
            self.omega,
            np.ascontiguousarray(y, dtype=float),
            0.01,
            max_time,
            method="rk4",
        )


def _no_orbit_if_nonfinite(call: Any, *args: Any, **kwargs: Any) -> Any:
    """An engine orbit call, its non-finite state (ArithmeticError) a ConvergenceError."""
    try:
        return call(*args, **kwargs)
    except ArithmeticError as exc:
        raise ConvergenceError(f"no periodic orbit: {exc}") from None


def _swap_matrix(p: Params, perm: tuple[int, ...]) -> np.ndarray | None:
    """The linear action of a leg swap on the state, or None if the coupling lacks it."""
    n = np.asarray(p.coupling, dtype=float)
    signs = []
    for x in range(3):
        col, moved = n[:, x], n[list(perm), x]
        if np.array_equal(moved, col):
            signs.append(1.0)
        elif np.array_equal(moved, -col):
            signs.append(-1.0)
        else:
            return None
    s = np.zeros((10, 10))
    for i, j in enumerate(perm):
        s[j, i] = 1.0
    for x in range(3):
        s[4 + x, 4 + x] = s[7 + x, 7 + x] = signs[x]
    return s


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def _crossings(t: np.ndarray, theta: np.ndarray, level0: float) -> list[float]:
    """Times where ``theta`` crosses ``level0 + 2πj`` upwards (linear interpolation)."""
    j = np.floor((theta - level0) / (2 * np.pi))
    idx = np.flatnonzero(j[1:] > j[:-1])
    out = []
    for k in idx:
        level = level0 + 2 * np.pi * j[k + 1]
        a, b = theta[k], theta[k + 1]
        out.append(float(t[k] + (level - a) / (b - a) * (t[k + 1] - t[k])))
    return out


def _measures(
    p: Params, samples: np.ndarray, period: float, winding: np.ndarray
) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], float]:
    """Phase lags, duty factors, mode amplitudes and the mean load over one period."""
    t = np.linspace(0.0, period, len(samples))
    # Two periods of samples, so that every leg's first touchdown has its lift-off.
    again = samples[1:].copy()
    again[:, :4] += 2 * np.pi * winding
    two = np.concatenate([samples, again])
    tt = np.concatenate([t, t[1:] + period])
    lags, duty = [], []
    td0 = None
    for i in range(4):
        td = _crossings(tt, two[:, i], np.pi)
        lo = _crossings(tt, two[:, i], 2 * np.pi)
        if not td:
            return (math.nan,) * 4, (math.nan,) * 4, (math.nan,) * 3, math.nan
        first = td[0]
        if td0 is None:
            td0 = first
        lag = ((first - td0) / period) % 1.0
        # Crossing times are linear interpolations (to about 1e-6 of a
        # stride at the default steps): a lag that close to 1 is 0.
        lags.append(0.0 if lag > 1.0 - LAG_SNAP else float(lag))
        after = [x for x in lo if x > first]
        duty.append(float((after[0] - first) / period) if after else math.nan)
    mu = samples[:-1, 4:7]
    amp = tuple(float(x) for x in (mu.max(axis=0) - mu.min(axis=0)) / 2)
    theta = samples[:-1, :4]
    normal = -p.g + mu @ np.asarray(p.coupling, dtype=float).T
    r2 = np.cos(theta) ** 2 + (normal - np.sin(theta)) ** 2
    load = float((r2.sum(axis=1) / 2).mean())
    return tuple(lags), tuple(duty), amp, load


def product_eigvals(blocks: list[np.ndarray]) -> np.ndarray:
    r"""The eigenvalues of ``blocks[-1] @ … @ blocks[0]``, without forming the product.

    A product of many transition matrices is ill-conditioned: its small
    eigenvalues drown in the rounding of its large ones. With one block this
    is :func:`numpy.linalg.eigvals`. With :math:`m` blocks it is the
    eigenvalues :math:`\mu` of the cyclic block matrix :math:`C`
    (:math:`C_{j+1,j} = \Phi_j`, :math:`C_{0,m-1} = \Phi_{m-1}`): each
    eigenvalue :math:`\lambda` of the product is :math:`\mu^m` for
    :math:`m` of them (:math:`\mu` times the :math:`m`-th roots of unity).
    A backward-stable eigensolver on :math:`C` perturbs each block by its
    own rounding only, so a tiny :math:`\lambda` keeps its relative
    accuracy (the lifted formulation of the periodic eigenproblem). The
    :math:`nm` values of :math:`\mu^m` are grouped into :math:`n` sets of
    :math:`m`, largest first, each giving its mean.
    """
    m = len(blocks)
    if m == 1:
        out: np.ndarray = np.linalg.eigvals(blocks[0])
        return out
    n = blocks[0].shape[0]
    c = np.zeros((n * m, n * m), dtype=np.result_type(*blocks))
    for j, b in enumerate(blocks):
        k = (j + 1) % m
        c[k * n : (k + 1) * n, j * n : (j + 1) * n] = b
    lam = list(np.linalg.eigvals(c) ** m)
    groups = []
    while lam:
        lam.sort(key=lambda z: -abs(z))
        first = lam[0]
        near = sorted(range(len(lam)), key=lambda i: abs(lam[i] - first))[:m]
        groups.append(np.mean([lam[i] for i in near]))
        lam = [z for i, z in enumerate(lam) if i not in set(near)]
    return np.array(groups)


def _symmetries(
    m: _Model,
    y0: np.ndarray,
    samples: np.ndarray,
    period: float,
    mono: np.ndarray | list[np.ndarray],
) -> list[Symmetry]:
    """The swaps (with no shift or half a period) the orbit has, each sorting the multipliers.

    ``mono`` is the monodromy matrix, or the transition matrices of equal
    segments of the period (multiple shooting) whose product it is.
    """
    blocks = mono if isinstance(mono, list) else [mono]
    out = []
    steps = len(samples) - 1
    half = steps // 2
    body = samples[:-1]
    half_mono: list[list[np.ndarray]] = []  # Φ(T/2), computed once if a symmetry needs it
    for name, perm in SWAPS.items():
        s = _swap_matrix(m.p, perm)
        if s is None:
            continue
        for shift in (0.0, 0.5):
            if shift and steps % 2:
                continue
            k = half if shift else 0
            moved = np.roll(body, -k, axis=0)
            image = body @ s.T
            d_phase = np.abs(_wrap(moved[:, :4] - image[:, :4])).max()
            d_body = np.abs(moved[:, 4:] - image[:, 4:]).max()
            if max(d_phase, d_body) > 1e-6:
                continue
            if shift:
                if not half_mono:
                    seg = len(blocks)
                    half_mono.append(
                        blocks[: seg // 2]
                        if seg > 1 and seg % 2 == 0
                        else [m.flow(y0, period / 2, steps=half)["monodromy"]]
                    )
                # The half-period map followed by the swap: G = S·Φ(T/2).
                first = half_mono[0]
                gamma = product_eigvals([*first[:-1], s @ first[-1]])
                lam = gamma**2
                keeps = [complex(z) for z, g in zip(lam, gamma, strict=True) if g.real >= 0]
                breaks = [complex(z) for z, g in zip(lam, gamma, strict=True) if g.real < 0]
            else:
                # Each segment's map commutes with S: restricted to its
                # even and odd subspaces.
                w, v = np.linalg.eigh(s)
                even, odd = v[:, w > 0], v[:, w < 0]
                keeps = [complex(z) for z in product_eigvals([even.T @ b @ even for b in blocks])]
                breaks = [complex(z) for z in product_eigvals([odd.T @ b @ odd for b in blocks])]
            out.append(
                Symmetry(
                    name, shift, sorted(keeps, key=lambda z: -abs(z)), sorted(breaks, key=abs)[::-1]
                )
            )
    return out


def _multiple_shooting(
    m: _Model,
    y0: np.ndarray,
    period: float,
    lift: np.ndarray,
    segments: int,
    tol: float,
    max_iter: int,
) -> tuple[np.ndarray, float, int, float, list[np.ndarray], np.ndarray]:
    """Newton on the segments' states and the period: each segment ends where the next begins.

    With one segment this is single shooting on the section.

    Unknowns: the first state but its θ_LF (on the section), the other
    segments' first states, and T. Equations: ``φ(y_j, T/m) = y_{j+1}``, and
    ``φ(y_{m−1}, T/m) = y_0 + 2πk``. Returns the first state, the period,
    the iterations, the residual, each segment's map and the samples over
    the period.
    """
    n, seg = 10, segments
    per = m.steps // seg
    ys = [y0.copy()]
    if seg > 1:
        start = m.flow(y0, period, sample=True)["samples"]
        ys += [start[j * per].copy() for j in range(1, seg)]

    def flows(ys: list[np.ndarray], period: float) -> list[dict[str, np.ndarray]]:
        return [m.flow(y, period / seg, steps=per, sample=True) for y in ys]

    def residual(ys: list[np.ndarray], fs: list[dict[str, np.ndarray]]) -> np.ndarray:
        nxt = [*ys[1:], ys[0] + lift]
        return np.concatenate([f["end"] - y for f, y in zip(fs, nxt, strict=True)])

    fs = flows(ys, period)
    res, iterations = math.inf, 0
    for iterations in range(1, max_iter + 1):  # noqa: B007 (the count is returned)
        r = residual(ys, fs)
        res = float(np.abs(r).max())
        if res < tol:
            break
        jac = np.zeros((n * seg, n * seg))
        for j, f in enumerate(fs):
            rows = slice(n * j, n * (j + 1))
            # d/dy_j: the segment's map (y_0 without its θ_LF).
            if j == 0:
                jac[rows, : n - 1] = f["monodromy"][:, 1:]
            else:
                jac[rows, n - 1 + n * (j - 1) : n - 1 + n * j] = f["monodromy"]
            # d/dy_{j+1}: −I (the last segment's end is y_0's lift).
            if j + 1 < seg:
                jac[rows, n - 1 + n * j : n - 1 + n * (j + 1)] = -np.eye(n)
            else:
                jac[rows, : n - 1] = jac[rows, : n - 1] - np.eye(n)[:, 1:]
            jac[rows, -1] = f["d_period"] / seg
        try:
            du = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            raise ConvergenceError("no periodic orbit: a singular Newton step") from None
        step = 1.0
        for _ in range(20):
            trial = [ys[0] + np.r_[0.0, step * du[: n - 1]]]
            trial += [ys[j] + step * du[n - 1 + n * (j - 1) : n - 1 + n * j] for j in range(1, seg)]
            t1 = period + step * du[-1]
            if t1 > 0:
                try:
                    f1 = flows(trial, t1)
                    if np.abs(residual(trial, f1)).max() < res or step < 1e-3:
                        break
                except ConvergenceError:
                    pass
            step /= 2
        else:
            raise ConvergenceError("no periodic orbit: no Newton step lowers the residual")
        ys, period, fs = trial, t1, f1
    else:
        raise ConvergenceError(
            f"no periodic orbit: Newton's iteration did not converge in {max_iter} steps "
            f"(residual {res:.3g} > tol = {tol:g})"
        )
    samples = np.concatenate([fs[0]["samples"]] + [f["samples"][1:] for f in fs[1:]])
    # The samples are one lifted curve: each segment starts where the last ended.
    return ys[0], period, iterations, res, [f["monodromy"] for f in fs], samples


def _start(m: _Model, gait: str | None, seed: int, settle: float) -> np.ndarray:
    """A starting state: the gait's symmetric guess, or a settled random start."""
    if gait is not None:
        y = np.zeros(10)  # the body at rest
        y[:4] = np.mod(-2 * np.pi * np.array(GUESSES[gait]), 2 * np.pi)
        return y
    from .simulate import simulate

    sim = simulate(
        m.p, m.omega, t_end=settle, dt=0.01, method="rk4", seed=seed, record="none", window=100.0
    )
    if not sim.success:
        raise _Unsettled(
            f"no periodic orbit at omega = {m.omega:g}: the settling run {sim.message}"
        )
    return np.array(sim.final_state)


class _Unsettled(ConvergenceError):
    """The random start's settling run went non-finite."""


def orbit(
    model: Params | str = "horse",
    omega: float = 1.5,
    *,
    gait: str | None = None,
    method: str = "rk4",
    steps: int = DEFAULT_STEPS,
    seed: int = 0,
    settle: float = 1000.0,
    init: Any = None,
    tol: float = 1e-10,
    max_iter: int = 30,
    segments: int = 1,
    throw: bool = False,
    **overrides: Any,
) -> Orbit:
    """Find a periodic orbit at constant ω and compute its Floquet multipliers.

    Parameters
    ----------
    model, **overrides
        A preset name or :class:`Params`, and parameter overrides (σ is
        ignored: orbits are of the deterministic model).
    omega : float
        The leg frequency.
    gait : str, optional
        Start from this gait's symmetric guess (a key of :data:`GUESSES`);
        by default from a random start (``seed``) simulated for ``settle``
        time units, which finds a stable orbit.
    init : array, optional
        A state to start from instead (10 values).
    method, steps
        The integrator of the flow and its steps per period.
    tol, max_iter
        Newton's tolerance on the equations' residual and its iteration cap.
    segments : int
        Multiple shooting: the period in this many equal segments (``steps``
        a multiple of it), each a Newton unknown of its own, so that an
        unstable orbit's growth is spread over short flows; the multipliers
        then come from the segments' maps without forming their product
        (:func:`product_eigvals`). 1: single shooting.

    throw : bool
        Raise :class:`ConvergenceError` when no orbit is found, instead of
        returning one whose ``status`` says so.

    An orbit that Newton's iteration does not find (no convergence, or the
    legs do not move round) comes back with ``status = "no-convergence"``
    and a ``message`` (``success`` False); bad input raises
    :class:`~gaitmodes.errors.ConfigError`.
    """
    if not isinstance(method, str) or method not in ORBIT_METHODS:
        raise refuse("method", method, ", ".join(map(repr, ORBIT_METHODS)))
    if gait is not None and gait not in GUESSES:
        raise refuse("gait", gait, ", ".join(map(repr, GUESSES)))
    omega = real("omega", omega, low=0.0, low_open=True, high=1e3)
    steps = count("steps", steps, low=4, high=MAX_STEPS)
    seed = count("seed", seed, low=0, high=2**64 - 1, high_text="2**64 - 1")
    settle = real("settle", settle, low=0.0, low_open=True, high=1e7)
    tol = real("tol", tol, low=0.0, low_open=True, high=1.0)
    max_iter = count("max_iter", max_iter, low=1, high=1000)
    segments = count("segments", segments, low=1, high=MAX_SEGMENTS)
    if steps % segments:
        raise refuse("steps", steps, f"a multiple of segments = {segments}")
    overrides.pop("sigma", None)
    p = as_params(model, overrides)
    p = p.replace(sigma=0.0)
    m = _Model(p, omega, method, int(steps))
    if init is not None:
        y = np.asarray(init, dtype=float)
        if y.shape != (10,) or not np.all(np.isfinite(y)):
            raise refuse("init", init, "10 finite values (4 phases, 3 modes, 3 velocities)")
    try:
        if init is None:
            y = _start(m, gait, int(seed), float(settle))
        return _find(m, y, int(segments), tol, int(max_iter))
    except ConvergenceError as exc:
        if throw:
            raise
        start = y if init is not None or not isinstance(exc, _Unsettled) else np.full(10, np.nan)
        return _not_found(m, int(segments), start, exc)


def _not_found(m: _Model, segments: int, y: np.ndarray, exc: IntegrationError) -> Orbit:
    """The result of a search that found no orbit: its outcome, and NaN measures."""
    nan4 = (math.nan,) * 4
    return Orbit(
        params=m.p,
        omega=float(m.omega),
        method=m.method,
        steps=int(m.steps),
        segments=segments,
        state=np.asarray(y, dtype=float),
        period=math.nan,
        winding=(),
        multipliers=np.zeros(0, dtype=complex),
        trivial_index=-1,
        newton_iterations=0,
        residual=math.nan,
        gait="failed",
        sequence=None,
        phase_lag=nan4,
        duty_factor=nan4,
        mode_amplitude=(math.nan,) * 3,
        load=math.nan,
        load_per_stride=math.nan,
        status="non-finite" if isinstance(exc, _Unsettled) else "no-convergence",
        message=str(exc),
    )


def _find(m: _Model, y: np.ndarray, segments: int, tol: float, max_iter: int) -> Orbit:
    """Newton from ``y``: the orbit, or ConvergenceError."""
    omega = m.omega
    stride_max = min(50.0 * 2 * np.pi / omega, MAX_SECTION_TIME)
    first = m.section(y, stride_max)
    if first is None:
        raise ConvergenceError(
            f"no periodic orbit at omega = {omega:g}: the front left leg does not come round "
            f"within {stride_max:.3g} time units (the legs stop)"
        )
    y0 = first[0].copy()
    y0[0] = 0.0
    y0[1:4] %= 2 * np.pi
    nxt = m.section(y0, stride_max)
    if nxt is None:
        raise ConvergenceError(f"no periodic orbit at omega = {omega:g}: no return to the section")
    period = nxt[1]
    winding = np.rint((nxt[0][:4] - y0[:4]) / (2 * np.pi)).astype(int)
    winding[0] = 1
    lift = np.zeros(10)
    lift[:4] = 2 * np.pi * winding
    # One segment is single shooting: the same equations, one map.
    y0, period, iterations, res, blocks, samples = _multiple_shooting(
        m, y0, period, lift, segments, tol, max_iter
    )
    return _orbit_result(
        m, y0, period, winding, product_eigvals(blocks), iterations, res, samples, blocks
    )


def _orbit_result(
    m: _Model,
    y0: np.ndarray,
    period: float,
    winding: np.ndarray,
    mult: np.ndarray,
    iterations: int,
    res: float,
    samples: np.ndarray,
    mono: np.ndarray | list[np.ndarray],
) -> Orbit:
    """The orbit found, with its multipliers sorted, the trivial one named, and its measures."""
    p = m.p
    floquet = Multipliers.of(mult)
    lags, duty, amp, load = _measures(p, samples, period, winding)
    label, seq = classify(lags, tol=LAG_TOL)
    if not all(k == 1 for k in winding):
        label, seq = "irregular", None
    sym = _symmetries(m, y0, samples, period, mono)
    return Orbit(
        params=p,
        omega=float(m.omega),
        method=m.method,
        steps=int(m.steps),
        segments=len(mono) if isinstance(mono, list) else 1,
        state=y0,
        period=float(period),
        winding=tuple(int(k) for k in winding),
        multipliers=floquet.values,
        trivial_index=floquet.trivial_index,
        newton_iterations=iterations,
        residual=res,
        gait=label,
        sequence=seq,
        phase_lag=lags,
        duty_factor=duty,
        mode_amplitude=amp,
        load=load,
        load_per_stride=load * float(period),
        symmetries=sym,
        samples=samples,
        message=f"Newton's iteration converged in {iterations} steps (residual {res:.2g})",
    )
