"""The explorer: its run replays bit for bit, its server is safe by default."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gaitmodes.explore.session import Session, load, replay

starlette = pytest.importorskip("starlette", reason="the 'explore' extra is not installed")

from starlette.testclient import TestClient  # noqa: E402

from gaitmodes.explore.protocol import Limits  # noqa: E402
from gaitmodes.explore.server import make_app  # noqa: E402


def same_state(a: Session, b: Session) -> bool:
    return a.step == b.step and np.array_equal(a.state.carry, b.state.carry, equal_nan=True)


def test_a_run_of_many_segments_replays_bit_for_bit() -> None:
    s = Session(seed=3, window=30.0)
    s.advance(37.5)
    s.change(omega=1.5)
    s.advance(12.0)
    s.advance(50.01)
    s.change(kick=[0.3, -0.2, 0.0, 0.1])
    s.advance(20)
    s.change(params={"sigma": 0.01}, method="heun")
    s.advance(33)
    s.change(dt=0.005)
    s.advance(21)
    s.change(omega=[[s.time, 1.5], [s.time + 50, 2.5]])
    s.advance(60)
    s.change(reset=11, preset="camel")
    s.advance(45)
    run = json.loads(json.dumps(s.to_dict()))
    r = replay(run)
    assert same_state(r, s) and r.labels == s.labels and len(s.labels) >= 6
    assert load(run).labels == s.labels


@pytest.mark.parametrize(
    ("preset", "steps"),
    [
        ("horse", [(0.7, "walk"), (1.5, "trot"), (3.0, "bound")]),
        ("camel", [(0.7, "walk"), (1.5, "pace")]),
    ],
)
def test_the_label_after_each_move_is_the_replayed_runs(preset: str, steps) -> None:
    # The paper's gaits, each by the third window (60 time units) after the
    # move, and each label the one a plain replay gives.
    s = Session(preset=preset, seed=1)
    for omega, gait in steps:
        s.change(omega=omega)
        n = len(s.labels)
        while len(s.labels) < n + 3:
            s.advance(7.3)  # frames of any size: the windows do not move
        assert s.last_gait["gait"] == gait, (omega, s.labels[-3:])
        r = replay(s.to_dict())
        assert r.last_gait == s.last_gait and same_state(r, s)


def test_a_damaged_run_is_refused_in_one_line() -> None:
    good = Session(seed=2)
    good.advance(5)
    run = good.to_dict()
    for bad, fragment in [
        ({**run, "format": "x"}, "run: allowed an export"),
        ({**run, "segments": []}, "run.segments"),
        ({**run, "segments": [{"step": 0}]}, "run: not a valid segment list"),
        ({**run, "step": 10**12}, "run.step"),
    ]:
        with pytest.raises(Exception, match=fragment):
            load(bad)


@pytest.fixture
def client():
    with TestClient(make_app(Limits(connections=3, rate=100.0))) as c:
        yield c


def hello(ws) -> dict:
    m = ws.receive_json()
    assert m["type"] == "hello"
    return m


def test_the_page_and_its_assets_are_served_and_nothing_else(client) -> None:
    page = client.get("/")
    assert page.status_code == 200 and 'id="omega"' in page.text
    for id_ in ("gait-label", "preset", "ramp", "kick", "export-json"):
        assert f'id="{id_}"' in page.text
    assert client.get("/static/app.js").status_code == 200
    assert "http" not in client.get("/static/index.html").text.replace("http://www.w3.org", "")
    for path in (
        "/static/../server.py",
        "/static/%2e%2e/server.py",
        "/static/",
        "/static",
        "/etc/passwd",
    ):
        assert client.get(path).status_code == 404, path


def test_the_first_message_carries_the_packages_vocabularies(client) -> None:
    import gaitmodes as gm
    from gaitmodes.plot import GAIT_COLORS

    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        m = hello(ws)
    assert m["gaits"] == list(gm.GAITS) and m["legs"] == list(gm.LEGS)
    want = "#" + "".join(f"{round(255 * c):02x}" for c in GAIT_COLORS["trot"])
    assert m["colors"]["trot"] == want
    assert m["presets"]["horse"]["gamma_P"] == gm.Params.preset("horse").gamma_P


def test_frames_follow_the_engine_and_the_export_replays(client) -> None:
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        ws.send_json({"type": "set", "omega": 1.5})
        assert ws.receive_json()["type"] == "ok"
        for _ in range(13):
            ws.send_json({"type": "advance", "span": 10.0})
            f = ws.receive_json()
            assert f["type"] == "frame" and len(f["t"]) == len(f["theta"]) > 0
        ws.send_json({"type": "export"})
        run = ws.receive_json()["run"]
    r = replay(run)
    assert r.step == run["step"] == 13_000 and f["step"] == 13_000
    assert r.last_gait["gait"] == f["gait"]["gait"] and r.labels[-1][0] == 12_000
    assert r.last_gait["duty_factor"] == pytest.approx(f["gait"]["duty_factor"], abs=0, rel=0)
    # The page's last sample is the replay's state (to the rounding of wrapping a phase).
    assert f["theta"][-1] == pytest.approx(np.mod(r.state.carry[0, :4], 2 * np.pi), abs=1e-12)


def test_bad_messages_get_errors_and_the_connection_goes_on(client) -> None:
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        for bad, fragment in [
            ("not json", "Invalid JSON"),
            (json.dumps({"type": "warp"}), "does not match"),
            (json.dumps({"type": "advance", "span": 1e9}), "less than or equal to 50"),
            (json.dumps({"type": "set", "omega": -1}), "greater than 0"),
            (json.dumps({"type": "set", "omega": 1.5, "code": "import os"}), "Extra inputs"),
            (json.dumps({"type": "ensemble", "n": 5000}), "less than or equal to 4096"),
            (json.dumps({"type": "set", "params": {"gamma_P": -1}}), "gamma_P"),
            ("x" * 70_000, "over 65536 bytes"),
        ]:
            ws.send_text(bad)
            m = ws.receive_json()
            assert m["type"] == "error" and fragment in m["error"], (bad[:40], m)
        ws.send_json({"type": "advance", "span": 1.0})
        assert ws.receive_json()["type"] == "frame"


def test_a_flood_is_answered_with_errors_while_a_second_client_streams() -> None:
    # A rate of 10 a second (a bucket of 10): 150 messages at once get about
    # 10 answers and the rest errors, however slow this machine is.
    h = {"origin": "http://testserver"}
    with TestClient(make_app(Limits(rate=10.0))) as client:
        with (
            client.websocket_connect("/ws", headers=h) as a,
            client.websocket_connect("/ws", headers=h) as b,
        ):
            hello(a)
            hello(b)
            for _ in range(150):
                a.send_json({"type": "export"})
            replies = [a.receive_json() for _ in range(150)]
            kinds = [r["type"] for r in replies]
            assert kinds.count("run") >= 10 and kinds.count("error") >= 100, kinds.count("run")
            assert {r["error"] for r in replies if r["type"] == "error"} == {
                "over 10 messages a second"
            }
            b.send_json({"type": "advance", "span": 2.0})
            assert b.receive_json()["type"] == "frame"
            a.send_json({"type": "advance", "span": 1.0})  # and the flooder is still served
            assert a.receive_json()["type"] in ("frame", "error")


def test_foreign_origins_and_too_many_connections_are_refused(client) -> None:
    from starlette.websockets import WebSocketDisconnect

    for headers in ({"origin": "http://evil.example"}, {}):
        with pytest.raises(WebSocketDisconnect) as e:
            with client.websocket_connect("/ws", headers=headers) as ws:
                ws.receive_json()
        assert e.value.code == 1008
    h = {"origin": "http://testserver"}
    with (
        client.websocket_connect("/ws", headers=h) as a,
        client.websocket_connect("/ws", headers=h) as b,
    ):
        with client.websocket_connect("/ws", headers=h) as c:
            for ws in (a, b, c):
                hello(ws)
            with pytest.raises(WebSocketDisconnect) as e:
                with client.websocket_connect("/ws", headers=h) as d:
                    d.receive_json()
            assert e.value.code == 1013


def test_the_ensemble_view_counts_its_gaits(client) -> None:
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        ws.send_json({"type": "set", "omega": 2.1})
        ws.receive_json()
        ws.send_json({"type": "ensemble", "n": 256})
        assert ws.receive_json()["type"] == "ok"
        for _ in range(7):  # past the first window (60)
            ws.send_json({"type": "advance", "span": 10.0})
            f = ws.receive_json()
        assert sum(f["ensemble"].values()) == 256
        assert {"trot", "bound"} & set(f["ensemble"])  # bistable here


def test_the_cli_refuses_bad_settings_and_names_a_missing_extra(monkeypatch) -> None:
    import sys

    from click.testing import CliRunner

    from gaitmodes.cli import main

    for args, fragment in [
        (["--port", "0"], "--port = 0: allowed 1 <= port <= 65535"),
        (["--max-n", "5000"], "--max-n = 5000: allowed 0 < value <= 4096"),
        (["--max-rate", "1e9"], "--max-rate = 1000000000.0: allowed 0 < value <= 100"),
        (["--max-message", "100"], "--max-message = 100: allowed 256 <= bytes <= 65536"),
        (["--max-span", "nan"], "--max-span"),
    ]:
        r = CliRunner().invoke(main, ["explore", "--no-browser", *args])
        assert r.exit_code == 2 and r.output.startswith(f"error: {fragment}"), r.output
    monkeypatch.setitem(sys.modules, "uvicorn", None)  # the extra is not installed
    r = CliRunner().invoke(main, ["explore", "--no-browser"])
    assert r.exit_code == 3 and "pip install 'gaitmodes[explore]'" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1


@pytest.mark.subprocess
def test_a_public_address_is_warned_of_and_ctrl_c_stops_it(tmp_path) -> None:
    import signal
    import subprocess
    import sys
    from pathlib import Path

    from procs import assert_prompt, free_port, started, stop, wait_for_port

    port = free_port()
    exe = Path(sys.executable).with_name("gaitmodes")
    with started(
        [exe, "explore", "--no-browser", "--host", "0.0.0.0", "--port", port],
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as proc:
        first = proc.stderr.readline()
        assert first.startswith("warning: --host 0.0.0.0 is not a loopback address"), first
        assert "at http://127.0.0.1:" in proc.stderr.readline()
        wait_for_port(port, proc)  # serving, not starting
        s = stop(proc)
    assert_prompt(s)
    assert s.returncode == 130 and s.err.strip().splitlines()[-1] == "interrupted", s.err


def test_running_ahead_shows_what_frame_by_frame_shows() -> None:
    # The server's Player runs the session ahead in chunks and cuts frames
    # from them; changes come at the step shown, mid-chunk. Every frame,
    # label and the export equal a plain session's advanced frame by frame.
    from gaitmodes.explore.session import Player

    plain, ahead = Session(seed=5), Player(Session(seed=5))
    ran_ahead = False
    script = [
        ("advance", 0.33),
        ("advance", 1.7),
        ("change", {"omega": 1.5}),
        *[("advance", 0.37)] * 40,
        ("change", {"kick": [0.2, 0.0, -0.1, 0.0]}),
        *[("advance", 2.9)] * 30,
        ("change", {"omega": 3.0, "params": {"sigma": 0.01}, "method": "euler"}),
        *[("advance", 4.1)] * 30,
        ("change", {"reset": 9}),
        *[("advance", 6.0)] * 12,
    ]
    for what, arg in script:
        if what == "change":
            plain.change(**arg)
            ahead.change(**arg)
            continue
        a, b = plain.advance(arg), ahead.advance(arg)
        ran_ahead = ran_ahead or ahead.session.step > ahead.shown
        assert a.t == b.t and a.theta == b.theta and a.mu == b.mu
        assert a.touchdowns == b.touchdowns and a.liftoffs == b.liftoffs
        assert a.gait == b.gait
    assert ahead.labels == plain.labels and len(plain.labels) >= 4
    assert ahead.to_dict() == plain.to_dict()
    assert ran_ahead


def test_the_coupling_is_a_control_too(client) -> None:
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        n = [[-1, -1, -1], [1, 1, -1], [-1, 1, 1], [1, -1, 1.5]]
        ws.send_json({"type": "set", "coupling": n})
        assert ws.receive_json()["type"] == "ok"
        ws.send_json({"type": "set", "coupling": [[1, 2], [3, 4], [5, 6], [7, 8]]})
        assert ws.receive_json()["type"] == "error"
        ws.send_json({"type": "advance", "span": 1.0})
        assert ws.receive_json()["type"] == "frame"
        ws.send_json({"type": "export"})
        run = ws.receive_json()["run"]
    assert run["segments"][-1]["params"]["n"][3] == [1, -1, 1.5]
    assert replay(run).step == 100


def test_changes_where_nothing_ran_make_one_segment_and_runs_are_bounded(monkeypatch) -> None:
    import gaitmodes.explore.session as es

    s = Session(seed=1)
    for w in (0.8, 0.9, 1.0, 1.1):
        s.change(omega=w)  # a slider dragged within one frame
    assert len(s.segments) == 1 and s.current.omega == 1.1
    s.advance(1.0)
    s.change(kick=[0.1, 0, 0, 0])
    s.change(omega=1.2)  # the kick's segment stays: it did something
    assert [g.kick is not None for g in s.segments] == [False, True, False]
    s.advance(1.0)
    assert same_state(replay(s.to_dict()), s)
    monkeypatch.setattr(es, "MAX_SEGMENTS", 4)
    s.change(omega=1.3)
    s.advance(0.5)
    with pytest.raises(Exception, match="segments: the run has 4"):
        s.change(omega=1.4)


def test_the_ensemble_view_started_inside_a_window_counts_the_sessions_windows() -> None:
    # The crowd once asked the engine for the whole label window while it
    # had run only the end of it, and every frame failed. Started at any
    # step, it keeps the session's steps, clock and windows; and a crowd
    # advanced frame by frame is one ensemble run in one call, bit for bit.
    from collections import Counter

    import gaitmodes as gm
    from gaitmodes.explore.session import Crowd, Player

    p = Player(Session(seed=4))
    p.change(omega=1.5)
    p.advance(7.31)  # inside the first window
    crowd = Crowd.beside(p, 24)
    start, start_time = crowd.start, crowd.start_time
    assert start == p.shown and start_time == p.time
    while len(p.labels) < 2:
        p.advance(0.73)
        crowd.advance(p)
        assert crowd.step == p.shown
    # The second window: the session's, whole.
    assert crowd.histogram_window == tuple(p.last_gait["window"])
    assert sum(crowd.histogram.values()) == 24
    t0, t1 = crowd.histogram_window

    def one(t_end, window):
        return gm.ensemble(
            "horse",
            1.5,
            n=24,
            t_end=t_end,
            dt=0.01,
            method="rk4",
            seed=crowd.seed,
            step0=start,
            t0=start_time,
            window=window,
            sigma=0.0,
        )

    assert dict(Counter(str(x) for x in one(t1, t1 - t0).labels)) == crowd.histogram
    rest = one(p.time, p.time - t1)  # the window now open, and every state
    np.testing.assert_array_equal(rest.state.carry, crowd.state.carry)
    # A change of dt (a new clock) and a reset on it: no refusal, the same clock.
    p.change(dt=0.005)
    p.advance(3.3)
    crowd.advance(p)
    p.change(reset=5)
    for _ in range(30):
        f = p.advance(2.5)
        crowd.advance(p)
        assert crowd.step == p.shown
        assert crowd._time(p.session, crowd.step, p.current.dt) == pytest.approx(p.time, abs=1e-9)
    assert f.t[-1] == pytest.approx(p.time, abs=1e-9)
    assert sum(crowd.histogram.values()) == 24


def test_a_reset_after_a_change_of_dt_goes_on_from_the_runs_time() -> None:
    # The engine's clock of a run started afresh at a step is step * dt;
    # after a change of dt that is not the run's time. The reset's frames
    # go on from where the run was, and the replay is the same run.
    s = Session(seed=2)
    s.advance(10.0)
    s.change(dt=0.005)
    s.advance(10.0)
    s.change(reset=3)
    f = s.advance(1.0)
    assert f.t[0] == pytest.approx(20.0, abs=1e-12) and f.t[-1] == pytest.approx(21.0)
    assert f.t == sorted(f.t)
    assert same_state(replay(s.to_dict()), s)


def test_the_ensemble_view_started_mid_window_streams_frames(client) -> None:
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        ws.send_json({"type": "advance", "span": 13.37})  # inside the first window
        assert ws.receive_json()["type"] == "frame"
        ws.send_json({"type": "ensemble", "n": 16})
        assert ws.receive_json()["type"] == "ok"
        for _ in range(12):
            ws.send_json({"type": "advance", "span": 9.5})
            f = ws.receive_json()
            assert f["type"] == "frame" and f["error"] is None, f
        assert sum(f["ensemble"].values()) == 16
        assert f["ensemble_window"][1] == f["gait"]["window"][1]


def test_a_control_the_engine_would_refuse_is_refused_when_set(client) -> None:
    # Noise with RK4 (the default method) is refused at the `set`, in the
    # user's words, and the run goes on with what it had.
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        hello(ws)
        ws.send_json({"type": "set", "sigma": 0.01})
        m = ws.receive_json()
        assert m == {
            "type": "error",
            "error": "sigma = 0.01: method 'rk4' is deterministic (sigma = 0); "
            "use 'euler' or 'heun' with noise",
        }
        ws.send_json({"type": "advance", "span": 1.0})
        assert ws.receive_json()["type"] == "frame"
        ws.send_json({"type": "export", "id": 7})
        got = ws.receive_json()
        assert got["id"] == 7 and got["run"]["segments"][-1]["params"]["sigma"] == 0.0


def _y(state) -> np.ndarray:
    """The ten state values of a one-trajectory RunState, phases wrapped to [0, 2π)."""
    from gaitmodes.state import CARRY_FIELDS

    y = np.array(state.carry[0, CARRY_FIELDS["y"]], dtype=float)
    y[:4] = np.mod(y[:4], 2 * np.pi)
    return y


def test_a_reset_with_init_is_the_run_a_separate_simulate_gives() -> None:
    # Not the session's own replay: a plain simulate of the same run, started
    # at the reset's step from every phase at the init, with the reset's seed.
    import gaitmodes as gm

    s = Session(seed=1)
    s.advance(10.0)
    s.change(reset=5, init=1.0, omega=1.5)
    s.advance(7.0)
    sim = gm.simulate(
        "horse", 1.5, t_end=17.0, dt=0.01, method="rk4", init=1.0, seed=5, step0=1000, window=7.0
    )
    np.testing.assert_array_equal(_y(s.state), _y(sim.state))
    assert s.step == sim.state.step == 1700


def test_a_kick_that_wraps_a_phase_is_the_run_a_separate_simulate_gives() -> None:
    # A kick of more than a cycle forward on one leg and back on another:
    # the session's run against a plain simulate continued from the kicked
    # state written out by hand (θ + kick, wrapped), within rounding.
    import gaitmodes as gm

    s = Session(seed=2)
    s.change(omega=1.5)
    s.advance(10.0)
    before = _y(s.state)
    kick = np.array([7.0, -7.0, 0.0, 0.1])
    s.change(kick=list(kick))
    s.advance(5.0)
    start = before.copy()
    start[:4] = np.mod(before[:4] + kick, 2 * np.pi)
    assert (before[0] + kick[0] > 2 * np.pi) and (before[1] + kick[1] < 0)  # both wrap
    sim = gm.simulate(
        "horse", 1.5, t_end=15.0, dt=0.01, method="rk4", init=start, step0=1000, window=5.0
    )
    np.testing.assert_allclose(_y(s.state), _y(sim.state), rtol=0, atol=1e-9)
    assert s.step == sim.state.step


def test_limits_lowered_from_the_cli_are_the_servers(monkeypatch) -> None:
    # Each limit at a setting other than its default: the CLI's values reach
    # the server, and a message over each lowered limit is refused while one
    # within it is answered.
    import uvicorn
    from click.testing import CliRunner

    import gaitmodes.explore.server as server
    from gaitmodes.cli import main

    made = {}
    real = server.make_app

    def capture(limits: Limits):
        made["limits"] = limits
        made["app"] = real(limits)
        return made["app"]

    monkeypatch.setattr(server, "make_app", capture)
    monkeypatch.setattr(uvicorn.Server, "run", lambda self: None)  # serve nothing
    args = ["--max-connections", "2", "--max-message", "512", "--max-rate", "50"]
    args += ["--max-n", "8", "--max-span", "3"]
    r = CliRunner().invoke(main, ["explore", "--no-browser", "--port", "8799", *args])
    assert r.exit_code == 130, r.output  # the stand-in server returned: as a Ctrl-C
    assert made["limits"] == Limits(connections=2, message_bytes=512, rate=50.0, n=8, span=3.0)
    with TestClient(made["app"]) as c:
        with c.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
            hello(ws)
            ws.send_json({"type": "advance", "span": 3.5})
            assert ws.receive_json() == {
                "type": "error",
                "error": "advance.span = 3.5: allowed <= 3",
            }
            ws.send_json({"type": "advance", "span": 2.5})
            assert ws.receive_json()["type"] == "frame"
            ws.send_json({"type": "ensemble", "n": 9})
            assert ws.receive_json()["error"] == "ensemble.n = 9: allowed <= 8"
            ws.send_json({"type": "ensemble", "n": 8})
            assert ws.receive_json()["type"] == "ok"
            ws.send_text(json.dumps({"type": "advance", "span": 1.0, "pad": "x" * 600}))
            assert ws.receive_json() == {"type": "error", "error": "message over 512 bytes"}
        # Two connections at once, not three.
        from starlette.websockets import WebSocketDisconnect

        h = {"origin": "http://testserver"}
        with (
            c.websocket_connect("/ws", headers=h) as a,
            c.websocket_connect("/ws", headers=h) as b,
        ):
            hello(a)
            hello(b)
            with pytest.raises(WebSocketDisconnect) as e:
                with c.websocket_connect("/ws", headers=h) as third:
                    third.receive_json()
            assert e.value.code == 1013


def test_a_skip_runs_unseen_and_replays_as_the_run_it_skipped() -> None:
    # The paper's cases run 9970 time units before they are shown: a skip
    # records nothing, opens no segment, and leaves the run a plain replay
    # (and a session advanced the same steps) gives, labels and bits.
    from gaitmodes.explore.session import Player

    shown = Player(Session(seed=3))
    shown.change(omega=1.5, reset=11)
    shown.advance(0.4)
    shown.advance(1.0)  # the chunk runs ahead of what is shown
    shown.skip(500.0)
    f = shown.advance(2.0)
    plain = Session(seed=3)
    plain.change(omega=1.5, reset=11)
    plain.advance(0.4)
    plain.advance(1.0)
    plain.advance(500.0)
    g = plain.advance(2.0)
    assert f.t == g.t and f.theta == g.theta and f.gait == g.gait
    assert shown.labels == plain.labels and len(shown.labels) == 8
    run = shown.to_dict()
    assert len(run["segments"]) == len(plain.segments) and run["step"] == plain.step
    assert same_state(replay(run), plain)


def test_a_frame_carries_every_window_it_completed() -> None:
    # A frame longer than the label's window (here windows of 20, frames of
    # 50) completes several: each is sent, in order, not only the last.
    from gaitmodes.explore.session import Player

    p = Player(Session(seed=1, window=20.0))
    p.change(omega=[[0.0, 0.35], [1000.0, 3.0]])
    got, most = [], 0
    for _ in range(10):
        w = p.advance(50.0).windows
        got += w
        most = max(most, len(w))
    assert most == 3
    assert [w["window"][1] for w in got] == pytest.approx([20.0 * k for k in range(1, 26)])
    assert [w for _, w in p.session.gaits] == got
    assert got[-1]["omega"] == pytest.approx(0.35 + 500 * 2.65 / 1000)


def test_the_ramp_and_the_skip_over_the_wire(client) -> None:
    import math

    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        h = hello(ws)
        assert [c["panel"] for c in h["figure1"]] == ["1c", "1d", "1e", "1f", "1g", "1h"]
        assert h["figure1"][1]["read"] == [9970.0, 10000.0] and h["ramp"]["paper_rate"] == 1e-4
        ws.send_json({"type": "advance", "span": 3.0})
        assert ws.receive_json()["type"] == "frame"
        ws.send_json({"type": "set", "sigma": 0.01, "method": "euler"})
        assert ws.receive_json()["type"] == "ok"
        ws.send_json(
            {"type": "ramp", "lo": 0.35, "hi": 3.0, "rate": 0.01, "seed": 1, "init": 1.5 * math.pi}
        )
        r = ws.receive_json()
        assert r["type"] == "ok" and r["ramp"] == pytest.approx([3.0, 268.0, 533.0])
        ws.send_json({"type": "skip", "span": 100.0})
        s = ws.receive_json()
        assert s["type"] == "ok" and s["time"] == pytest.approx(103.0)
        ws.send_json({"type": "set", "dt": 0.0001})
        assert ws.receive_json()["type"] == "ok"
        ws.send_json({"type": "skip", "span": 9970.0})  # 10⁸ steps at dt = 10⁻⁴: refused
        e = ws.receive_json()
        assert (
            e["type"] == "error"
            and e["error"].startswith("skip.span = 9970")
            and "dt" in e["error"]
        )
        ws.send_json({"type": "skip", "span": 2e4})  # past the schema's bound
        assert ws.receive_json()["error"].startswith("skip.span")
        ws.send_json({"type": "export"})
        run = ws.receive_json()["run"]
    seg = run["segments"][1]
    assert seg["reset"] == 1 and seg["init"] == pytest.approx(1.5 * math.pi)
    assert seg["omega"] == [[3.0, 0.35], [268.0, 3.0], [533.0, 0.35]]
    assert run["step"] == 10_300
