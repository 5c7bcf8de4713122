"""The explorer as a first-time visitor meets it (issue 27), in Chromium through Playwright.

Layout at three window sizes (no sideways scroll, no panel clipped, no
text cut or overprinted, sharp on a 2× display), the paper's Fig. 1 cases
as one click each, the ramp from 3π/2 drawn up and down against ω, the
report's colours on the page, a note when the gait depends on the run's
past, and exports that stand on their own.
"""

from __future__ import annotations

import io
import itertools
import math
import xml.etree.ElementTree as ET

import pytest

from gaitmodes.explore.session import replay
from gaitmodes.reproduce.stages import CONFIGS, PAPER_READ
from test_explore_browser import LONG, browser, move_omega, open_page, paused_run, server  # noqa: F401

pytestmark = pytest.mark.subprocess

SIZES = [(1400, 900, 1), (1000, 700, 1), (420, 800, 2)]


def sized_page(browser, url: str, width: int, height: int, dpr: int, state=None):  # noqa: F811
    ctx = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=dpr)
    page, errors = open_page(ctx, url, state)
    return ctx, page, errors


def overlaps(a: dict, b: dict, slack: float = 0.5) -> bool:
    return (
        a["x0"] + slack < b["x1"]
        and b["x0"] + slack < a["x1"]
        and a["y0"] + slack < b["y1"]
        and b["y0"] + slack < a["y1"]
    )


@pytest.mark.parametrize(("width", "height", "dpr"), SIZES)
def test_nothing_scrolls_sideways_is_clipped_cut_or_overprinted(
    browser,  # noqa: F811
    server,  # noqa: F811
    width: int,
    height: int,
    dpr: int,
) -> None:
    ctx, page, errors = sized_page(
        browser, server, width, height, dpr, {"settings": {"speed": 200}}
    )
    page.set_default_timeout(LONG)
    page.wait_for_function("window.gaitmodes.gait !== null")  # a window analysed: all drawn
    page.evaluate(
        """() => { const e = document.getElementById('ensemble-n'); e.value = 64;
                   e.dispatchEvent(new Event('change')); }"""
    )
    page.wait_for_function("window.gaitmodes.ensemble !== null", timeout=4 * LONG)
    page.click("#pause")
    page.wait_for_function("!window.gaitmodes.waiting")
    page.wait_for_function(
        f"window.gaitmodes.frames > {page.evaluate('window.gaitmodes.frames') + 2}"
    )
    # No sideways scroll.
    sw, cw = page.evaluate(
        "[document.documentElement.scrollWidth, document.documentElement.clientWidth]"
    )
    assert sw <= cw, (width, sw, cw)
    # Every panel inside the window and its canvas inside the panel; the
    # canvas' pixels are the screen's (sharp at 2×).
    boxes = page.evaluate(
        """() => [...document.querySelectorAll('#views figure')].map((f) => {
             const c = f.querySelector('canvas'), a = f.getBoundingClientRect(),
                   b = c.getBoundingClientRect();
             return {id: c.id, fl: a.left, fr: a.right, cl: b.left, cr: b.right, cw: c.clientWidth,
                     ch: c.clientHeight, w: c.width, h: c.height,
                     capOver: f.querySelector('figcaption').scrollWidth >
                              f.querySelector('figcaption').clientWidth}; })"""
    )
    assert len(boxes) == 6
    for b in boxes:
        assert 0 <= b["fl"] and b["fr"] <= cw + 0.5, b
        assert b["fl"] <= b["cl"] and b["cr"] <= b["fr"] + 0.5, b
        assert b["w"] == round(b["cw"] * dpr) and b["h"] == round(b["ch"] * dpr), b
        assert b["cw"] >= 250 and not b["capOver"], b
    # No control or readout overflows its box (a cut label).
    over = page.evaluate(
        """() => [...document.querySelectorAll(
                   '#controls label, #controls button, header span, #legend .key, .note')]
             .filter((e) => e.offsetParent !== null && e.scrollWidth > e.clientWidth + 1)
             .map((e) => e.textContent.trim().slice(0, 40))"""
    )
    assert over == []
    # The header stays compact (it wrapped to five lines at 420 px).
    assert page.evaluate("document.querySelector('header').offsetHeight") <= 3.2 * 14 * 1.4 + 30
    # Every text drawn on a canvas is whole, inside its canvas, at least 12 px,
    # and does not overprint another.
    texts = page.evaluate("window.gaitmodes.texts")
    size = {b["id"]: (b["cw"], b["ch"]) for b in boxes}
    assert {t["panel"] for t in texts} >= {"body", "phases", "footfall", "traces", "hysteresis"}
    for t in texts:
        w, h = size[t["panel"]]
        assert t["size"] >= 12, t
        assert -0.5 <= t["x0"] and t["x1"] <= w + 0.5 and -0.5 <= t["y0"] and t["y1"] <= h + 0.5, t
    for panel in size:
        mine = [t for t in texts if t["panel"] == panel]
        for i, a in enumerate(mine):
            for b in mine[i + 1 :]:
                assert not overlaps(a, b), (panel, a, b)
    assert errors == []
    ctx.close()


