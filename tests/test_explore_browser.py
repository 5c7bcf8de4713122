"""The explorer in a real browser: Playwright driving Debian's Chromium against `gaitmodes explore`.

Skipped, with the reason, only where Chromium or Playwright is missing
(`make test` installs both: Chromium from Debian's packages, Playwright from
PyPI; nothing downloads a browser of its own).
"""

from __future__ import annotations

import http.client
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import urllib.parse
from pathlib import Path

import pytest

from gaitmodes.explore.session import replay
from procs import assert_prompt, free_port, started, stop, wait_for_port

pytest.importorskip("starlette", reason="the 'explore' extra is not installed")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
CHROMIUM = os.environ.get("GAITMODES_CHROMIUM") or shutil.which("chromium")
if CHROMIUM is None:
    pytest.skip("no Chromium (apt-get install chromium)", allow_module_level=True)

pytestmark = pytest.mark.subprocess
LONG = 120_000
"""Milliseconds a condition may take on a loaded machine (a bound for a hang, not a timing)."""


@pytest.fixture(scope="module")
def server():
    port = free_port()
    exe = Path(sys.executable).with_name("gaitmodes")
    with started(
        [exe, "explore", "--no-browser", "--port", port],
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as proc:
        wait_for_port(port, proc)
        yield f"http://127.0.0.1:{port}/"
        s = stop(proc)  # Ctrl-C: a clean stop within a second
    assert_prompt(s)
    assert s.returncode == 130 and s.err.strip().endswith("interrupted"), s.err


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def open_page(browser, url: str, state: dict | None = None):
    page = browser.new_page()
    page.set_default_timeout(LONG)
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url + ("#" + urllib.parse.quote(json.dumps(state)) if state else ""))
    page.wait_for_function("window.gaitmodes.hello !== null && window.gaitmodes.frames > 2")
    return page, errors


def windows(page) -> int:
    return page.evaluate("window.gaitmodes.windows.length")


def move_omega(page, omega: float) -> None:
    page.evaluate(
        """(w) => { const s = document.getElementById('omega'); s.value = w;
                    s.dispatchEvent(new Event('input')); }""",
        omega,
    )


def paused_run(page) -> dict:
    """Pause, let the last advance come back, and export the run."""
    page.click("#pause")
    page.wait_for_function("!window.gaitmodes.waiting")
    return page.evaluate("new Promise((r) => exportRun(r))")


def test_the_page_loads_draws_and_keeps_its_frame_rate(browser, server) -> None:
    page, errors = open_page(browser, server)
    shot = "document.getElementById('body').toDataURL()"
    a = page.evaluate(shot)
    # The body moves: its pixels change from frame to frame.
    page.wait_for_function(f"(a) => {shot} !== a", arg=a)
    # The frame loop never waits on the engine: 30 frames come at a rate no
    # loaded machine explains (a generous floor; the frame rate is for benches/).
    f0, t0 = page.evaluate("[window.gaitmodes.frames, performance.now()]")
    page.wait_for_function(f"window.gaitmodes.frames >= {f0 + 30}")
    fps = 30 / ((page.evaluate("performance.now()") - t0) / 1000)
    assert fps >= 2, fps
    assert errors == []
    page.close()


@pytest.mark.parametrize(
    ("preset", "moves"),
    [
        ("horse", [(0.7, "walk"), (1.5, "trot"), (3.0, "bound")]),
        ("camel", [(0.7, "walk"), (1.5, "pace")]),
    ],
)
def test_each_label_is_the_replayed_runs(browser, server, preset: str, moves) -> None:
    # After each move of #omega, the label the page shows is the one a plain
    # replay of its exported run gives in Python (the page draws nothing
    # from thresholds on ω), and it turns to the paper's gait. How soon
    # depends on the state the move found, which the page's frame timing
    # sets: the test waits for it (test_explore.py has the deterministic
    # "by the third window").
    page, errors = open_page(browser, server, {"settings": {"preset": preset, "speed": 600}})
    for omega, gait in moves:
        move_omega(page, omega)
        n = windows(page)
        page.wait_for_function(
            f"""window.gaitmodes.windows.length >= {n + 3} &&
                document.getElementById('gait-label').textContent === '{gait}'"""
        )
        run = paused_run(page)
        label = page.inner_text("#gait-label")
        again = replay(run)
        assert again.last_gait["gait"] == label == gait, (omega, again.labels[-3:])
        page.click("#pause")  # play on
    assert errors == []
    page.close()


