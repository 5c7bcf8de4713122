"""Newton shooting for a periodic orbit: :func:`orbit` and its :class:`Orbit`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..checks import count, real, refuse
from ..errors import ConvergenceError, IntegrationError, warn_deprecated
from ..gait import classify
from ..model import LEGS, MODES, Params, as_params
from ..outcome import Outcome
from .flow import MAX_SECTION_TIME, MAX_STEPS, ORBIT_METHODS, Flow
from .measure import LAG_TOL, measures
from .multipliers import Multipliers, product_eigvals
from .symmetry import Symmetry, symmetries

__all__ = ["DEFAULT_STEPS", "GUESSES", "MAX_SEGMENTS", "Orbit", "orbit"]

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

    def _repr_html_(self) -> str:
        """How it shows itself in Jupyter (:mod:`gaitmodes.notebook`)."""
        from ..notebook import orbit_html

        return orbit_html(self)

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

        head = self.outcome()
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


def _multiple_shooting(
    m: Flow,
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


def _start(m: Flow, gait: str | None, seed: int, settle: float) -> np.ndarray:
    """A starting state: the gait's symmetric guess, or a settled random start."""
    if gait is not None:
        y = np.zeros(10)  # the body at rest
        y[:4] = np.mod(-2 * np.pi * np.array(GUESSES[gait]), 2 * np.pi)
        return y
    from ..simulation import simulate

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
    if not isinstance(throw, bool):
        raise refuse("throw", throw, "True or False")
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
    m = Flow(p, omega, method, int(steps))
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


def _not_found(m: Flow, segments: int, y: np.ndarray, exc: IntegrationError) -> Orbit:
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


def _find(m: Flow, y: np.ndarray, segments: int, tol: float, max_iter: int) -> Orbit:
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
    m: Flow,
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
    lags, duty, amp, load = measures(p, samples, period, winding)
    label, seq = classify(lags, tol=LAG_TOL)
    if not all(k == 1 for k in winding):
        label, seq = "irregular", None
    sym = symmetries(m, y0, samples, period, mono)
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
