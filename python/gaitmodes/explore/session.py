"""The explorer's run: a list of segments, advanced by the engine, replayable bit for bit.

A run is a list of :class:`Segment`: each starts at a step, with its model
parameters, method, dt and ω (a constant or knots of a ramp), and
optionally a kick of the phases at its start. Any change of a control closes
one segment and opens the next; the run goes on from where it was
(``gm.simulate(..., state=...)``), so that hysteresis shows by hand.

The gait label is the engine's analysis of fixed windows (``window`` time
units, counted from the run's clock): the label shown is that of the last
window completed. :func:`replay` runs a segment list again in plain
``gaitmodes`` calls and gives the same labels and states, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model import Params, as_params
from ..result import Simulation
from ..schedule import Schedule
from ..simulation import simulate
from ..state import CARRY_FIELDS, RunState

__all__ = [
    "CALL_WORK",
    "MAX_SEGMENTS",
    "Cancelled",
    "Crowd",
    "Player",
    "Segment",
    "Session",
    "load",
    "replay",
]


WINDOW = 60.0
"""The label's window (time units): about 6 strides at ω = 0.7, 14 at 1.5."""
MAX_SEGMENTS = 10_000
"""The most segments a loaded run may have."""
MAX_REPLAY_STEPS = 50_000_000
"""The most steps a loaded run may hold (a server's work budget may allow fewer)."""
CALL_WORK = 1 << 21
"""The most trajectory-steps of one engine call (a few ms): work is looked at between
calls, so that a client that left, or a server told to stop, stops it within one."""


class Cancelled(Exception):
    """The work of a message was stopped: its client left, or the server is stopping."""


Stop = Callable[[], bool]
"""Asked between engine calls: True stops the work (:class:`Cancelled`)."""


def _stop_if(stop: Stop | None) -> None:
    if stop is not None and stop():
        raise Cancelled


@dataclass(frozen=True)
class Segment:
    """One stretch of a run with the same controls."""

    step: int
    """The step it starts at."""
    params: dict[str, Any]
    """Every model parameter (σ included)."""
    method: str
    dt: float
    omega: float | list[list[float]]
    """A constant, or the knots ``[[t, ω], ...]`` of a ramp in the run's time."""
    kick: list[float] | None = None
    """Phase offsets (rad) added to the legs at its start."""
    reset: int | None = None
    """Start again here, the phases and noise drawn from this seed."""
    init: float | None = None
    """With ``reset``: every leg at this phase (the paper's 3π/2), else random phases."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Segment:
        """From :meth:`to_dict`'s form."""
        return cls(
            step=int(d["step"]),
            params=dict(d["params"]),
            method=str(d["method"]),
            dt=float(d["dt"]),
            omega=d["omega"] if isinstance(d["omega"], list) else float(d["omega"]),
            kick=None if d.get("kick") is None else [float(x) for x in d["kick"]],
            reset=None if d.get("reset") is None else int(d["reset"]),
            init=None if d.get("init") is None else float(d["init"]),
        )

    def model(self) -> Params:
        """Its parameters as a :class:`Params`."""
        return Params(**self.params)

    def schedule(self) -> float | Schedule:
        """Its ω as ``simulate`` takes it."""
        if isinstance(self.omega, list):
            return Schedule([(float(t), float(w)) for t, w in self.omega])
        return float(self.omega)


def kicked(state: RunState, dtheta: np.ndarray) -> RunState:
    """``state`` with each leg's phase moved by ``dtheta`` (its whole cycles kept consistent)."""
    carry = state.carry.copy()
    y, cycles = CARRY_FIELDS["y"], CARRY_FIELDS["cycles"]
    theta = carry[:, y][:, :4] + np.asarray(dtheta, dtype=float)
    turns = np.floor(theta / (2 * math.pi))
    carry[:, y.start : y.start + 4] = theta - 2 * math.pi * turns
    carry[:, cycles] = carry[:, cycles] + turns
    return dataclasses.replace(state, carry=carry)