def test_the_report_colours_are_the_pages(browser, server) -> None:  # noqa: F811
    from matplotlib.colors import to_hex

    from gaitmodes.plot import GAIT_COLORS, MODE_COLORS, STANCE_COLOR, SWING_COLOR

    page, errors = open_page(browser, server, {"settings": {"speed": 100}})
    page.wait_for_function("window.gaitmodes.time > 10")
    chips = page.evaluate(
        """() => [...document.querySelectorAll('#legend .key')].map((k) =>
             [k.textContent.trim(), getComputedStyle(k.firstChild).backgroundColor,
              getComputedStyle(k.firstChild).borderTopColor])"""
    )

    def rgb(hex_: str) -> str:
        r, g, b = (int(hex_[i : i + 2], 16) for i in (1, 3, 5))
        return f"rgb({r}, {g}, {b})"

    found = {name: (bg, line) for name, bg, line in chips}
    for gait, color in GAIT_COLORS.items():
        assert found[gait][0] == rgb(to_hex(color)), gait
    assert found["stance (on the ground)"][0] == rgb(to_hex(STANCE_COLOR))
    assert found["swing (in the air)"][0] == rgb(to_hex(SWING_COLOR))
    for mode, name in (("P", "roll"), ("T", "twist"), ("B", "pitch")):
        key = next(k for k in found if k.startswith("μ" + mode))
        assert name in key and found[key][1] == rgb(to_hex(MODE_COLORS[mode]))
    # And the canvases draw with them: the stance bars and the modes' key.
    colours = page.evaluate(
        """(ids) => ids.map((id) => { const c = document.getElementById(id),
             d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data, seen = new Set();
             for (let k = 0; k < d.length; k += 4) seen.add('#' + [d[k], d[k+1], d[k+2]]
               .map((x) => x.toString(16).padStart(2, '0')).join(''));
             return [...seen]; })""",
        ["footfall", "traces"],
    )
    assert to_hex(STANCE_COLOR) in colours[0]
    for mode in "PTB":
        assert to_hex(MODE_COLORS[mode]) in colours[1], mode
    assert errors == []
    page.close()


