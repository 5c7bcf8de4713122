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

import json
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
from .session import Crowd, Player, Session, load

__all__ = ["KICK", "STATIC", "app"]

STATIC = Path(__file__).parent / "static"
"""The page and its assets (package data)."""
KICK = (1.0, -0.5, 0.5, -1.0)
"""The pattern of a kick: each leg's phase offset (rad) per unit of its size."""


class _Bucket:
    """A token bucket: ``rate`` messages a second, bursts of as many."""

    def __init__(self, rate: float) -> None:
        self.rate, self.tokens, self.at = rate, rate, time.monotonic()

    def take(self) -> bool:
        now = time.monotonic()
        self.tokens = min(self.rate, self.tokens + (now - self.at) * self.rate)
        self.at = now
        if self.tokens < 1:
            return False
        self.tokens -= 1
        return True


class Connection:
    """One page's run: applies its messages and answers them."""

    def __init__(self, seed: int = 0, limits: Limits = LIMITS) -> None:
        self.session = Player(Session(seed=seed))
        self.crowd: Crowd | None = None
        self.limits = limits

    def handle(self, msg: Any) -> dict[str, Any]:
        """Apply one validated message; returns the reply."""
        s = self.session
        kind = msg.type
        if kind == "advance" and msg.span > self.limits.span:
            raise ValueError(f"advance.span = {msg.span}: allowed <= {self.limits.span:g}")
        if kind == "ensemble" and msg.n > self.limits.n:
            raise ValueError(f"ensemble.n = {msg.n}: allowed <= {self.limits.n}")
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
            s.change(omega=[[t0, msg.lo], [up, msg.hi], [down, msg.lo]])
            return {"type": "ok", "segments": len(s.session.segments), "ramp_end": down}
        if kind == "kick":
            s.change(kick=[msg.size * k for k in KICK])
            return {"type": "ok", "segments": len(s.session.segments)}
        if kind == "reset":
            s.change(reset=msg.seed, init=msg.init)
            return {"type": "ok", "segments": len(s.session.segments)}
        if kind == "ensemble":
            self.crowd = Crowd.beside(s, msg.n) if msg.n else None
            return {"type": "ok"}
        if kind == "load":
            self.session = Player(load(msg.run))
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
    from ..gait import GAITS
    from ..model import LEGS, MODES, PRESETS, Params
    from ..plot import GAIT_COLORS
    from ..simulation import METHODS

    return {
        "type": "hello",
        "gaits": list(GAITS),
        "colors": {g: _hex(GAIT_COLORS[g]) for g in GAITS},
        "legs": list(LEGS),
        "modes": list(MODES),
        "methods": list(METHODS),
        "presets": {name: Params.preset(name).model_dump() for name in PRESETS},
        "kick": list(KICK),
        "limits": limits.model_dump(),
    }


def make_app(limits: Limits = LIMITS) -> Starlette:
    """The explorer's app, with these limits."""
    open_now = {"n": 0}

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
        try:
            await websocket.accept()
            conn = Connection(limits=limits)
            bucket = _Bucket(limits.rate)
            await websocket.send_text(json.dumps(hello(limits)))
            while True:
                got = await websocket.receive()
                if got["type"] == "websocket.disconnect":
                    break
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
                    reply = await run_in_threadpool(conn.handle, msg)
                except (ValueError, ConfigError, IntegrationError) as exc:
                    reply = {"type": "error", "error": str(exc).splitlines()[0]}
                await websocket.send_text(json.dumps(reply))
        except WebSocketDisconnect:
            pass
        finally:
            open_now["n"] -= 1

    return Starlette(
        routes=[
            Route("/", index),
            WebSocketRoute("/ws", ws),
            Mount("/static", StaticFiles(directory=STATIC), name="static"),
        ]
    )


app = make_app()