@dataclass
class Frame:
    """What one advance produced, for the page."""

    t: list[float]
    theta: list[list[float]]
    mu: list[list[float]]
    touchdowns: list[list[float]]
    liftoffs: list[list[float]]
    gait: dict[str, Any] | None
    """The analysis of the last window completed (None before the first)."""
    windows: list[dict[str, Any]] = field(default_factory=list)
    """The analysis of every window completed in this frame, in order (several where a
    frame is longer than a window)."""


@dataclass
class Session:
    """One explorer run: its segments, its state, and the last window's analysis."""

    preset: str = "horse"
    seed: int = 0
    window: float = WINDOW
    segments: list[Segment] = field(default_factory=list)
    state: RunState | None = None
    step: int = 0
    last_gait: dict[str, Any] | None = None
    labels: list[tuple[int, str]] = field(default_factory=list)
    """Each completed window's end step and label."""
    gaits: list[tuple[int, dict[str, Any]]] = field(default_factory=list)
    """Each completed window's end step and analysis."""
    drawn: int = -1
    """The seed of the phases and noise now: ``seed``, or the last reset's."""
    init: float | None = None
    """The phase every leg starts at (None: random), as the last reset set it."""
    stop: Stop | None = field(default=None, repr=False, compare=False)
    """Asked between engine calls (:class:`Cancelled` when it says so)."""

    def __post_init__(self) -> None:
        if self.drawn < 0:
            self.drawn = self.seed
        if not self.segments:
            p = as_params(self.preset, {"sigma": 0.0})
            self.segments.append(Segment(0, p.model_dump(), "rk4", 0.01, 0.7))

    @property
    def current(self) -> Segment:
        """The open segment."""
        return self.segments[-1]

    def time_of(self, step: int) -> float:
        """The run's time at ``step`` (its clock: the dt of each segment in turn)."""
        return _time_of(self.segments, step)

    @property
    def time(self) -> float:
        """The run's time now."""
        return self.time_of(self.step)

    def change(self, **controls: Any) -> None:
        """Close the open segment here and open one with ``controls`` changed.

        ``params`` (a dict of model parameters), ``preset``, ``method``,
        ``dt``, ``omega`` (a number or knots) and ``kick``.
        """
        seg = self.current
        params = dict(seg.params)
        if "preset" in controls:
            sigma = params.get("sigma", 0.0)
            params = as_params(controls.pop("preset"), {"sigma": sigma}).model_dump()
        new = Segment(
            step=self.step,
            params=Params(**params).replace(**controls.pop("params", {})).model_dump(),
            method=controls.pop("method", seg.method),
            dt=float(controls.pop("dt", seg.dt)),
            omega=controls.pop("omega", seg.omega),
            kick=controls.pop("kick", None),
            reset=controls.pop("reset", None),
            init=controls.pop("init", None),
        )
        if controls:
            raise TypeError(f"unknown controls: {', '.join(controls)}")
        _check(new)
        last = self.segments[-1]
        if last.step == self.step and last.kick is None and last.reset is None:
            self.segments[-1] = new  # nothing ran in it and it did nothing: replaced
        elif len(self.segments) >= MAX_SEGMENTS:
            from ..model import ConfigError

            raise ConfigError(
                f"segments: the run has {MAX_SEGMENTS} (the most a run may have); "
                "export it, or reload the page for a new run"
            )
        else:
            self.segments.append(new)
        self._enter(new)

    def _enter(self, seg: Segment) -> None:
        """What a segment does to the state at its start: a reset, then a kick."""
        if seg.reset is not None:
            self.state = None
            self.drawn = seg.reset
            self.init = seg.init
        if seg.kick is not None and self.state is not None:
            self.state = kicked(self.state, np.asarray(seg.kick))

    def advance(self, span: float, collect: bool = True) -> Frame:
        """Run on by ``span`` time units (whole steps), in windows of ``window``.

        ``collect=False`` records nothing (a replay: the labels and the state
        are the same bits, and memory does not grow with the steps).
        """
        seg = self.current
        n = max(1, round(span / seg.dt))
        target = self.step + n
        out = Frame([], [], [], [[] for _ in range(4)], [[] for _ in range(4)], self.last_gait)
        while self.step < target:
            _stop_if(self.stop)
            # Windows of the open segment, counted from its first step.
            wn = self._window_steps()
            block_start = seg.step + (self.step - seg.step) // wn * wn
            stop = min(target, block_start + wn, self.step + CALL_WORK)
            continued = self.state is not None
            since = self.time if continued else -math.inf
            sim = self._run(stop, block_start, record="all" if collect else "none")
            # A continued call records its first step again, and returns its
            # window's events from before it: shown already.
            if collect:
                self._collect(out, sim, skip=int(continued), since=since)
            if stop == block_start + wn:
                self.last_gait = _gait_dict(sim)
                w = seg.schedule()
                at = self.time_of(stop)
                self.last_gait["omega"] = w if isinstance(w, float) else float(w(at))
                self.labels.append((stop, self.last_gait["gait"]))
                self.gaits.append((stop, self.last_gait))
                out.gait = self.last_gait
        return out

    def _window_steps(self) -> int:
        return max(1, round(self.window / self.current.dt))

    def _run(self, stop: int, block_start: int, record: str = "all") -> Simulation:
        seg = self.current
        t_end = self.time_of(stop)
        start = self.step
        window = (stop - block_start) * seg.dt
        kw: dict[str, Any] = {
            "t_end": t_end,
            "dt": seg.dt,
            "method": seg.method,
            "seed": self.drawn,
            "window": window,
            "record": record,
        }
        if self.state is None:
            kw["init"] = "random" if self.init is None else self.init
            if start:
                kw["step0"] = start
                # After a change of dt the run's clock is not step * dt: a
                # reset starts on the run's own clock.
                t0 = self.time_of(start)
                if abs(t0 - start * seg.dt) > 1e-9 * max(1.0, t0):
                    kw["t0"] = t0
        else:
            # The controls' model: a change of them opens a segment (on purpose).
            kw["state"] = dataclasses.replace(self.state, model=seg.model())
        sim = simulate(seg.model(), seg.schedule(), throw=True, **kw)
        self.state = sim.state
        self.step = stop
        return sim

    def _collect(
        self, out: Frame, sim: Simulation, skip: int = 0, since: float = -math.inf
    ) -> None:
        out.t += sim.t[skip:].tolist()
        out.theta += sim.theta[skip:].tolist()
        out.mu += sim.mu[skip:].tolist()
        for i in range(4):
            td, lo = sim.touchdowns[i], sim.liftoffs[i]
            out.touchdowns[i] += td[td > since].tolist()
            out.liftoffs[i] += lo[lo > since].tolist()

    def to_dict(self) -> dict[str, Any]:
        """The run as JSON: enough for :func:`replay`."""
        return {
            "format": "gaitmodes-explore-1",
            "seed": self.seed,
            "window": self.window,
            "step": self.step,
            "segments": [s.to_dict() for s in self.segments],
        }