def test_the_ramp_draws_the_loop_that_hysteresis_finds(browser, server) -> None:
    # The paper's sweep: every leg at 3π/2, euler with σ = 0.01, seed 1, up
    # from 0.35 to 3.0 and down at 2e-3 a time unit. The page's windows
    # (60 time units) are the sweep windows of `gaitmodes hysteresis` for
    # the same seed; each of its transitions lies between the page's last
    # window of the old gait and its first of the new.
    from gaitmodes.ramps import hysteresis

    rate, lo, hi = 2e-3, 0.35, 3.0
    state = {
        "settings": {
            "preset": "horse",
            "sigma": 0.01,
            "method": "euler",
            "dt": 0.01,
            "speed": 1000,
        },
        "start": {"seed": 1, "init": 1.5 * math.pi, "ramp": {"lo": lo, "hi": hi, "rate": rate}},
    }
    page, errors = open_page(browser, server, state)
    end = 2 * (hi - lo) / rate
    page.wait_for_function(f"window.gaitmodes.time >= {end}", timeout=4 * LONG)
    page.click("#pause")
    got = page.evaluate("window.gaitmodes.windows")
    [sweep] = hysteresis("horse", rate=rate, seed=1, width=60.0, step=60.0)
    assert sweep.transitions
    for tr in sweep.transitions:
        up = tr.direction == "up"
        seq = [(w, g) for w, g, t in got if (t <= end / 2) == up]
        last_old = max(
            i
            for i, (_, g) in enumerate(seq)
            if g == tr.from_gait
            and (seq[i][0] <= tr.omega + 0.2 if up else seq[i][0] >= tr.omega - 0.2)
        )
        first_new = next(i for i in range(last_old, len(seq)) if seq[i][1] == tr.to_gait)
        a, b = seq[last_old][0], seq[first_new][0]
        assert min(a, b) - 0.13 <= tr.omega <= max(a, b) + 0.13, (tr, a, b)
    assert errors == []
    page.close()


def test_paths_outside_the_assets_are_not_found(server) -> None:
    host = urllib.parse.urlparse(server).netloc
    for path in ("/static/../server.py", "/static/../../model.py", "/static/", "/../etc/passwd"):
        c = http.client.HTTPConnection(host, timeout=5)
        c.request("GET", path)
        assert c.getresponse().status == 404, path
        c.close()