def test_each_figure_1_button_gives_the_papers_gait(browser, server) -> None:  # noqa: F811
    page, errors = open_page(browser, server, {"settings": {"speed": 60}})
    for preset, omega, gait, panel in CONFIGS:
        n = page.evaluate("window.gaitmodes.frames")
        page.wait_for_function(f"window.gaitmodes.frames > {n}")
        page.click(f"#fig-{panel}")
        # Run unseen to the paper's window, then shown from there.
        page.wait_for_function(
            f"""document.getElementById('fig-{panel}').classList.contains('on') &&
                window.gaitmodes.time - window.gaitmodes.origin.t0 >= {PAPER_READ[0]}""",
            timeout=4 * LONG,
        )
        assert page.input_value("#preset") == preset
        assert float(page.input_value("#omega")) == omega
        # The label is that of the last window run unseen, from the skip's reply
        # (it once showed the previous case's until the next frame came).
        assert page.inner_text("#gait-label") == gait, panel
        got = page.evaluate("window.gaitmodes.gait.window[1] - window.gaitmodes.origin.t0")
        assert PAPER_READ[0] - 60 <= got <= PAPER_READ[0], got
        n = page.evaluate("window.gaitmodes.frames")
        page.wait_for_function(f"window.gaitmodes.frames > {n + 2}")
        assert page.inner_text("#gait-label") == gait, panel
        note = page.inner_text("#reset-note")
        assert f"Fig. {panel}" in note and "random phases" in note and gait in note
        run = paused_run(page)
        again = replay(run)
        assert again.last_gait["gait"] == gait
        seg = run["segments"][-1]
        assert seg["reset"] is not None and seg["init"] is None and seg["omega"] == omega
        assert seg["params"]["sigma"] == 0.0
        page.click("#pause")
    assert errors == []
    page.close()


def test_a_gait_carried_over_is_said_to_depend_on_the_past(browser, server) -> None:  # noqa: F811
    page, errors = open_page(browser, server, {"settings": {"speed": 200}})
    assert page.is_hidden("#origin-note")
    move_omega(page, 1.5)
    page.wait_for_function("!document.getElementById('origin-note').hidden")
    note = page.inner_text("#origin-note")
    assert "carried on from" in note and "hysteresis" in note
    page.click("#reset")
    page.wait_for_function("!document.getElementById('reset-note').hidden")
    assert page.is_hidden("#origin-note")
    said = page.inner_text("#reset-note")
    seed = page.input_value("#seed")
    assert f"random phases (seed {seed})" in said and "Kept: ω, the model" in said
    run = paused_run(page)
    assert run["segments"][-1]["reset"] == int(seed)
    assert errors == []
    page.close()


