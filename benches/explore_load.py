"""The explorer under load: heavy clients at their limits, one that only watches, then Ctrl-C.

A server (``gaitmodes explore``) on loopback; ``--clients`` connections each
send the most expensive messages the limits allow, in turn: an advance of
the largest span with the largest ensemble (about 2·10⁷ trajectory-steps)
and the load of the longest run the work budget replays (2.5·10⁶ steps).
A further client only watches: it asks for a frame every 33 ms, as the
page does. After ``--seconds`` the server gets SIGINT.

Printed (and written with ``--write``): the server's largest RSS, the
watcher's frame gaps (median, 99th percentile, largest), the heavy
messages answered, and how long SIGINT took to end the server, with its
exit code. The brief's bounds: RSS under 1 GB, a frame at least every
200 ms, SIGINT within a second with exit 130.

    .venv/bin/python benches/explore_load.py               # 8 clients, 60 s
    .venv/bin/python benches/explore_load.py --seconds 5   # the test's short run
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import psutil
from websockets.sync.client import connect

GAITMODES = str(Path(sys.executable).parent / "gaitmodes")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(cond: Any, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise TimeoutError("the server did not come up")
        time.sleep(0.02)


def listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def client(port: int) -> Any:
    """A connection as the page makes it (its Origin); use it as a context manager."""
    return connect(
        f"ws://127.0.0.1:{port}/ws",
        origin=f"http://127.0.0.1:{port}",  # type: ignore[arg-type]
        max_size=None,
        open_timeout=30,
    )


def hello(ws: Any) -> None:
    assert json.loads(ws.recv())["type"] == "hello"


def heavy(port: int, stop: Any, done: Any, errors: Any) -> None:
    """The most expensive messages in turn, each waited for (in a process of its own:
    the watcher's timing is not held up by this one's decoding of megabyte frames)."""
    from gaitmodes.explore.server import SOLO
    from gaitmodes.explore.session import Session

    run = Session().to_dict()
    run["step"] = int(2.5e7 / SOLO)  # the longest run one message may replay
    load = json.dumps({"type": "load", "run": run})
    crowd = json.dumps({"type": "ensemble", "n": 4096})
    try:
        with client(port) as ws:
            hello(ws)
            ws.send(crowd)
            ws.recv()
            k = 0
            while not stop.is_set():
                ws.send(load if k % 2 else json.dumps({"type": "advance", "span": 50}))
                reply = json.loads(ws.recv())
                if reply["type"] == "error":
                    errors.put(reply["error"])
                if k % 2:  # a load drops the ensemble: ask for it again
                    ws.send(crowd)
                    ws.recv()
                with done.get_lock():
                    done.value += 1
                k += 1
    except Exception as exc:  # the server's Ctrl-C closes the connection
        if not stop.is_set():
            errors.put(f"{type(exc).__name__}: {exc}")


def watcher(port: int, stop: threading.Event, times: list[float], errors: list[str]) -> None:
    """A frame every 33 ms, as the page asks for them."""
    try:
        with client(port) as ws:
            hello(ws)
            while not stop.is_set():
                t0 = time.monotonic()
                ws.send(json.dumps({"type": "advance", "span": 0.33}))
                reply = json.loads(ws.recv())
                if reply["type"] == "frame":
                    times.append(time.monotonic())
                else:
                    errors.append(f"watcher: {reply}")
                time.sleep(max(0.0, 0.033 - (time.monotonic() - t0)))
    except Exception as exc:
        if not stop.is_set():
            errors.append(f"watcher: {type(exc).__name__}: {exc}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--write", type=Path, help="write the figures as JSON")
    # A test on a loaded machine waits on what it checks, not on a time: at least
    # --seconds, and on until this many heavy messages and watcher frames came
    # back (at most --max-seconds).
    ap.add_argument("--min-heavy", type=int, default=0)
    ap.add_argument("--min-frames", type=int, default=0)
    ap.add_argument("--max-seconds", type=float, default=600.0)
    a = ap.parse_args()
    port = free_port()
    server = subprocess.Popen(
        [GAITMODES, "explore", "--no-browser", "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for(lambda: listening(port))
    proc = psutil.Process(server.pid)
    ctx = mp.get_context("fork")
    stop, done, queue = ctx.Event(), ctx.Value("i", 0), ctx.Queue()
    errors: list[str] = []
    frames: list[float] = []
    heavies = [
        ctx.Process(target=heavy, args=(port, stop, done, queue), daemon=True)
        for _ in range(a.clients)
    ]
    for p in heavies:
        p.start()
    watching = threading.Thread(target=watcher, args=(port, stop, frames, errors), daemon=True)
    watching.start()
    rss = 0
    start = time.monotonic()
    t_end, t_cap = start + a.seconds, start + max(a.seconds, a.max_seconds)

    def more() -> bool:
        now = time.monotonic()
        short = done.value < a.min_heavy or len(frames) < a.min_frames
        return now < t_end or (short and now < t_cap)

    while more():
        rss = max(rss, proc.memory_info().rss)
        time.sleep(0.05)
    t0 = time.monotonic()
    stop.set()  # what the clients see from here on is the server stopping
    server.send_signal(signal.SIGINT)
    rc = server.wait(timeout=60)
    took = time.monotonic() - t0
    for p in heavies:
        p.join(timeout=10)
    while not queue.empty():
        errors.append(queue.get())
    err = server.stderr.read() if server.stderr else ""
    # The watcher's gaps while the heavy clients were at work (after its first frame).
    gaps = [b - a_ for a_, b in itertools.pairwise(frames) if b <= t0]
    out = {
        "clients": a.clients,
        "seconds": round(t0 - start, 1),
        "rss_max_mb": round(rss / 2**20, 1),
        "watcher_frames": len(gaps) + 1 if frames else 0,
        "gap_median_ms": round(1e3 * statistics.median(gaps), 1) if gaps else None,
        "gap_p99_ms": round(1e3 * sorted(gaps)[int(0.99 * (len(gaps) - 1))], 1) if gaps else None,
        "gap_max_ms": round(1e3 * max(gaps), 1) if gaps else None,
        "heavy_messages": done.value,
        "errors": sorted(set(errors))[:5],
        "sigint_exit_s": round(took, 3),
        "exit_code": rc,
        "server_stderr": err.strip().splitlines()[-3:],
    }
    print(json.dumps(out, indent=1))
    if a.write:
        a.write.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
