"""``gaitmodes explore``: the live explorer in the browser."""

from __future__ import annotations

import ipaddress

import click

from ..checks import MissingExtra, refuse
from .app import main
from .options import COUNT

INSTALL = ".venv/bin/pip install 'gaitmodes[explore]'  (in a checkout: make install)"


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="the address to bind")
@click.option("--port", type=COUNT, default=8765, show_default=True)
@click.option("--no-browser", is_flag=True, help="do not open a browser")
def explore(host: str, port: int, no_browser: bool) -> None:
    """Serve the explorer's page (every asset from this package) and open it.

    Binds 127.0.0.1 unless --host says otherwise (a warning names any other
    address). Ctrl-C stops it cleanly (exit 130).
    """
    try:
        import uvicorn

        from ..explore.server import app
    except ImportError as exc:
        raise MissingExtra(
            f"the explorer needs the 'explore' extra ({exc.name}): {INSTALL}"
        ) from None
    if not 1 <= port <= 65535:
        raise refuse("port", port, "1 <= port <= 65535")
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
        ws_max_size=1 << 20,  # the transport's cap; the app answers anything over 64 kB
        lifespan="off",
    )
    server = uvicorn.Server(config)
    if not no_browser:
        import threading
        import webbrowser

        threading.Timer(0.5, lambda: webbrowser.open(url)).start()
    server.run()
    raise KeyboardInterrupt  # uvicorn returns only when a signal stopped it
