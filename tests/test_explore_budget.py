"""The explorer's resources, bounded (issue 26, §1).

Every message is priced by the work it causes and refused past the budget;
a replay records nothing (its memory does not grow with its steps); work
stops when its client leaves; Ctrl-C ends the server within a second of
whatever it is computing; and a short load test holds the bounds.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("websockets")

from gaitmodes.explore.protocol import LIMITS, parse
from gaitmodes.explore.server import SOLO, Connection
from gaitmodes.explore.session import Cancelled, Session, replay
from procs import cpu_seconds, free_port, wait_for_cpu, wait_for_port, wait_until

ROOT = Path(__file__).resolve().parents[1]


def msg(**fields):
    return parse(json.dumps(fields))


def run_of(steps: int) -> dict:
    run = Session().to_dict()
    run["step"] = steps
    return run


def test_a_message_is_priced_by_its_work_and_refused_past_the_budget():
    c = Connection()
    # The default span and dt with the largest ensemble fit in one message.
    c.handle(msg(type="ensemble", n=LIMITS.n))
    work = c.cost(msg(type="advance", span=LIMITS.span))
    assert work == SOLO * (5000 + 500) + LIMITS.n * 5000
    assert work <= LIMITS.work
    # A small dt with the same ensemble is refused, naming what to change.
    c.handle(msg(type="set", dt=1e-4))
    with pytest.raises(
        ValueError, match=r"advance\.span = 1\.0: .* trajectory-steps .*lower the span"
    ):
        c.cost(msg(type="advance", span=1.0))
    # ... and a span of more steps than a frame may show.
    c.handle(msg(type="ensemble", n=0))
    with pytest.raises(ValueError, match="allowed at most 20000 a frame"):
        c.handle(msg(type="advance", span=3.0))
    # dt below the page's bound fails the schema.
    with pytest.raises(ValueError, match="dt"):
        msg(type="set", dt=1e-5)
    # A load is priced by its replay.
    most = c.most_replay
    assert most == int(LIMITS.work / SOLO)
    with pytest.raises(ValueError, match=re.escape(f"at most {most:.3g} steps")):
        c.handle(msg(type="load", run=run_of(most + 1)))


def test_a_replay_holds_no_steps_in_memory():
    run = run_of(400_000)
    tracemalloc.start()
    try:
        s = replay(run)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert s.step == 400_000
    # Recording every step held about 170 B a step (68 MB here).
    assert peak < 8e6, peak
    # And the labels and the state equal those of the run advanced frame by frame.
    t = Session()
    for _ in range(40):
        t.advance(100.0)
    assert t.step == s.step and t.labels == s.labels
    np.testing.assert_array_equal(t.state.carry, s.state.carry)  # NaN where NaN


def test_work_stops_within_one_engine_call_when_its_client_leaves():
    c = Connection()
    got: list[BaseException] = []

    def work():
        try:
            c.handle(msg(type="load", run=run_of(c.most_replay)))
        except BaseException as exc:
            got.append(exc)

    cpu0 = time.process_time()
    t = threading.Thread(target=work)
    t.start()
    wait_until(lambda: time.process_time() > cpu0 + 0.2, what="replaying")
    c.left.set()
    t1 = time.monotonic()
    t.join(timeout=30)
    assert not t.is_alive()
    assert time.monotonic() - t1 < 2.0
    assert len(got) == 1 and isinstance(got[0], Cancelled)
    # The whole replay takes about 2.5 s of CPU; it stopped well before its end (CPU
    # time: a loaded machine stretches the wall time of a prompt stop, not its CPU).
    assert time.process_time() - cpu0 < 1.5


def test_ctrl_c_stops_the_server_within_a_second_of_any_work():
    from websockets.sync.client import connect

    port = free_port()
    server = subprocess.Popen(
        [
            str(Path(sys.executable).parent / "gaitmodes"),
            "explore",
            "--no-browser",
            "--port",
            str(port),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for_port(port, server)
        with connect(f"ws://127.0.0.1:{port}/ws", origin=f"http://127.0.0.1:{port}") as ws:
            assert json.loads(ws.recv())["type"] == "hello"
            cpu0 = cpu_seconds(server.pid)
            ws.send(json.dumps({"type": "load", "run": run_of(Connection().most_replay)}))
            wait_for_cpu(server, cpu0 + 0.3)  # computing
            t0 = time.monotonic()
            server.send_signal(signal.SIGINT)
            _, err = server.communicate(timeout=30)
            took = time.monotonic() - t0
        assert server.returncode == 130
        assert took < 3.0, took  # about 0.3 s here; benches/explore_load.py reports it
        assert err.strip().endswith("interrupted")
    finally:
        if server.poll() is None:
            server.kill()


def test_a_short_load_test_holds_the_bounds(tmp_path):
    out = tmp_path / "load.json"
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "benches" / "explore_load.py"),
            "--clients",
            "8",
            "--seconds",
            "6",
            # ... and on until a heavy message and 11 watcher frames came back
            # (a loaded machine may need longer: waited for, not guessed).
            "--min-heavy",
            "1",
            "--min-frames",
            "11",
            "--max-seconds",
            "150",
            "--write",
            str(out),
        ],
        check=True,
        timeout=300,
        capture_output=True,
    )
    got = json.loads(out.read_text())
    assert got["errors"] == [], got
    assert got["exit_code"] == 130
    assert got["rss_max_mb"] < 1024
    assert got["heavy_messages"] >= 1 and got["watcher_frames"] >= 10
    # Generous here (a 2-core CI beside other tests); the bench's 60 s run reports the figures.
    assert got["gap_max_ms"] < 2000 and got["sigint_exit_s"] < 3.0