def _check(seg: Segment) -> None:
    """Refuse a segment the engine would refuse, before it replaces anything.

    A dt past a method's stability limit, noise with RK4, or ω too fast for dt.
    """
    from ..schedule import as_schedule
    from ..simulation import run_spec

    run_spec(
        method=seg.method,
        dt=seg.dt,
        t_end=seg.dt,
        window=None,
        record="none",
        record_every=1,
        capacity=None,
        seed=0,
        params=[seg.model()],
        schedules=[as_schedule(seg.schedule())],
    )


def _time_of(segments: list[Segment], step: int) -> float:
    t = 0.0
    for a, b in zip(segments, [*segments[1:], None], strict=True):
        end = step if b is None else min(step, b.step)
        if end > a.step:
            t += (end - a.step) * a.dt
        if b is None or b.step >= step:
            break
    return t


def _gait_dict(sim: Simulation) -> dict[str, Any]:
    g = sim.gait
    return {
        "gait": g.gait,
        "sequence": g.sequence,
        "duty_factor": list(g.duty_factor),
        "phase_lag": list(g.phase_lag),
        "stride_period": g.stride_period,
        "lock": list(g.lock),
        "window": list(g.window),
    }


def replay(run: dict[str, Any], upto: int | None = None, stop: Stop | None = None) -> Session:
    """Run a :meth:`Session.to_dict` again from its segments, to step ``upto`` (its end).

    Each segment is advanced in the same windows, recording nothing (memory
    does not grow with the steps); the labels and the state equal the
    original's bit for bit. ``stop`` is asked between engine calls.
    """
    segs = [Segment.from_dict(d) for d in run["segments"]]
    s = Session(seed=int(run["seed"]), window=float(run["window"]), segments=[segs[0]], stop=stop)
    end = int(run["step"] if upto is None else upto)
    for seg, nxt in zip(segs, [*segs[1:], None], strict=True):
        if seg is not segs[0]:
            s.segments.append(seg)
        s._enter(seg)  # the first too: a reset at step 0 (the page's start) draws its seed
        stop_at = end if nxt is None else min(end, nxt.step)
        if stop_at > s.step:
            s.advance((stop_at - s.step) * seg.dt, collect=False)
    return s