def test_the_ramp_starts_at_3pi_2_and_draws_up_and_down_on_the_omega_axis(browser, server) -> None:  # noqa: F811
    from gaitmodes.ramps import hysteresis

    rate = 2e-3
    page, errors = open_page(browser, server, {"settings": {"speed": 1000, "seed": 1}})
    hint = page.inner_text("#ramp-hint")
    assert "3π/2" in hint and "the paper's rate of 10⁻⁴" in hint
    page.fill("#ramp-rate", str(rate))
    page.dispatch_event("#ramp-rate", "input")
    assert "20× the paper's rate" in page.inner_text("#ramp-hint")
    page.click("#ramp")
    page.wait_for_function("window.gaitmodes.ramp !== null")
    ramp = page.evaluate("window.gaitmodes.ramp")
    # The slider follows ω during the ramp.
    page.wait_for_function(f"window.gaitmodes.time > {ramp['t0'] + 200}")
    slid = float(page.input_value("#omega"))
    assert abs(slid - page.evaluate("window.gaitmodes.omega")) < 0.05 and slid > 0.6
    page.wait_for_function(f"window.gaitmodes.time >= {ramp['down']}", timeout=4 * LONG)
    page.click("#pause")
    page.wait_for_function("!window.gaitmodes.waiting")
    run = page.evaluate("new Promise((r) => exportRun(r))")
    seg = next(s for s in run["segments"] if isinstance(s["omega"], list))
    assert seg["reset"] == 1 and math.isclose(seg["init"], 1.5 * math.pi)
    assert seg["params"]["sigma"] == 0.01 and seg["method"] == "euler"
    drawn = page.evaluate("window.gaitmodes.drawnTransitions")
    ups = [d for d in drawn if d["direction"] == "up"]
    downs = [d for d in drawn if d["direction"] == "down"]
    assert ups and downs and all(d["row"].startswith("horse") for d in drawn)
    # The drawn marks are the replayed run's own windows' changes, at their ω.
    again = replay(run)
    labels = [(g["omega"], g["gait"], again.time_of(step)) for step, g in again.gaits]
    for direction, marks, lo, hi in (
        ("up", ups, ramp["t0"], ramp["up"]),
        ("down", downs, ramp["up"], ramp["down"]),
    ):
        seq = [(w, g) for w, g, t in labels if lo < t <= hi + 1e-9]
        changes = [
            ((a[0] + b[0]) / 2, a[1], b[1]) for a, b in itertools.pairwise(seq) if a[1] != b[1]
        ]
        assert [(round(m["omega"], 9), m["from"], m["to"]) for m in marks] == [
            (round(w, 9), f, t) for w, f, t in changes
        ], direction
    # And they draw the paper's loop, whatever the noise the ramp met (its start
    # step, and so its noise, depends on when the button was clicked): rising,
    # the trot comes before the bound; falling, the bound is left at a lower ω
    # than where it was reached (hysteresis, by a margin `gaitmodes hysteresis`
    # finds to be about 0.7 at this rate).
    [sweep] = hysteresis("horse", rate=rate, seed=1, width=60.0, step=60.0)
    into_bound = [m["omega"] for m in ups if m["to"] == "bound"]
    into_trot = [m["omega"] for m in ups if m["to"] == "trot"]
    out_of_bound = [m["omega"] for m in downs if m["from"] == "bound"]
    assert into_bound and into_trot and out_of_bound, drawn
    assert min(into_trot) < min(into_bound)
    assert max(out_of_bound) < min(into_bound), (out_of_bound, into_bound)
    up_ref = min(t.omega for t in sweep.transitions if t.direction == "up" and t.to_gait == "bound")
    down_ref = max(
        t.omega for t in sweep.transitions if t.direction == "down" and t.from_gait == "bound"
    )
    assert up_ref - down_ref > 0.3  # the reference run's loop is wide: a margin, not luck
    assert errors == []
    page.close()


def test_the_exports_stand_on_their_own(browser, server, tmp_path) -> None:  # noqa: F811
    from PIL import Image

    page, errors = open_page(browser, server, {"settings": {"speed": 600}})
    move_omega(page, 1.5)
    page.wait_for_function("document.getElementById('gait-label').textContent === 'trot'")
    paused_run(page)
    got = {}
    for button, name in (("#export-png", "view.png"), ("#export-svg", "view.svg")):
        with page.expect_download() as d:
            page.click(button)
        d.value.save_as(tmp_path / name)
        got[name] = tmp_path / name
    title = page.evaluate("window.gaitmodes.exportTitle")
    assert title.startswith("horse, ω = 1.500: trot")
    svg = ET.parse(got["view.svg"]).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    texts = [t.text or "" for t in svg.iter(ns + "text")]
    assert svg.find(ns + "title").text == title
    assert texts[0] == "gaitmodes explore — " + title
    assert any("γ_P = 2" in t and "k_B = 16" in t for t in texts)  # the parameters
    assert any(t.startswith("euler") or t.startswith("rk4") for t in texts)  # the method, dt, σ
    # Axes: time ticks and names on the footfall and mode panels, the ω axis, the legs.
    assert texts.count("t") >= 2 and "ω" in texts and {"LF", "RF", "LH", "RH"} <= set(texts)
    assert len(list(svg.iter(ns + "path"))) > 50
    img = Image.open(io.BytesIO(got["view.png"].read_bytes())).convert("L")
    w, h = img.size
    assert w == 2464 and 1500 < h < 2200, img.size
    # No blank band: every band of 60 px rows holds something drawn.
    for y in range(0, h - 60, 60):
        assert img.crop((0, y, w, y + 60)).getextrema()[0] < 200, y
    assert errors == []
    page.close()
