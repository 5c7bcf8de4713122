"""The explorer's server: the page and its assets, and one WebSocket per view.

Starlette serves the page (``static/``, package data: nothing from a CDN)
and the WebSocket ``/ws``; uvicorn runs it. Each connection has its own
:class:`~gaitmodes.explore.session.Session` (and, when asked, a
:class:`~gaitmodes.explore.session.Crowd`), advanced by the native engine
on a worker thread so that other connections keep their stream.

Safe by default: the WebSocket's Origin must be the page's own, at most
:attr:`Limits.connections` are open, a message over
:attr:`Limits.message_bytes` or beyond :attr:`Limits.rate` a second gets an
error back (and is dropped), and every message is validated
(:mod:`gaitmodes.explore.protocol`).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import threading
import time
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.responses import FileResponse
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import ConfigError, IntegrationError
from ..jsonable import json_ready
from .protocol import LIMITS, Limits, parse
from .session import LOOKAHEAD, Cancelled, Crowd, Player, Session, load

__all__ = ["KICK", "SHUTDOWN", "STATIC", "Connection", "app", "make_app"]

STATIC = Path(__file__).parent / "static"
"""The page and its assets (package data)."""
KICK = (1.0, -0.5, 0.5, -1.0)
"""The pattern of a kick: each leg's phase offset (rad) per unit of its size."""


class _Bucket:
    """A token bucket: ``rate`` tokens a second, bursts of ``size`` (default: as many)."""

    def __init__(self, rate: float, size: float | None = None) -> None:
        self.rate = rate
        self.size = rate if size is None else size
        self.tokens, self.at = self.size, time.monotonic()

    def _refill(self) -> None:
        now = time.monotonic()
        self.tokens = min(self.size, self.tokens + (now - self.at) * self.rate)
        self.at = now

    def take(self) -> bool:
        """Take one token if there is one."""
        self._refill()
        if self.tokens < 1:
            return False
        self.tokens -= 1
        return True

    def wait_for(self, amount: float) -> float:
        """Take ``amount`` now (the bucket may go into debt): the seconds to wait first."""
        self._refill()
        self.tokens -= amount
        return max(0.0, -self.tokens / self.rate)


SOLO = 10.0
"""The work of one step of the run shown, in trajectory-steps of an ensemble: a lone
trajectory is integrated alone, window by window, with the engine's fixed cost of a
call and the window's analysis (about 1 µs a step against 0.1 µs a trajectory-step of
a 4096-ensemble on two cores; benches/explore_load.py)."""
HEAVY = 1e6
"""Messages of more work than this wait for one of :data:`CORES` places to run: the
light ones (a page that only watches) never wait behind them."""
CORES = max(1, os.cpu_count() or 1)
"""Heavy messages computing at once, server-wide."""

SHUTDOWN = threading.Event()
"""Set when the server is told to stop (Ctrl-C, SIGTERM): every connection's work stops."""


