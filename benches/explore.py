"""The explorer's speed: the engine behind one view, the ensemble view, and the page's frame rate.

    python benches/explore.py [--write benches/RESULTS.md]

- One trajectory: the page asks, each frame, for speed × frame time of
  simulated time (default speed 20 time units a second, rk4, dt 0.01). The
  cost of one such advance (the engine call, the recording, the frame's
  data) is timed; its ratio to the frame's simulated time is how much
  faster than real time the engine runs the view.
- The ensemble view: 256 trajectories, each advanced by one stride (ω = 1.5:
  2π/1.5) per update; updates a second.
- A change of ω: the time from sending ``set`` to the frame that has the new
  ω, over a real WebSocket (it is the next frame by construction).
- The page in headless Chromium (Debian's, through Playwright): frames a
  second with the default view, and with the ensemble of 256 on.
Medians of repeated runs; these machines are noisy.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from orbit import median_time
from tables import append

from gaitmodes.explore.session import Crowd, Player, Session


def engine_lines() -> list[str]:
    s = Player(Session(seed=1))  # as the server runs a view: ahead, in chunks
    s.change(omega=1.5)
    s.advance(100)
    span = 20 / 60  # default speed, 60 frames a second
    one = median_time(lambda: s.advance(span), 600)
    t = time.perf_counter()
    for _ in range(600):
        s.advance(span)
    mean = (time.perf_counter() - t) / 600
    crowd = Crowd(256, seed=2)
    stride = 2 * math.pi / 1.5
    crowd.advance(s, 60)

    def update() -> None:  # the run shown goes on by a stride, the crowd catches up
        s.advance(stride)
        crowd.advance(s)

    upd = median_time(update, 30)
    return [
        f"| one trajectory, one frame ({span:.3f} time units, rk4), median | {one * 1e3:.3f} ms | "
        f"(most frames are cut from the chunk run ahead) |",
        f"| one trajectory, one frame, mean (a chunk of 5 time units every 15 frames) | {mean * 1e3:.3f} ms | "
        f"{span / mean:,.0f}× real time (the page asks for 20 a second: {span / mean / 20:,.0f}× headroom) |",
        f"| 256 trajectories, one stride each ({stride:.2f} time units) | {upd * 1e3:.1f} ms | "
        f"{1 / upd:,.0f} updates a second (goal ≥ 10) |",
    ]


def serve():
    with socket.socket() as sk:
        sk.bind(("127.0.0.1", 0))
        port = sk.getsockname()[1]
    exe = Path(sys.executable).with_name("gaitmodes")
    proc = subprocess.Popen(
        [str(exe), "explore", "--no-browser", "--port", str(port)], stderr=subprocess.DEVNULL
    )
    for _ in range(100):
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.1).close()
            break
        except OSError:
            time.sleep(0.1)
    return proc, port


def omega_lines(port: int) -> list[str]:
    from websockets.sync.client import connect

    lat = []
    with connect(f"ws://127.0.0.1:{port}/ws", origin=f"http://127.0.0.1:{port}") as ws:
        json.loads(ws.recv())
        for k in range(40):
            w = 1.0 + 0.01 * k
            t = time.perf_counter()
            ws.send(json.dumps({"type": "set", "omega": w}))
            ws.send(json.dumps({"type": "advance", "span": 0.33}))
            json.loads(ws.recv())
            frame = json.loads(ws.recv())
            lat.append(time.perf_counter() - t)
            assert frame["omega"] == w  # the next frame has it
    return [
        f"| a change of ω, to the next frame (over the WebSocket) | {statistics.median(lat) * 1e3:.2f} ms | "
        "the next frame, every time |"
    ]


def page_lines(port: int) -> list[str]:
    chromium = shutil.which("chromium")
    if chromium is None:
        return ["| the page in headless Chromium | – | no Chromium here |"]
    from playwright.sync_api import sync_playwright

    out = []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        for name, n in (("the default view", 0), ("with the ensemble of 256", 256)):
            rates: list[float] = []
            draws: list[float] = []
            for _ in range(3):
                page = b.new_page()
                page.goto(f"http://127.0.0.1:{port}/")
                page.wait_for_function("window.gaitmodes.frames > 10")
                if n:
                    page.evaluate(f"send({{type: 'ensemble', n: {n}}})")
                page.wait_for_timeout(1000)
                f0, t0 = page.evaluate("[window.gaitmodes.frames, performance.now()]")
                page.wait_for_timeout(3000)
                f1, t1 = page.evaluate("[window.gaitmodes.frames, performance.now()]")
                rates.append((f1 - f0) / ((t1 - t0) / 1000))
                draws += page.evaluate("window.gaitmodes.drawMs")
                page.close()
            draws.sort()
            out.append(
                f"| the page in headless Chromium, {name} | {statistics.median(rates):.0f} fps; "
                f"drawing all six panels {statistics.median(draws):.2f} ms a frame (p95 "
                f"{draws[int(0.95 * len(draws))]:.2f} ms) | goal 60 fps: drawing < 16 ms "
                "(the test's floor: 2 fps) |"
            )
        b.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", type=Path, help="append the table to this Markdown file")
    a = ap.parse_args()
    lines = [
        "",
        "## The explorer (`python benches/explore.py`)",
        "",
        "Medians; the server and the browser share this 2-core machine.",
        "",
        "| what | time | so |",
        "| --- | ---: | --- |",
    ]
    lines += engine_lines()
    proc, port = serve()
    try:
        lines += omega_lines(port)
        lines += page_lines(port)
    finally:
        proc.send_signal(2)
        proc.wait(timeout=5)
    for line in lines:
        print(line)
    append(a.write, lines)


if __name__ == "__main__":
    main()