@dataclass
class Crowd:
    """``n`` trajectories from random starts, driven by a session's controls: its gait histogram.

    The crowd keeps the session's steps, clock and windows: it starts at
    the step shown (``start``) on the session's clock, runs with the open
    segment's controls up to the step shown, and its histogram is of the
    same windows the session's label is (counted from the open segment's
    first step; a crowd started inside one analyses the rest of it).
    """

    n: int
    start: int = 0
    """The session's step the crowd starts at."""
    start_time: float = 0.0
    """The session's time at ``start``."""
    seed: int = 1
    window: float = WINDOW
    state: RunState | None = None
    step: int = -1
    """The session's step the crowd has reached (``start`` until it runs)."""
    histogram: dict[str, int] = field(default_factory=dict)
    """The labels of the last window completed, counted."""
    histogram_window: tuple[float, float] | None = None
    """The time span ``(t0, t1)`` that :attr:`histogram` analysed (None before the first)."""
    stop: Stop | None = field(default=None, repr=False, compare=False)
    """Asked between engine calls (:class:`Cancelled` when it says so)."""

    def __post_init__(self) -> None:
        if self.step < 0:
            self.step = self.start

    @classmethod
    def beside(cls, session: Session | Player, n: int) -> Crowd:
        """A crowd of ``n`` started at the step ``session`` shows, with a seed of its own."""
        inner = session.session if isinstance(session, Player) else session
        step = session.shown if isinstance(session, Player) else session.step
        return cls(
            n,
            start=step,
            start_time=inner.time_of(step),
            seed=inner.drawn + 1,
            window=inner.window,
            stop=inner.stop,
        )

    def advance(self, session: Session | Player, span: float | None = None) -> None:
        """Run on to the step ``session`` shows, with its open segment's controls.

        ``span`` is ignored (kept for the callers of an earlier version): the
        crowd always catches up with the step shown.
        """
        from collections import Counter

        from ..simulation import ensemble

        inner = session.session if isinstance(session, Player) else session
        target = session.shown if isinstance(session, Player) else session.step
        seg = session.current
        wn = max(1, round(self.window / seg.dt))
        while self.step < target:
            _stop_if(self.stop)
            # The session's windows: counted from the open segment's first step.
            block = seg.step + (self.step - seg.step) // wn * wn
            stop = min(target, block + wn, self.step + max(1, CALL_WORK // self.n))
            # A crowd started inside a window analyses the rest of it.
            w_start = max(block, self.start)
            kw: dict[str, Any] = {
                "n": self.n,
                "t_end": self._time(inner, stop, seg.dt),
                "dt": seg.dt,
                "method": seg.method,
                "seed": self.seed,
                "window": (stop - w_start) * seg.dt,
                "keep": "all",
            }
            if self.state is None:
                kw["init"] = "random"
                kw["step0"] = self.start
                kw["t0"] = self.start_time
            else:
                kw["state"] = dataclasses.replace(self.state, model=seg.model())
            ens = ensemble(seg.model(), seg.schedule(), **kw)
            self.state, self.step = ens.state, stop
            if stop == block + wn:
                self.histogram = dict(Counter(str(x) for x in ens.labels))
                self.histogram_window = (
                    self._time(inner, w_start, seg.dt),
                    self._time(inner, stop, seg.dt),
                )

    def _time(self, session: Session, step: int, dt: float) -> float:
        """The time of ``step`` on the crowd's clock (the session's, to rounding)."""
        if self.state is None:
            return self.start_time + (step - self.start) * dt
        st = self.state
        if st.dt != dt:  # the engine starts a new clock at the state's step
            return st.time + (step - st.step) * dt
        return st.origin[1] + (step - st.origin[0]) * dt


def load(run: Any, stop: Stop | None = None, max_steps: int = MAX_REPLAY_STEPS) -> Session:
    """A run from its JSON (:meth:`Session.to_dict`), checked, then replayed to its end.

    Raises :class:`~gaitmodes.errors.ConfigError` naming what is wrong (a
    run of more than ``max_steps`` steps among it: the replay's work).
    """
    from ..model import ConfigError

    if not isinstance(run, dict) or run.get("format") != "gaitmodes-explore-1":
        raise ConfigError("run: allowed an export of the explorer (format 'gaitmodes-explore-1')")
    segs = run.get("segments")
    if not isinstance(segs, list) or not 1 <= len(segs) <= MAX_SEGMENTS:
        raise ConfigError(f"run.segments: allowed a list of 1 to {MAX_SEGMENTS} segments")
    try:
        parsed = [Segment.from_dict(d) for d in segs]
        for s in parsed:
            if s.method not in ("euler", "heun", "rk4") or not 0 < s.dt <= 0.1:
                raise ValueError("method or dt")
            _check(s)  # its model, its ω (knots included) and its step, as the engine checks
            if s.kick is not None and (len(s.kick) != 4 or not all(map(math.isfinite, s.kick))):
                raise ValueError("kick: 4 finite phase offsets")
            if s.init is not None and not (math.isfinite(s.init) and 0 <= s.init <= 2 * math.pi):
                raise ValueError("init: a phase in [0, 2π]")
            if s.reset is not None and not 0 <= s.reset < 2**63:
                raise ValueError("reset: a seed in [0, 2**63)")
        step = int(run["step"])
        seed = int(run["seed"])
        window = float(run["window"])
    except (
        AttributeError,
        KeyError,
        IndexError,
        TypeError,
        ValueError,
        OverflowError,
        ConfigError,
    ) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ConfigError(f"run: not a valid segment list ({why})") from None
    steps = [s.step for s in parsed]
    most = min(max_steps, MAX_REPLAY_STEPS)
    if steps[0] != 0 or steps != sorted(steps) or not steps[-1] <= step <= most:
        raise ConfigError(
            f"run.step = {step}: allowed segments in order from step 0, at most {most:.0f} "
            "steps (the server's work for one message)"
        )
    if not (0 <= seed < 2**63 and 0 < window <= 1e4):
        raise ConfigError("run: seed or window out of range")
    return replay(run, stop=stop)


LOOKAHEAD = 5.0
"""How far (time units) a :class:`Player` runs ahead of what it has shown."""


@dataclass
class _Mark:
    """A session's state at a step, to run on from again."""

    state: RunState | None
    step: int
    labels: int
    last_gait: dict[str, Any] | None
    drawn: int
    init: float | None


class Player:
    """A session shown frame by frame, run ahead in chunks of :data:`LOOKAHEAD`.

    An engine call costs a fixed ~0.5 ms however short, and a frame at the
    default speed asks for a third of a time unit. So the session runs ahead
    by a chunk, and frames are cut from it. A change of a control at the
    step shown runs the session again from the chunk's start to that step
    (the same bits: a run split anywhere is one run) and opens the next
    segment there; what had been run ahead is dropped. Its frames, labels
    and export equal those of a :class:`Session` advanced frame by frame.
    """

    def __init__(self, session: Session) -> None:
        self.session = session
        self.shown = session.step
        self.mark = self._mark()
        self._t: list[float] = []
        self._theta: list[list[float]] = []
        self._mu: list[list[float]] = []
        self._td: list[list[float]] = [[] for _ in range(4)]
        self._lo: list[list[float]] = [[] for _ in range(4)]
        self.last_gait = session.last_gait

    def _mark(self) -> _Mark:
        s = self.session
        return _Mark(s.state, s.step, len(s.labels), s.last_gait, s.drawn, s.init)

    @property
    def current(self) -> Segment:
        """The open segment."""
        return self.session.current

    @property
    def time(self) -> float:
        """The time shown."""
        return self.session.time_of(self.shown)

    @property
    def labels(self) -> list[tuple[int, str]]:
        """The labels of the windows completed by the step shown."""
        return [x for x in self.session.labels if x[0] <= self.shown]

    def advance(self, span: float) -> Frame:
        """Show ``span`` more time units (whole steps)."""
        s = self.session
        seg = s.current
        target = self.shown + max(1, round(span / seg.dt))
        while s.step < target:
            self.mark = self._mark()
            got = s.advance(max(LOOKAHEAD, (target - s.step) * seg.dt))
            self._t += got.t
            self._theta += got.theta
            self._mu += got.mu
            for i in range(4):
                self._td[i] += got.touchdowns[i]
                self._lo[i] += got.liftoffs[i]
        t_end = s.time_of(target)
        k = _upto(self._t, t_end)
        out = Frame(
            self._t[:k],
            self._theta[:k],
            self._mu[:k],
            [x[: _upto(x, t_end)] for x in self._td],
            [x[: _upto(x, t_end)] for x in self._lo],
            self.last_gait,
        )
        del self._t[:k], self._theta[:k], self._mu[:k]
        for i in range(4):
            del self._td[i][: len(out.touchdowns[i])]
            del self._lo[i][: len(out.liftoffs[i])]
        # The windows completed in (shown, target], scanned from the newest.
        new: list[dict[str, Any]] = []
        last = None
        for step, g in reversed(s.gaits):
            if step <= target and last is None:
                last = g
            if step <= self.shown:
                break
            if step <= target:
                new.append(g)
        out.windows = new[::-1]
        self.shown = target
        if last is not None:
            self.last_gait = out.gait = last
        return out

    def change(self, **controls: Any) -> None:
        """Open the next segment at the step shown (see :meth:`Session.change`)."""
        self._rewind()
        self.session.change(**controls)
        self.mark = self._mark()

    def skip(self, span: float) -> None:
        """Run on by ``span`` time units (whole steps) unseen: nothing is recorded or sent.

        The run's segments are unchanged (a replay runs the same steps), its
        labels are those of the windows passed.
        """
        self._rewind()
        s = self.session
        target = self.shown + max(1, round(span / s.current.dt))
        s.advance((target - s.step) * s.current.dt, collect=False)
        self.shown = s.step
        self.last_gait = s.last_gait
        self.mark = self._mark()

    def _rewind(self) -> None:
        """Back to the step shown: what had been run ahead is dropped."""
        s = self.session
        if s.step != self.shown:
            m = self.mark
            s.state, s.step, s.last_gait, s.drawn, s.init = (
                m.state,
                m.step,
                m.last_gait,
                m.drawn,
                m.init,
            )
            del s.labels[m.labels :]
            del s.gaits[m.labels :]
            if self.shown > s.step:
                s.advance((self.shown - s.step) * s.current.dt, collect=False)
        self._t, self._theta, self._mu = [], [], []
        self._td = [[] for _ in range(4)]
        self._lo = [[] for _ in range(4)]

    def to_dict(self) -> dict[str, Any]:
        """The run to the step shown (:meth:`Session.to_dict`)."""
        return {**self.session.to_dict(), "step": self.shown}


def _upto(times: list[float], t: float) -> int:
    """How many of the sorted ``times`` are at most ``t`` (to rounding)."""
    from bisect import bisect_right

    return bisect_right(times, t + 1e-9)