class Connection:
    """One page's run: applies its messages and answers them.

    Each message is bounded by the work it causes (:meth:`cost`, at most
    :attr:`Limits.work` trajectory-steps), and the work of a message stops
    between two engine calls once :attr:`left` is set (its client went
    away) or :data:`SHUTDOWN` is.
    """

    def __init__(self, seed: int = 0, limits: Limits = LIMITS) -> None:
        self.left = threading.Event()
        self.session = Player(Session(seed=seed, stop=self.stopped))
        self.crowd: Crowd | None = None
        self.limits = limits

    def stopped(self) -> bool:
        """Whether this connection's work is to stop."""
        return self.left.is_set() or SHUTDOWN.is_set()

    def cost(self, msg: Any) -> float:
        """The trajectory-steps ``msg`` will cause; raises ``ValueError`` past the limits."""
        lim = self.limits
        kind = msg.type
        if kind == "advance":
            if msg.span > lim.span:
                raise ValueError(f"advance.span = {msg.span}: allowed <= {lim.span:g}")
            dt = self.session.current.dt
            steps = max(1, round(msg.span / dt))
            if steps > lim.frame_steps:
                raise ValueError(
                    f"advance.span = {msg.span}: {steps} steps at dt = {dt:g}; allowed at most "
                    f"{lim.frame_steps} a frame (span <= {lim.frame_steps * dt:.3g}; or raise dt)"
                )
            n = 0 if self.crowd is None else self.crowd.n
            # The run shown runs ahead of what it shows by a chunk at most;
            # the ensemble catches up with the step shown.
            work = SOLO * (steps + round(LOOKAHEAD / dt))
            if self.crowd is not None:
                work += n * (steps + self.session.shown - self.crowd.step)
            if work > lim.work:
                raise ValueError(
                    f"advance.span = {msg.span}: {work:.3g} trajectory-steps (dt = {dt:g}, an "
                    f"ensemble of {n}); allowed at most {lim.work:.3g} a message: lower the "
                    "span or the ensemble's N, or raise dt"
                )
            return work
        if kind == "ensemble" and msg.n > lim.n:
            raise ValueError(f"ensemble.n = {msg.n}: allowed <= {lim.n}")
        if kind == "load":
            step = msg.run.get("step")
            if not isinstance(step, (int, float)) or isinstance(step, bool):
                return 0.0  # refused by the load's own checks
            if SOLO * step > lim.work:
                raise ValueError(
                    f"load.run.step = {step:g}: allowed a run of at most {self.most_replay:.3g} "
                    "steps (its replay is the message's work)"
                )
            return SOLO * float(step)
        if kind == "skip":
            dt = self.session.current.dt
            steps = max(1, round(msg.span / dt))
            work = SOLO * (steps + round(LOOKAHEAD / dt))
            if work > lim.work:
                raise ValueError(
                    f"skip.span = {msg.span:g}: {steps} steps at dt = {dt:g}; allowed at most "
                    f"{lim.work / SOLO:.3g} a message (span <= {lim.work / SOLO * dt:.3g}; "
                    "or raise dt)"
                )
            return work
        if kind in ("set", "kick", "reset", "ramp"):
            # A change at the step shown runs the session again from its chunk's start.
            return SOLO * round(LOOKAHEAD / self.session.current.dt)
        return 0.0

    def _restart_crowd(self) -> None:
        """The ensemble view starts again beside the step shown (after a reset or a skip)."""
        if self.crowd is not None:
            self.crowd = Crowd.beside(self.session, self.crowd.n)

    @property
    def most_replay(self) -> int:
        """The most steps a loaded run may have (its replay within one message's work)."""
        return int(self.limits.work / SOLO)

    def answer(self, msg: Any) -> str:
        """:meth:`handle`'s reply as the JSON text sent."""
        return json.dumps(self.handle(msg))

    def handle(self, msg: Any) -> dict[str, Any]:
        """Apply one validated message (:meth:`cost` checked first); returns the reply."""
        self.cost(msg)
        s = self.session
        kind = msg.type
        if kind == "advance":
            frame = s.advance(msg.span)
            crowd_error = None
            if self.crowd is not None:
                try:
                    self.crowd.advance(s)
                except (ConfigError, IntegrationError, ValueError, MemoryError) as exc:
                    # The run shown goes on; the ensemble view stops and says so.
                    _log(f"the ensemble view stopped: {type(exc).__name__}: {exc}")
                    crowd_error = (
                        f"the ensemble view (N = {self.crowd.n}) stopped: it could not follow "
                        "the run (a bug: please report it with the exported run); "
                        "set N again to restart it"
                    )
                    self.crowd = None
            seg = s.current
            omega = seg.schedule()
            return json_ready(
                {
                    "type": "frame",
                    "time": s.time,
                    "step": s.shown,
                    "omega": omega if isinstance(omega, float) else omega(s.time),
                    "t": frame.t,
                    "theta": frame.theta,
                    "mu": frame.mu,
                    "touchdowns": frame.touchdowns,
                    "liftoffs": frame.liftoffs,
                    "gait": frame.gait,
                    "windows": frame.windows,
                    "ensemble": None if self.crowd is None else self.crowd.histogram,
                    "ensemble_window": None if self.crowd is None else self.crowd.histogram_window,
                    "error": crowd_error,
                    "segments": len(s.session.segments),
                }
            )
        if kind == "set":
            controls: dict[str, Any] = {}
            if msg.omega is not None:
                controls["omega"] = msg.omega
            if msg.preset is not None:
                controls["preset"] = msg.preset
            params = dict(msg.params or {})
            if msg.sigma is not None:
                params["sigma"] = msg.sigma
            if msg.coupling is not None:
                params["n"] = msg.coupling
            if params:
                controls["params"] = params
            if msg.method is not None:
                controls["method"] = msg.method
            if msg.dt is not None:
                controls["dt"] = msg.dt
            s.change(**controls)
            return {"type": "ok", "segments": len(s.session.segments)}
        if kind == "ramp":
            t0 = s.time
            up = t0 + (msg.hi - msg.lo) / msg.rate
            down = up + (msg.hi - msg.lo) / msg.rate
            start: dict[str, Any] = {}
            if msg.seed is not None:
                start = {"reset": msg.seed, "init": msg.init}
            s.change(omega=[[t0, msg.lo], [up, msg.hi], [down, msg.lo]], **start)
            self._restart_crowd()
            return {
                "type": "ok",
                "segments": len(s.session.segments),
                "ramp": [t0, up, down],
                "time": t0,
            }
        if kind == "skip":
            s.skip(msg.span)
            self._restart_crowd()
            # The last window passed: the page's label until the next frame.
            return json_ready(
                {
                    "type": "ok",
                    "segments": len(s.session.segments),
                    "time": s.time,
                    "gait": s.last_gait,
                }
            )
        if kind == "kick":
            s.change(kick=[msg.size * k for k in KICK])
            return {"type": "ok", "segments": len(s.session.segments)}
        if kind == "reset":
            s.change(reset=msg.seed, init=msg.init)
            self._restart_crowd()
            return {"type": "ok", "segments": len(s.session.segments), "time": s.time}
        if kind == "ensemble":
            self.crowd = Crowd.beside(s, msg.n) if msg.n else None
            return {"type": "ok"}
        if kind == "load":
            self.session = Player(load(msg.run, stop=self.stopped, max_steps=self.most_replay))
            self.crowd = None
            return {"type": "ok", "segments": len(msg.run["segments"]), "step": self.session.shown}
        if kind == "export":
            return {"type": "run", "id": msg.id, "run": json_ready(s.to_dict())}
        raise AssertionError(kind)  # pragma: no cover - the schema knows every type