def test_the_url_reopens_the_run_and_every_export_replays_it(browser, server, tmp_path) -> None:
    import numpy as np

    page, errors = open_page(browser, server, {"settings": {"speed": 600}})
    move_omega(page, 1.5)
    n = windows(page)
    page.wait_for_function(f"window.gaitmodes.windows.length >= {n + 2}")
    t = page.evaluate("window.gaitmodes.time")
    page.click("#kick")
    page.wait_for_function(f"window.gaitmodes.time > {t + 5}")  # run on from it
    # The pause itself asks for the URL (in the click's own task, before any
    # timer could): a link shared right after pausing is the run on screen.
    asked = page.evaluate(
        """() => { const t = performance.now(); document.getElementById('pause').click();
                   const asked = window.gaitmodes.urlAsked >= t;
                   document.getElementById('pause').click(); return asked; }"""
    )
    assert asked
    run = paused_run(page)
    # The URL is the paused run: written on the pause, whatever the URL held
    # before (a link shared right after pausing is the run on screen).
    page.wait_for_function(f"window.gaitmodes.urlStep === {run['step']}")
    url = page.url
    assert json.loads(urllib.parse.unquote(url.split("#", 1)[1]))["run"] == run
    assert run["segments"][-1]["kick"] is not None

    # Every export, from the paused page.
    got = {}
    for button, name in [
        ("#export-json", "run.json"),
        ("#export-py", "replay.py"),
        ("#export-csv", "events.csv"),
        ("#export-png", "view.png"),
        ("#export-svg", "view.svg"),
    ]:
        with page.expect_download() as d:
            page.click(button)
        path = tmp_path / name
        d.value.save_as(path)
        got[name] = path
    exported = json.loads(got["run.json"].read_text())
    assert exported == run
    again = replay(exported)
    out = subprocess.run(
        [sys.executable, str(got["replay.py"])], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == str(again.labels[-1])
    rows = got["events.csv"].read_text().splitlines()
    assert rows[0] == "leg,event,time" and len(rows) > 20
    assert {r.split(",")[0] for r in rows[1:]} == {"LF", "RF", "LH", "RH"}
    assert got["view.png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import xml.etree.ElementTree as ET

    svg = ET.parse(got["view.svg"]).getroot()
    assert svg.tag.endswith("svg") and len(svg.findall("{http://www.w3.org/2000/svg}rect")) > 4

    # Reopened from its URL: the same run, replayed on the server, going on.
    other, errors2 = open_page(browser, url)
    later = paused_run(other)
    assert later["segments"][: len(run["segments"])] == run["segments"]
    assert later["step"] >= run["step"]  # replayed to the URL's step, then on
    a, b = replay(run), replay(later, upto=run["step"])
    assert a.step == b.step and np.array_equal(a.state.carry, b.state.carry, equal_nan=True)
    assert errors == [] and errors2 == []
    page.close()
    other.close()


def test_a_damaged_url_is_refused_and_the_page_goes_on(browser, server) -> None:
    page, errors = open_page(
        browser, server, {"run": {"format": "gaitmodes-explore-1", "segments": "x"}}
    )
    page.wait_for_function("document.getElementById('error').textContent.length > 0")
    assert "run.segments" in page.inner_text("#error")
    t0 = page.evaluate("window.gaitmodes.time")
    page.wait_for_function(f"window.gaitmodes.time > {t0}")  # a fresh run streams on
    assert errors == []
    page.close()
    # And a hash that is not JSON at all is ignored.
    page = browser.new_page()
    page.set_default_timeout(LONG)
    page.goto(server + "#%7Bnot-json")
    page.wait_for_function("window.gaitmodes.frames > 5")
    page.close()


def set_ensemble(page, n: int) -> None:
    page.evaluate(
        """(n) => { const e = document.getElementById('ensemble-n'); e.value = n;
                    e.dispatchEvent(new Event('change')); }""",
        n,
    )


@pytest.mark.parametrize(("n", "speed"), [(16, 1), (64, 20), (256, 1000)])
def test_the_ensemble_view_runs_beside_the_run(browser, server, n: int, speed: int) -> None:
    # Turning the ensemble on once froze the run: the crowd, started inside
    # a label window, asked the engine for the whole window, and every frame
    # came back as an error. Now time advances, ω follows the slider, the
    # label follows ω, the histogram counts all n trajectories, and no error
    # is shown.
    page, errors = open_page(browser, server, {"settings": {"speed": speed}})
    t0 = page.evaluate("window.gaitmodes.time")
    page.wait_for_function(f"window.gaitmodes.time > {t0}")  # inside the first window
    set_ensemble(page, n)
    move_omega(page, 1.5)
    page.wait_for_function("window.gaitmodes.omega === 1.5")  # the frames' ω: the slider's
    t1 = page.evaluate("window.gaitmodes.time")
    page.wait_for_function(f"window.gaitmodes.time > {t1 + min(speed, 20) * 0.5}")
    if speed >= 20:  # a window is 60 time units: at speed 1, a minute a window
        # The label turns to the horse's trot at ω = 1.5 (how many windows
        # the walk lasts depends on the state the move found: waited for).
        page.wait_for_function("document.getElementById('gait-label').textContent === 'trot'")
        page.wait_for_function(
            f"""window.gaitmodes.ensemble !== null &&
                Object.values(window.gaitmodes.ensemble).reduce((a, b) => a + b, 0) === {n}"""
        )
        hist = page.evaluate("window.gaitmodes.ensemble")
        assert set(hist) <= set(page.evaluate("window.gaitmodes.hello.gaits")), hist
    assert page.inner_text("#error") == ""
    set_ensemble(page, 0)  # off: the frames after it carry no histogram
    page.wait_for_function("window.gaitmodes.ensemble === null")
    t2 = page.evaluate("window.gaitmodes.time")
    page.wait_for_function(f"window.gaitmodes.time > {t2}")
    assert page.evaluate("window.gaitmodes.ensemble") is None
    assert errors == []
    page.close()
