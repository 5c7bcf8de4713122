"""One verb per job: :func:`simulate` for one run, :func:`ensemble` for a batch.

Python validates once, builds plain arrays and calls the Rust engine, which
runs the time loop with the GIL released and the batch spread over cores.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, overload

import numpy as np

from . import _engine
from .checks import count, max_threads, real, refuse
from .errors import ConfigError, Interrupted, ModelChangeWarning
from .model import Params, as_params
from .progress import progress_bar
from .result import Ensemble, Simulation, Tally, concat_tallies, tally
from .schedule import Schedule, as_schedule
from .state import RunState

__all__ = ["INITS", "METHODS", "Interrupted", "RunSpec", "ensemble", "run_spec", "simulate"]

METHODS: tuple[str, ...] = tuple(_engine.METHODS)
"""The integration methods (from the engine), the default first."""
INITS: dict[str, float | None] = {"random": None, "stance": 1.5 * math.pi}
"""Named initial states: random phases from (seed, id), or every leg at 3π/2."""
MAX_OMEGA_DT: float = _engine.MAX_OMEGA_DT
"""The largest ω·dt allowed: a stride (2π/ω) of at least 4π ≈ 12.6 steps (the engine's)."""
MAX_TRAJECTORIES = 2**32
"""Trajectory ids are 32 bits (they key the noise)."""
MAX_CAPACITY = 1_000_000
DEFAULT_WINDOW = 300.0
"""Analysis window used when none is given (clipped to the run length)."""


@dataclass(frozen=True)
class RunSpec:
    """Validated run settings shared by every trajectory of a call."""

    method: str
    dt: float
    t_end: float
    n_steps: int
    window: float
    window_start_step: int
    record: str
    record_every: int
    record_start_step: int | None
    capacity: int
    seed: int
    step0: int = 0
    """The first step (0, or where a continued run goes on); ``n_steps`` is the last."""
    origin: tuple[int, float] = (0, 0.0)
    """The clock: step ``n`` is at ``origin[1] + (n - origin[0]) * dt``."""

    @property
    def n_records(self) -> int:
        """Recorded states per trajectory."""
        if self.record_start_step is None:
            return 0
        return (self.n_steps - self.record_start_step) // self.record_every + 1

    def time(self, step: int) -> float:
        """The time of ``step``, with the engine's arithmetic."""
        return self.origin[1] + float(step - self.origin[0]) * self.dt

    @property
    def steps(self) -> int:
        """Steps this call integrates."""
        return self.n_steps - self.step0

    @property
    def window_span(self) -> tuple[float, float]:
        """The analysis window ``(t0, t1)``."""
        return (self.time(self.window_start_step), self.time(self.n_steps))


def _positive(name: str, value: Any) -> float:
    return real(name, value, low=0.0, low_open=True)


def check_omega(schedules: Sequence[Schedule], dt: float) -> None:
    """Refuse ω < 0, and ω·dt > :data:`MAX_OMEGA_DT`, at any knot of any schedule."""
    w_max = MAX_OMEGA_DT / dt
    for s in schedules:
        for j, (_, w) in enumerate(s.knots):
            if 0.0 <= w <= w_max:
                continue
            name = "omega" if len(s.knots) == 1 else f"omega (knot {j})"
            if w < 0:
                raise refuse(name, w, "omega >= 0 (a leg frequency)")
            raise refuse(
                name,
                w,
                f"omega <= {w_max:g} at dt = {dt:g} (omega*dt <= {MAX_OMEGA_DT}, about a "
                "dozen steps per stride); lower dt for a faster omega",
            )


def run_spec(
    *,
    method: str,
    dt: float,
    t_end: float,
    window: float | None,
    record: str | float,
    record_every: int,
    capacity: int | None,
    seed: int | None,
    params: Sequence[Params],
    schedules: Sequence[Schedule],
    state: RunState | None = None,
    step0: int | None = None,
    t0: float | None = None,
) -> RunSpec:
    """Check run settings against the parameters and build a :class:`RunSpec`.

    With ``state`` the run goes on from the step it ended at, on its clock
    (a new ``dt`` starts a new clock there); with ``step0`` alone a new run
    starts at that step (its noise and time are those of that step), and
    ``t0`` sets the time of that step (default ``step0 * dt``).
    """
    if not isinstance(method, str) or method not in METHODS:
        raise refuse("method", method, ", ".join(map(repr, METHODS)))
    dt = _positive("dt", dt)
    t_end = _positive("t_end", t_end)
    origin: tuple[int, float] = (0, 0.0)
    if state is not None:
        if step0 is not None and step0 != state.step:
            raise refuse("step0", step0, f"the state's step {state.step} (or leave step0 out)")
        if t0 is not None:
            raise refuse("t0", t0, "left out: a continued run keeps the state's clock")
        step0 = state.step
        origin = state.origin if dt == state.dt else (state.step, state.time)
        if seed is None:
            seed = state.seed
    elif step0 is None:
        step0 = 0
    else:
        step0 = count("step0", step0, low=0, high=2**53, high_text="2**53")
    if t0 is not None and state is None:
        t0 = real("t0", t0, low=0.0, high=1e15)
        origin = (step0, t0)
    t0 = origin[1] + float(step0 - origin[0]) * dt
    steps = (t_end - origin[1]) / dt
    if not steps <= 2**53:  # (rounding infinity, or NaN, would raise)
        raise refuse("t_end", t_end, f"t_end / dt <= 2**53 steps (dt = {dt:g})")
    n_steps = origin[0] + round(steps)
    if n_steps <= step0:
        raise refuse("t_end", t_end, f"t_end > {t0:g}, the time the run starts at")
    if abs(origin[1] + (n_steps - origin[0]) * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ConfigError(f"t_end = {t_end}: must be a whole number of steps dt = {dt}")
    if n_steps > 2**53:
        raise refuse("t_end", t_end, f"t_end / dt <= 2**53 steps (dt = {dt:g})")
    span = t_end - t0
    # The room a window or a record span has: the run, or its continued part.
    room = f"t_end = {t_end}" if step0 == 0 else f"t_end - {t0:g} = {span:g}"
    # A window that began before this run's first step goes on from the state.
    carried = state.window_start_step if state is not None else None
    if carried is not None and carried < origin[0]:
        carried = None  # a window cannot span a change of dt
    if window is None:
        window = min(DEFAULT_WINDOW, span)
        w_start = n_steps - max(min(n_steps - step0, round(window / dt)), 1)
    else:
        window = _positive("window", window)
        # A window longer than 2**62 steps is longer than any run: refused below.
        w_start = n_steps - max(round(min(window / dt, 2.0**62)), 1)
        if w_start < step0 and w_start != carried:
            also = (
                ""
                if carried is None
                else f", or window = {(n_steps - carried) * dt:g} (the state's window, "
                f"from t = {origin[1] + float(carried - origin[0]) * dt:g})"
            )
            raise ConfigError(f"window = {window}: allowed 0 < window <= {room}{also}")
    record_every = count("record_every", record_every, low=1)
    if isinstance(record, str):
        if record not in ("window", "all", "none"):
            raise refuse("record", record, "'window', 'all', 'none', or a time span")
        rec_start = {"window": max(w_start, step0), "all": step0, "none": None}[record]
    else:
        rec_span = _positive("record", record)
        if rec_span > span + 1e-12:
            raise ConfigError(f"record = {rec_span}: allowed a span 0 < record <= {room}")
        rec_start = n_steps - min(n_steps - step0, round(rec_span / dt))
        record = f"last {rec_span:g}"
    if seed is None:
        seed = 0
    seed = count("seed", seed, low=0, high=2**64 - 1, high_text="2**64 - 1")
    checked = set()  # an ensemble often shares its modes' (gamma, k)
    for p in params:
        if method == "rk4" and p.sigma != 0:
            raise ConfigError(
                f"sigma = {p.sigma}: method 'rk4' is deterministic (sigma = 0); "
                "use 'euler' or 'heun' with noise"
            )
        for mode, g, k in zip("PTB", p.gamma, p.k, strict=True):
            if (mode, g, k) in checked:
                continue
            checked.add((mode, g, k))
            limit = _engine.step_limit(method, float(g), float(k))
            if limit == 0.0:
                raise ConfigError(
                    f"gamma_{mode} = {g}: method {method!r} is unstable at every dt on an "
                    "undamped mode; allowed gamma > 0, or use method 'rk4'"
                )
            if dt >= limit:
                raise ConfigError(
                    f"dt = {dt}: allowed dt < {limit:.6g} for method {method!r} "
                    f"(stability limit of mode {mode} with gamma_{mode} = {g}, k_{mode} = {k})"
                )
    check_omega(schedules, dt)
    # A window that goes on keeps at least the state's rings (fewer would
    # drop kept events; with none lost, the bits of one run with this capacity).
    at_least = state.capacity if state is not None and w_start < step0 else 0
    if capacity is None:
        # Touchdowns per leg fit in window * (stride frequency); the body can speed a
        # leg beyond omega, so leave a wide margin. Counts stay exact regardless.
        w_max = max(abs(s.values).max() for s in schedules)
        capacity = math.ceil((n_steps - w_start) * dt * (w_max + 2.0) / (2 * math.pi) * 1.5) + 16
        capacity = max(capacity, at_least)
    capacity = count("capacity", capacity, low=0, high=MAX_CAPACITY)
    return RunSpec(
        method=method,
        dt=dt,
        t_end=origin[1] + float(n_steps - origin[0]) * dt,
        n_steps=int(n_steps),
        window=(n_steps - w_start) * dt,
        window_start_step=int(w_start),
        record=record,
        record_every=int(record_every),
        record_start_step=rec_start,
        capacity=int(min(capacity, MAX_CAPACITY)),
        seed=int(seed),
        step0=int(step0),
        origin=(int(origin[0]), float(origin[1])),
    )


def _warn_model_change(state: RunState, params: Sequence[Params]) -> None:
    """Warn when a run goes on from a state with another model than the state's."""
    if state.model is None or all(p == state.model for p in params):
        return
    import warnings

    other = next(p for p in params if p != state.model)
    warnings.warn(
        f"state: saved from a run of {state.model.label()}, continued with {other.label()} "
        "(pass the state's model, state.model, to continue it as it was)",
        ModelChangeWarning,
        stacklevel=4,
    )


def initial_state(init: Any, n: int, seed: int, ids: np.ndarray) -> np.ndarray:
    """Initial states ``(n, 10)`` from a name of :data:`INITS`, a phase, or arrays.

    Phases may be any finite number: the engine reduces them by 2π exactly.
    """
    y0 = np.zeros((n, 10))
    if isinstance(init, str):
        if init not in INITS:
            raise refuse("init", init, f"{', '.join(map(repr, INITS))}, a phase, or an array")
        phase = INITS[init]
        if phase is None:
            y0[:, :4] = _engine.initial_phases(seed, ids)
        else:
            y0[:, :4] = phase
        return y0
    if isinstance(init, (bool, np.bool_)):
        raise refuse("init", init, "a name, a phase (a number), or an array of numbers")
    try:
        arr = np.asarray(init)
    except (TypeError, ValueError):
        raise refuse("init", init, "a phase or an array of numbers (4 or 10 per row)") from None
    if arr.dtype.kind not in "iuf" or arr.size == 0:
        raise refuse("init", init, "a phase or an array of numbers (4 or 10 per row)")
    arr = arr.astype(float)
    if arr.ndim == 0:
        y0[:, :4] = float(arr)
    elif arr.shape in ((4,), (10,)):
        y0[:, : arr.shape[0]] = arr
    elif arr.ndim == 2 and arr.shape[0] == n and arr.shape[1] in (4, 10):
        y0[:, : arr.shape[1]] = arr
    else:
        raise ConfigError(
            f"init: shape {arr.shape} not allowed; give a phase, 4 phases, a 10-state "
            f"(4 phases, mu_P, mu_T, mu_B, dmu_P, dmu_T, dmu_B), or ({n}, 4) / ({n}, 10)"
        )
    if not np.all(np.isfinite(y0)):
        bad = y0[~np.isfinite(y0)][0]
        raise refuse("init", float(bad), "finite values")
    return y0


def _knots(schedules: Sequence[Schedule]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = max(len(s.knots) for s in schedules)
    kt = np.zeros((len(schedules), k))
    kw = np.zeros((len(schedules), k))
    count = np.zeros(len(schedules), dtype=np.int64)
    for j, s in enumerate(schedules):
        m = len(s.knots)
        kt[j, :m], kw[j, :m], count[j] = s.times, s.values, m
    return kt, kw, count


def _engine_call(
    params: Sequence[Params],
    schedules: Sequence[Schedule],
    y0: np.ndarray,
    ids: np.ndarray,
    spec: RunSpec,
    threads: int,
    on_steps: Callable[[int], None] | None = None,
    state: RunState | None = None,
) -> dict[str, np.ndarray]:
    table = np.array([p.row() for p in params])
    coupling = np.array([p.coupling for p in params])
    kt, kw, count = _knots(schedules)
    try:
        return _engine.run_batch(
            table,
            coupling,
            kt,
            kw,
            count,
            np.ascontiguousarray(y0),
            np.ascontiguousarray(ids, dtype=np.uint64),
            method=spec.method,
            dt=spec.dt,
            n_steps=spec.n_steps,
            seed=spec.seed,
            record_start=spec.record_start_step,
            record_every=spec.record_every,
            stats_start=spec.window_start_step,
            capacity=spec.capacity,
            threads=threads,
            on_steps=on_steps,
            step0=spec.step0,
            origin_step=spec.origin[0],
            origin_time=spec.origin[1],
            **(
                {}
                if state is None
                else {
                    "carry": np.ascontiguousarray(state.carry),
                    "carry_touchdown": np.ascontiguousarray(state.touchdown),
                    "carry_liftoff": np.ascontiguousarray(state.liftoff),
                }
            ),
        )
    except ValueError as exc:
        if state is not None and str(exc).startswith("carried"):
            raise refuse("state", "(a RunState)", f"a state a run returned ({exc})") from None
        raise ConfigError(str(exc)) from None


def _check_memory(spec: RunSpec, n: int, streamed: bool = False) -> None:
    """Refuse a call whose results would not fit in the memory this machine has free."""
    per_run = 64 * spec.capacity + 80 * spec.n_records + 1024
    need = per_run * n
    if streamed:  # a chunk's full results, and a tally row per trajectory
        per_run, need = 64, per_run * min(n, STREAM_CHUNK) + 64 * n
    free = _free_memory()
    if need <= 0.8 * free:
        return
    gb = f"about {need / 1e9:.3g} GB; {free / 1e9:.3g} GB is free here"
    if 80 * spec.n_records > 64 * spec.capacity and spec.n_records > 1:
        raise refuse("record", spec.record, f"fewer recorded states (these need {gb})")
    most = max(1, int(0.8 * free // per_run))
    raise refuse("n", n, f"n <= {most} in one call here (the results need {gb})")


def _free_memory() -> float:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def _broadcast(value: Any, n: int, name: str, conv: Callable[[Any], Any]) -> list[Any]:
    if isinstance(value, np.ndarray):
        if value.ndim == 1:
            value = list(value)  # one per trajectory
        elif name == "omega" and value.ndim == 2 and value.shape[1] == 2:
            value = [tuple(row) for row in value]  # knots of one schedule
        else:
            raise refuse(name, value, "a 1-D array, one per trajectory")
    if isinstance(value, (list, tuple)) and len(value) > 0 and not _is_knot_list(value, name):
        if len(value) != n:
            raise refuse(
                name, value, f"one {name} for all trajectories, or one per trajectory ({n})"
            )
        return [conv(v) for v in value]
    return [conv(value)]


def _is_knot_list(value: Sequence[Any], name: str) -> bool:
    # For omega a list of (t, omega) pairs is one schedule, not one per run.
    if name != "omega":
        return False
    first = value[0]
    return (
        isinstance(first, (list, tuple))
        and len(first) == 2
        and all(isinstance(x, (int, float, np.number)) for x in first)
    )


@overload
def ensemble(
    model: Params | str | Sequence[Params] = ...,
    omega: Any = ...,
    *,
    keep: Literal["all"] = ...,
    **kwargs: Any,
) -> Ensemble: ...
@overload
def ensemble(
    model: Params | str | Sequence[Params] = ...,
    omega: Any = ...,
    *,
    keep: Literal["summary"],
    **kwargs: Any,
) -> Tally: ...
@overload
def ensemble(
    model: Params | str | Sequence[Params] = ...,
    omega: Any = ...,
    *,
    keep: str,
    **kwargs: Any,
) -> Ensemble | Tally: ...


def ensemble(
    model: Params | str | Sequence[Params] = "horse",
    omega: Any = 1.5,
    *,
    n: int | None = None,
    t_end: float = 10_000.0,
    dt: float = 0.01,
    method: str = "euler",
    seed: int | None = None,
    init: Any = "random",
    window: float | None = None,
    record: str | float = "none",
    record_every: int = 1,
    capacity: int | None = None,
    first_id: int | None = None,
    threads: int = 0,
    chunk: int | None = None,
    progress: bool | Callable[[int, int], None] = False,
    throw: bool = False,
    keep: str = "all",
    state: RunState | None = None,
    step0: int | None = None,
    t0: float | None = None,
    **overrides: Any,
) -> Ensemble | Tally:
    """Integrate ``n`` trajectories in parallel and analyse each one's gait.

    Parameters
    ----------
    model : str, Params or sequence of Params
        A preset name (``"horse"``, ``"camel"``), a :class:`Params`, or one per trajectory.
    omega : float, knots, Schedule, or a sequence of them (one per trajectory)
        The leg frequency ω(t).
    n : int
        Number of trajectories (default 64, or the state's).
    t_end, dt : float
        The time the run ends at, and the time step; ``t_end`` must be a whole
        number of steps.
    method : {"euler", "heun", "rk4"}
        Euler–Maruyama (default), stochastic Heun, or RK4 (σ = 0 only).
    seed : int
        Seed of the counter-based noise and of random initial phases (default
        0, or the state's).
    init : "random", float, or array
        Initial state: random phases from (seed, trajectory id), all phases equal
        to a value (e.g. ``3*np.pi/2``), 4 phases, a 10-state, or one row per trajectory.
    window : float, optional
        Analyse the last ``window`` time units (default 300, or the whole run if shorter).
    record : {"none", "window", "all"} or float
        Which states to keep: none, the analysis window, everything, or the last
        ``record`` time units (``record_every`` decimates).
    capacity : int, optional
        Events kept per leg and kind (the most recent; counts stay exact).
    first_id : int
        Trajectory ``j`` of this call has id ``first_id + j`` (default 0); ids key
        the noise, so splitting a batch into calls with matching ids gives
        identical results. A continued run keeps the state's ids.
    threads : int
        Worker threads (0: all cores, or ``RAYON_NUM_THREADS``).
    chunk : int, optional
        Trajectories per engine call (progress and interruption happen between chunks).
    progress : bool or callable
        Show a progress bar, or call ``progress(done, total)`` after each chunk.
    throw : bool
        Raise :class:`~gaitmodes.errors.IntegrationError` if a trajectory goes
        non-finite, instead of recording its status (``status``, ``statuses``,
        ``message``).
    keep : {"all", "summary"}
        ``"summary"`` streams the batch through the engine in chunks
        (``chunk``, default 4096 trajectories) and keeps of each trajectory
        only its gait label, duty factors and stride period: a
        :class:`~gaitmodes.result.Tally` (``.summary()``, ``.labels``), in
        memory that grows by 41 bytes a trajectory and not with the steps.
    state : RunState, optional
        Continue a run: :attr:`Ensemble.state <gaitmodes.result.Ensemble.state>`
        of an earlier call. The run goes on from the step it ended at to
        ``t_end``, with the state's trajectories, ids and seed, and gives the
        bits one run to ``t_end`` would have given (with the same window start:
        a window that began in the earlier run goes on, with its events). The
        model, ω, method and dt may change; a new dt starts a new clock.
    step0 : int, optional
        The step a run from ``init`` starts at (default 0): its time is
        ``step0 * dt`` and its noise that of those steps. With ``state`` it
        must be the state's step.
    t0 : float, optional
        The time of ``step0`` for a run from ``init`` (default ``step0 * dt``):
        a run that starts where another, on another clock, stands.
    **overrides
        Model parameters to override (``gamma_P=1.9``); the coupling matrix as
        ``coupling=`` (``n`` is the trajectory count here).

    Returns
    -------
    Ensemble, or Tally with ``keep="summary"``
    """
    if not isinstance(throw, bool):
        raise refuse("throw", throw, "True or False")
    n = _count_of(state, n, first_id, init)
    first_id = count(
        "first_id", 0 if first_id is None else first_id, low=0, high=MAX_TRAJECTORIES - n
    )
    threads = count("threads", threads, low=0, high=max_threads())
    params = _models(model, overrides, n)
    if state is not None:
        _warn_model_change(state, params)
    schedules = _broadcast(omega, n, "omega", as_schedule)
    spec = run_spec(
        method=method,
        dt=dt,
        t_end=t_end,
        window=window,
        record=record,
        record_every=record_every,
        capacity=capacity,
        seed=seed,
        params=params,
        schedules=schedules,
        state=state,
        step0=step0,
        t0=t0,
    )
    if keep not in ("all", "summary"):
        raise refuse("keep", keep, "'all' or 'summary'")
    streamed = keep == "summary"
    _check_memory(spec, n, streamed)
    ids, y0 = _starts(state, init, n, first_id, spec.seed, streamed)
    if chunk is None:
        chunk = STREAM_CHUNK if streamed else n if not progress else max(1, min(n, 256))
        chunk = min(n, chunk)
    chunk = count("chunk", chunk, low=1)
    run = _Chunks(params, schedules, spec, ids, y0, init, state, threads, streamed, throw)
    run.all(int(chunk), progress)
    if streamed or y0 is None:
        return _whole_tally(run.tallies, params, schedules, spec)
    result = _assemble(run.parts, params, schedules, spec, ids, y0, threads)
    if throw:
        result.raise_on_failure()
    return result


def _count_of(state: RunState | None, n: int | None, first_id: int | None, init: Any) -> int:
    """The trajectory count: ``n`` (default 64), or a continued state's (with its checks)."""
    if state is not None:
        if not isinstance(state, RunState):
            raise refuse("state", state, "a RunState (a result's .state)")
        if n is not None and n != len(state):
            raise refuse("n", n, f"the state's {len(state)} trajectories (or leave n out)")
        if first_id is not None:
            raise refuse("first_id", first_id, "left out: a continued run keeps the state's ids")
        if not isinstance(init, str) or init != "random":
            raise refuse("init", init, "left out: a continued run starts from the state")
        n = len(state)
    return int(count("n", 64 if n is None else n, low=1, high=MAX_TRAJECTORIES, high_text="2**32"))


def _models(model: Any, overrides: dict[str, Any], n: int) -> list[Params]:
    """One Params for all trajectories, or one each."""
    if isinstance(model, (list, tuple)):
        return _broadcast(list(model), n, "model", lambda m: as_params(m, overrides))
    if isinstance(model, (Params, str)):
        return [as_params(model, overrides)]
    raise refuse("model", model, "a preset name, a Params, or a list of them")


def _starts(
    state: RunState | None, init: Any, n: int, first_id: int, seed: int, streamed: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """The trajectory ids and the initial states (None: built chunk by chunk, streamed)."""
    ids = np.arange(first_id, first_id + n, dtype=np.uint64)
    if state is not None:
        return np.asarray(state.ids, dtype=np.uint64), state.y
    if not streamed:
        return ids, initial_state(init, n, seed, ids)
    # Checked before any work (a shared init on no rows, per-trajectory rows
    # whole), then built chunk by chunk.
    rows = _rows(init, n)
    if rows is None:
        initial_state(init, 0, seed, ids[:0])
    else:
        initial_state(rows, n, seed, ids)
    return ids, None


@dataclass
class _Chunks:
    """An ensemble's engine calls, one chunk of trajectories each, and what they gave."""

    params: list[Params]
    schedules: list[Schedule]
    spec: RunSpec
    ids: np.ndarray
    y0: np.ndarray | None
    init: Any
    state: RunState | None
    threads: int
    streamed: bool
    throw: bool
    parts: list[dict[str, np.ndarray]] = field(default_factory=list)
    """The engine's raw output of each chunk (``keep="all"``)."""
    tallies: list[Tally] = field(default_factory=list)
    """Each chunk's tally (streamed)."""
    done: int = 0
    """Trajectories finished."""

    def all(self, chunk: int, progress: bool | Callable[[int, int], None]) -> None:
        """Every chunk in turn; on Ctrl-C, :class:`Interrupted` with what finished."""
        n = len(self.ids)
        bar = _progress_bar(progress, n)
        try:
            for a in range(0, n, chunk):
                b = min(n, a + chunk)

                def within(steps: int, a: int = a, b: int = b) -> None:
                    # Trajectories done, counting the running chunk's steps.
                    bar(a + min(b - a, steps / self.spec.steps), n)

                # A callable progress sees whole chunks only.
                self.one(slice(a, b), within if progress is True else None)
                self.done = b
                bar(b, n)
        except KeyboardInterrupt:
            raise Interrupted(self.partial()) from None
        finally:
            bar(None, n)

    def one(self, sl: slice, within: Callable[[int], None] | None) -> None:
        """The chunk ``sl``: its engine call, kept raw or as a tally."""
        p_sl = self.params if len(self.params) == 1 else self.params[sl]
        s_sl = self.schedules if len(self.schedules) == 1 else self.schedules[sl]
        n = len(self.ids)
        y_sl = (
            self.y0[sl]
            if self.y0 is not None
            else _chunk_state(self.init, n, self.spec.seed, self.ids, sl)
        )
        state = self.state[sl] if self.state is not None else None
        raw = _engine_call(p_sl, s_sl, y_sl, self.ids[sl], self.spec, self.threads, within, state)
        if not self.streamed:
            self.parts.append(raw)
            return
        part = _assemble([raw], p_sl, s_sl, self.spec, self.ids[sl], y_sl, self.threads)
        if self.throw:
            part.raise_on_failure()
        self.tallies.append(tally(part))

    def partial(self) -> Ensemble | Tally | None:
        """What finished before an interruption (None: nothing)."""
        partial: Ensemble | Tally | None = None
        if self.done and self.streamed:
            partial = _whole_tally(self.tallies, self.params, self.schedules, self.spec)
        elif self.done and self.y0 is not None:
            d = self.done
            partial = _assemble(
                self.parts,
                self.params,
                self.schedules,
                self.spec,
                self.ids[:d],
                self.y0[:d],
                self.threads,
            )
        if partial is not None:
            partial.requested = len(self.ids)
        return partial


STREAM_CHUNK = 4096
"""Trajectories per engine call of ``keep="summary"`` (their events, ~70 MB, are dropped after)."""


def _rows(init: Any, n: int) -> np.ndarray | None:
    """``init`` as an array of one row per trajectory, or None if it is shared."""
    if isinstance(init, str) or np.ndim(init) != 2:
        return None
    arr = np.asarray(init)
    return arr if arr.shape[0] == n else None


def _chunk_state(init: Any, n: int, seed: int, ids: np.ndarray, sl: slice) -> np.ndarray:
    rows = _rows(init, n)
    part = rows[sl] if rows is not None else init
    return initial_state(part, len(ids[sl]), seed, ids[sl])


def _whole_tally(
    parts: list[Tally], params: list[Params], schedules: list[Schedule], spec: RunSpec
) -> Tally:
    whole = concat_tallies(parts)
    whole.params, whole.schedules = params, schedules
    return whole


def _assemble(
    parts: list[dict[str, np.ndarray]],
    params: list[Params],
    schedules: list[Schedule],
    spec: RunSpec,
    ids: np.ndarray,
    y0: np.ndarray,
    threads: int,
) -> Ensemble:
    n = len(ids)
    if len(parts) == 1:
        raw = parts[0]
    else:
        raw = {
            k: (parts[0][k] if k == "record_time" else np.concatenate([p[k] for p in parts]))
            for k in parts[0]
        }
    return Ensemble(
        raw=raw,
        params=params if len(params) == 1 else params[:n],
        schedules=schedules if len(schedules) == 1 else schedules[:n],
        spec=spec,
        ids=ids,
        init=y0,
        threads=threads,
    )


def _progress_bar(
    progress: bool | Callable[[int, int], None], total: int
) -> Callable[[float | None, int], None]:
    if callable(progress):
        # A callable sees whole chunks: ints.
        return lambda done, total: None if done is None else progress(int(done), total)
    if not progress:
        return lambda done, total: None
    bar = progress_bar("trajectories", total)
    return lambda done, total: bar(done)


def simulate(
    model: Params | str = "horse",
    omega: Any = 1.5,
    *,
    t_end: float = 10_000.0,
    dt: float = 0.01,
    method: str = "euler",
    seed: int | None = None,
    init: Any = "random",
    window: float | None = None,
    record: str | float = "window",
    record_every: int = 1,
    capacity: int | None = None,
    trajectory_id: int | None = None,
    throw: bool = False,
    progress: bool = False,
    state: RunState | None = None,
    step0: int | None = None,
    t0: float | None = None,
    **overrides: Any,
) -> Simulation:
    """Integrate one trajectory, record its states and analyse its gait.

    Same arguments as :func:`ensemble` for one run (``trajectory_id`` keys the
    noise as ``first_id`` does there); by default the analysis window is also
    recorded at every step. A run whose state goes non-finite stops there
    with ``status = "non-finite"`` and a ``message`` saying where; with
    ``throw=True`` it raises :class:`~gaitmodes.errors.IntegrationError`
    instead. ``progress=True``
    draws a bar of the run's steps on stderr.

    ``state=sim.state`` continues a run: it goes on from the step ``sim``
    ended at to ``t_end`` and gives the bits of one longer run (see
    :func:`ensemble`). ``step0`` starts a new run at that step (at time
    ``t0``, by default ``step0 * dt``).

    Examples
    --------
    >>> import gaitmodes
    >>> sim = gaitmodes.simulate("horse", omega=1.5, t_end=2000, window=200, seed=1)
    >>> sim.gait.gait
    'trot'
    >>> rest = gaitmodes.simulate("horse", omega=1.5, t_end=3000, window=200, state=sim.state)
    >>> rest.state.step, rest.state.time  # on from t = 2000, to 3000
    (300000, 3000.0)
    """
    if state is not None:
        if not isinstance(state, RunState) or len(state) != 1:
            raise refuse("state", state, "the RunState of one trajectory (a Simulation's .state)")
        if trajectory_id is not None:
            raise refuse(
                "trajectory_id", trajectory_id, "left out: a continued run keeps the state's id"
            )
    elif trajectory_id is None:
        trajectory_id = 0
    if trajectory_id is not None:
        trajectory_id = count("trajectory_id", trajectory_id, low=0, high=MAX_TRAJECTORIES - 1)
    ens = ensemble(
        as_params(model, overrides),
        omega,
        n=1,
        t_end=t_end,
        dt=dt,
        method=method,
        seed=seed,
        init=init,
        window=window,
        record=record,
        record_every=record_every,
        capacity=capacity,
        first_id=trajectory_id,
        threads=1,
        throw=throw,
        progress=bool(progress),
        state=state,
        step0=step0,
        t0=t0,
    )
    return ens[0]