def _log(line: str) -> None:
    """One line on the server's stderr (where its user started it)."""
    import sys

    print(f"gaitmodes explore: {line}", file=sys.stderr, flush=True)


def _hex(rgb: tuple[float, float, float]) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in rgb)


def hello(limits: Limits) -> dict[str, Any]:
    """The first message of a connection: the vocabularies and settings the page draws with.

    Gait names and colours, legs, modes, the presets' parameters and
    couplings, the methods and the limits: one source, the package's own.
    """
    from matplotlib.colors import to_rgb

    from ..gait import GAITS
    from ..model import LEGS, MEANINGS, MODES, PRESETS, SYMBOLS, Params
    from ..plot import (
        GAIT_COLORS,
        LEG_MARKERS,
        MODE_COLORS,
        MODE_WIDTHS,
        STANCE_COLOR,
        SWING_COLOR,
    )
    from ..ramps import OMEGA_RANGE, PAPER_INIT, PAPER_RATE
    from ..reproduce.stages import CONFIGS, PAPER_READ, Plan
    from ..simulation import METHODS
    from .protocol import SKIP_SPAN

    plan = Plan.full()

    return {
        "type": "hello",
        "gaits": list(GAITS),
        # Every colour the page draws with: the report's own (gaitmodes.plot).
        "colors": {g: _hex(GAIT_COLORS[g]) for g in GAITS},
        "mode_colors": {m: _hex(to_rgb(MODE_COLORS[m])) for m in MODES},
        "leg_markers": {leg: LEG_MARKERS[leg] for leg in LEGS},
        # The traces' widths (μ_P widest, drawn first): the report's.
        "mode_widths": [max(1.2, w * 0.8) for w in MODE_WIDTHS],
        "stance_color": _hex(STANCE_COLOR),
        "swing_color": _hex(SWING_COLOR),
        "legs": list(LEGS),
        "modes": list(MODES),
        "methods": list(METHODS),
        "presets": {name: Params.preset(name).model_dump() for name in PRESETS},
        "kick": list(KICK),
        "symbols": dict(SYMBOLS),
        "meanings": dict(MEANINGS),
        # The paper's cases (Fig. 1c–h), run as the report runs them.
        "figure1": [
            {
                "panel": panel,
                "preset": preset,
                "omega": omega,
                "gait": gait,
                "read": list(PAPER_READ),
                "method": plan.method,
                "dt": plan.dt,
                "sigma": 0.0,
            }
            for preset, omega, gait, panel in CONFIGS
        ],
        # The paper's ramp (Fig. 1i–j): from every leg at 3π/2, at 10⁻⁴ a time unit.
        "ramp": {
            "lo": OMEGA_RANGE[0],
            "hi": OMEGA_RANGE[1],
            "paper_rate": PAPER_RATE,
            "init": PAPER_INIT,
            "sigma": plan.sweep_sigma,
            "method": plan.method,
            "dt": plan.dt,
        },
        "skip_span": SKIP_SPAN,
        "limits": limits.model_dump(),
    }


