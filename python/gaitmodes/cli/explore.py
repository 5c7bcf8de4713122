"""``gaitmodes explore``: the live explorer in the browser."""

from __future__ import annotations

import ipaddress
from typing import Any

import click

from ..checks import MissingExtra, refuse
from . import terminal
from .app import main
from .options import COUNT, REAL

INSTALL = ".venv/bin/pip install 'gaitmodes[explore]'  (in a checkout: make install)"
BOUNDS = {
    "max_connections": 16,
    "max_message": 65_536,
    "max_rate": 100.0,
    "max_n": 4096,
    "max_span": 50.0,
}
"""Each limit's default, which is also the most it may be set to."""
SWITCH_INTERVAL = 0.001
"""Seconds between the GIL's hand-overs in the server (benches/explore_load.py)."""


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="the address to bind")
@click.option("--port", type=COUNT, default=8765, show_default=True)
@click.option("--no-browser", is_flag=True, help="do not open a browser")
@click.option("--max-connections", type=COUNT, default=16, show_default=True, help="at most 16")
@click.option(
    "--max-message", type=COUNT, default=65_536, show_default=True, help="bytes, 256 to 65536"
)
@click.option(
    "--max-rate", type=REAL, default=100.0, show_default=True, help="messages/s, at most 100"
)
@click.option(
    "--max-n", type=COUNT, default=4096, show_default=True, help="ensemble view, at most 4096"
)
@click.option(
    "--max-span",
    type=REAL,
    default=50.0,
    show_default=True,
    help="simulated time per advance (the speed's bound), at most 50",
)
def explore(
    host: str,
    port: int,
    no_browser: bool,
    max_connections: int,
    max_message: int,
    max_rate: float,
    max_n: int,
    max_span: float,
) -> None:
    """Serve the explorer's page (every asset from this package) and open it.

    Binds 127.0.0.1 unless --host says otherwise (a warning names any other
    address). Ctrl-C stops it cleanly (exit 130).
    """
    if not 1 <= port <= 65535:
        raise refuse("port", port, "1 <= port <= 65535")
    _check_port(host, port)
    given = {
        "max_connections": max_connections,
        "max_message": max_message,
        "max_rate": max_rate,
        "max_n": max_n,
        "max_span": max_span,
    }
    for name, value in given.items():
        top = BOUNDS[name]
        if name == "max_message" and not 256 <= value <= top:
            raise refuse(name, value, f"256 <= bytes <= {top}")
        if not 0 < value <= top:
            raise refuse(name, value, f"0 < value <= {top:g}")
    try:
        import uvicorn

        from ..explore.protocol import Limits
        from ..explore.server import make_app
    except ImportError as exc:
        raise MissingExtra(
            f"the explorer needs the 'explore' extra ({exc.name}): {INSTALL}"
        ) from None
    app = make_app(
        Limits(
            connections=max_connections,
            message_bytes=max_message,
            rate=max_rate,
            n=max_n,
            span=max_span,
        )
    )
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = host == "localhost"
    if not loopback:
        click.echo(
            f"warning: --host {host} is not a loopback address: anyone who can reach it can "
            "drive this machine's engine",
            err=True,
        )
    url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '::') else host}:{port}/"
    click.echo(f"gaitmodes explore at {url}  (Ctrl-C stops it)", err=True)
    config = uvicorn.Config(
        app,
        host=host,
        port=port,
        log_level="warning",
        ws="websockets-sansio",
        ws_max_size=1 << 20,  # the transport's cap; the app answers anything over its limit
        lifespan="off",
    )
    # The GIL handed over every millisecond (Python's default is 5): a page's
    # frame waits on heavier connections' Python for less.
    import sys

    sys.setswitchinterval(SWITCH_INTERVAL)
    server = _Server(config)
    if not no_browser:
        import threading
        import webbrowser

        threading.Timer(0.5, lambda: webbrowser.open(url)).start()
    server.run()
    raise KeyboardInterrupt  # uvicorn returns only when a signal stopped it


def _server_class() -> type:
    import uvicorn

    from ..explore.server import SHUTDOWN

    class Server(uvicorn.Server):
        """uvicorn's server whose signal also stops every connection's work at once."""

        def handle_exit(self, sig: int, frame: Any) -> None:
            import signal

            SHUTDOWN.set()
            if sig == signal.SIGTERM:
                terminal.note_terminated()
            # No wait for the connections' graceful close: their work is stopping.
            self.force_exit = True
            super().handle_exit(sig, frame)

    return Server


def _Server(config: Any) -> Any:
    return _server_class()(config)


def _check_port(host: str, port: int) -> None:
    """Refuse (exit 2) a port another process holds, before anything starts."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise refuse("--host", host, f"an address this machine has ({exc.strerror})") from None
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(addr)
        except OSError as exc:
            raise refuse(
                "--port",
                port,
                f"a free port ({exc.strerror}: another process holds {host}:{port}; "
                "choose another, 1024 to 65535)",
            ) from None