def make_app(limits: Limits = LIMITS) -> Starlette:
    """The explorer's app, with these limits."""
    open_now = {"n": 0}
    places: dict[Any, asyncio.Semaphore] = {}

    def heavy() -> asyncio.Semaphore:
        """The places of heavy work (one set per event loop: a test may run several)."""
        loop = asyncio.get_running_loop()
        if loop not in places:
            places[loop] = asyncio.Semaphore(CORES)
        return places[loop]

    async def index(request: Any) -> FileResponse:
        return FileResponse(STATIC / "index.html")

    async def ws(websocket: WebSocket) -> None:
        origin = websocket.headers.get("origin")
        host = websocket.headers.get("host")
        if origin is None or host is None or origin not in (f"http://{host}", f"https://{host}"):
            await websocket.close(code=1008)  # not the page's own origin
            return
        if open_now["n"] >= limits.connections:
            await websocket.close(code=1013)  # try again later
            return
        open_now["n"] += 1
        listen: asyncio.Future[Any] | None = None
        conn = Connection(limits=limits)
        try:
            await websocket.accept()
            bucket = _Bucket(limits.rate)
            work = _Bucket(limits.work_rate, limits.work)
            await websocket.send_text(json.dumps(hello(limits)))
            listen = asyncio.ensure_future(websocket.receive())
            while True:
                got = await listen
                if got["type"] == "websocket.disconnect":
                    break
                # Listening on while the message's work runs: a client that
                # leaves stops it (between two engine calls).
                listen = asyncio.ensure_future(websocket.receive())
                data = got.get("text") if got.get("text") is not None else got.get("bytes")
                if data is None:
                    continue
                if len(data) > limits.message_bytes:
                    await websocket.send_json(
                        {"type": "error", "error": f"message over {limits.message_bytes} bytes"}
                    )
                    continue
                if not bucket.take():
                    await websocket.send_json(
                        {"type": "error", "error": f"over {limits.rate:g} messages a second"}
                    )
                    continue
                try:
                    msg = parse(data)
                    cost = conn.cost(msg)
                    # Over its work a second, a connection's messages wait (its
                    # bucket refills at work_rate); the message's own work is
                    # bounded by limits.work.
                    await asyncio.sleep(work.wait_for(cost))
                    async with heavy() if cost > HEAVY else contextlib.nullcontext():
                        # The reply is serialised on the worker thread too: a
                        # frame of 5000 steps is tens of ms of json.dumps that
                        # would hold up every other connection's frames.
                        job = asyncio.ensure_future(run_in_threadpool(conn.answer, msg))
                        await asyncio.wait({job, listen}, return_when=asyncio.FIRST_COMPLETED)
                        if listen.done() and listen.result()["type"] == "websocket.disconnect":
                            conn.left.set()
                        reply = await job
                except Cancelled:
                    break
                except (ValueError, ConfigError, IntegrationError) as exc:
                    reply = json.dumps({"type": "error", "error": str(exc).splitlines()[0]})
                await websocket.send_text(reply)
        except WebSocketDisconnect:
            pass
        finally:
            conn.left.set()
            if listen is not None and not listen.done():
                listen.cancel()
            open_now["n"] -= 1

    return Starlette(
        routes=[
            Route("/", index),
            WebSocketRoute("/ws", ws),
            Mount("/static", StaticFiles(directory=STATIC), name="static"),
        ]
    )


app = make_app()
"""The explorer with the default limits (``uvicorn gaitmodes.explore.server:app``)."""
