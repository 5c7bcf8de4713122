"""`gaitmodes reproduce --quick` and `gaitmodes hysteresis`: the report's numbers, not only its files.

The full report (`make reproduce`) has its own file, test_reproduce_full.py.
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from gaitmodes.cli import main
from gaitmodes.ramps import find_transitions, hysteresis
from report_checks import check_fig1_gaits, check_sweeps, claim


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = CliRunner().invoke(main, ["reproduce", "--quick", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    return out, json.loads((out / "report.json").read_text())


def test_report_files(report):
    out, data = report
    html = (out / "index.html").read_text()
    # the composite Figure 1, six footfalls, two sweeps, two bifurcation diagrams,
    # the plane, the robot's footfall pair and its cost of transport, all embedded
    assert html.count("data:image/png;base64,") == 14
    assert data["fig1_gaits"]["composite"] == ["fig1_composite.png", "fig1_composite.svg"]
    assert (out / "figures" / data["stability"]["plane"]["figure"][0]).stat().st_size > 5_000
    assert data["stability"]["plane"]["at_camel"]["trot"]
    assert 'src="figures/' not in html  # nothing loaded from disk or network
    md = (out / "report.md").read_text()
    assert "## Claim by claim" in md and "does not hold" in md
    for c in data["fig1_gaits"]["cases"]:
        for name in c["figure"]:
            assert (out / "figures" / name).stat().st_size > 5_000
    assert data["version"] and data["plan"]["method"] == "euler" and data["plan"]["dt"] == 0.01
    assert data["quick"] is True and data["plan"]["seeds"] == 3


def test_report_robot_section_is_the_robots_own_runs(report):
    pytest.importorskip("mujoco", reason="the 'robot' extra is not installed")
    from gaitmodes import robot
    from gaitmodes.gait import GAITS
    from gaitmodes.reproduce.robot import RobotPlan

    out, data = report
    d = data["robot"]
    plan = RobotPlan.quick()
    assert d["plan"]["omegas"] == list(plan.omegas)
    for preset in ("horse", "camel"):
        rows = d["table"][preset]
        assert [r["omega"] for r in rows] == list(plan.omegas)
        for r in rows:
            assert sum(r["gaits"].values()) == plan.seeds and set(r["gaits"]) <= set(GAITS)
    # The table's numbers are those of the run itself, recomputed here.
    w = plan.omegas[-1]
    run = robot.run("camel", w, t_end=plan.t_end, settle=plan.settle, feedback="load", seed=0)
    row = d["table"]["camel"][-1]
    assert row["speed"] == run.speed and row["gaits"] == {run.gait.gait: 1}
    assert row["froude"] == pytest.approx(run.froude, rel=1e-12)
    md = (out / "report.md").read_text()
    assert "## The robot through its body" in md and "cost of transport" in md
    assert d["footfall"]["model_gait"] == "trot"  # the model at ω = 1.5 (Fig. 1e)


def test_report_fig1_gaits(report, euler_orbits):
    check_fig1_gaits(report[1], euler_orbits)


def test_report_claims(report):
    _, data = report
    assert claim(data, "gait-camel-1.5")["verdict"] == "holds"
    # The walk's 0.6935 is within the report's tolerance (0.02) of the
    # paper's 0.69, the trot's 0.6026 of 0.61; the bound's 0.5026 is not near 0.60.
    assert claim(data, "duty-walk")["verdict"] == "holds"
    assert claim(data, "duty-trot")["verdict"] == "holds"
    assert claim(data, "duty-bound")["verdict"] == "does not hold"
    assert claim(data, "horse-never-paces")["data"]["horse"].get("pace", 0) == 0
    assert claim(data, "g0-no-walk")["verdict"] == "holds"
    assert claim(data, "hysteresis")["verdict"] == "holds"
    assert claim(data, "no-gait-large-omega")["verdict"] == "does not hold"
    ids = {c["id"] for c in data["claims"]}
    for cid in ("stand-omega0", "stop-small-omega", "walk-diagonality", "resonance"):
        assert cid in ids


def test_report_sweeps(report):
    check_sweeps(report[1], "report")


def test_hysteresis_cli_json():
    r = CliRunner().invoke(
        main,
        [
            "hysteresis",
            "--preset",
            "horse",
            "--rate",
            "1e-3",
            "--json",
            "--width",
            "50",
            "--step",
            "25",
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    kinds = [(t["direction"], t["from"], t["to"]) for t in d["transitions"]]
    assert ("up", "trot", "bound") in kinds and ("down", "bound", "trot") in kinds
    for t in d["transitions"]:
        assert set(t) >= {"direction", "omega", "from", "to"}
    assert d["windows"][0]["direction"] == "up" and d["windows"][-1]["direction"] == "down"
    assert {w["gait"] for w in d["windows"]} >= {"walk", "trot", "bound"}


def test_hysteresis_cli_plot_and_errors(tmp_path):
    out = tmp_path / "sweep.png"
    r = CliRunner().invoke(
        main, ["hysteresis", "--rate", "2e-3", "--width", "50", "--step", "25", "--plot", str(out)]
    )
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:4] == b"\x89PNG"
    r = CliRunner().invoke(main, ["hysteresis", "--rate", "-1"])
    assert r.exit_code == 2 and "rate = -1.0" in r.output


def test_find_transitions_skips_short_and_irregular_runs():

    labels = (
        ["walk"] * 4
        + ["irregular"]
        + ["trot"]
        + ["walk"]
        + ["trot"] * 4
        + ["bound"] * 6
        + ["trot"] * 5
    )
    t = np.arange(len(labels), dtype=float)
    omega = t / 10
    tr = find_transitions(t, omega, labels, t_turn=13.5)
    assert [(x.direction, x.from_gait, x.to_gait) for x in tr] == [
        ("up", "walk", "trot"),
        ("up", "trot", "bound"),
        ("down", "bound", "trot"),
    ]
    assert tr[0].omega == pytest.approx((0.3 + 0.7) / 2)


def test_hysteresis_api_is_reproducible():
    a = hysteresis("camel", rate=2e-3, seed=3, width=50, step=25)[0]
    b = hysteresis("camel", rate=2e-3, seed=3, width=50, step=25)[0]
    assert a.labels == b.labels and [t.omega for t in a.transitions] == [
        t.omega for t in b.transitions
    ]


def test_report_wording_contents_and_spreads():
    from gaitmodes.reproduce.render import _contents, _slug, format_spread, plus_minus

    assert (
        format_spread({"mean": 0.694, "sd": 0.0, "min": 0.694, "max": 0.694}) == "0.694 (every run)"
    )
    assert format_spread({"mean": 0.6, "sd": 0.01, "min": 0.58, "max": 0.61}) == (
        "0.600 ± 0.010 (range 0.580–0.610)"
    )
    assert plus_minus(0.3, 0.0) == "0.300" and plus_minus(0.3, 0.05) == "0.300 ± 0.050"
    # A spread that prints as zero is printed once (was "0.694 ± 0.000 (range 0.694–0.694)").
    assert plus_minus(0.694, 1e-17) == "0.694"
    assert format_spread({"mean": 0.694, "sd": 1e-17, "min": 0.69399999, "max": 0.694}) == (
        "0.694 (every run)"
    )
    assert _slug("Fig. 1i–j: the up-and-down sweeps") == "fig-1i-j-the-up-and-down-sweeps"
    assert _contents(["# T", "## A b", "x", "## C"]) == [
        "## Contents",
        "",
        "- [A b](#a-b)",
        "- [C](#c)",
        "",
    ]


def test_the_report_explains_the_transitions_by_the_branches(report):
    _, data = report
    st = data["stability"]["presets"]
    for preset, middle in (("horse", "trot"), ("camel", "pace")):
        w = st[preset]["windows"]
        assert w[middle] and w["bound"] and w["walk"]
        # The middle gait and the bound are both stable somewhere: the loop.
        (_, hi_m), (lo_b, _) = max(w[middle], key=lambda x: x[1] - x[0]), w["bound"][0]
        assert lo_b < hi_m
        for t in st[preset]["transitions"]:
            if t["from"] == middle and t["direction"] == "up":
                assert t["omega_c"] == pytest.approx(hi_m) and t["mean"] > hi_m
    claim = next(c for c in data["claims"] if c["id"] == "transitions-at-stability-loss")
    assert claim["verdict"] in ("holds", "partly", "does not hold")
    assert "predicted" in claim["measured"]


def test_the_report_weighs_the_load_and_counts_the_basins(report):
    _, data = report
    for preset, d in data["stability"]["presets"].items():
        for direction in ("up", "down"):
            v = d["load"][direction]
            assert 0 <= v["lowest_load"] <= v["windows_with_a_choice"]
            assert len(v["not"]) == v["windows_with_a_choice"] - v["lowest_load"]
        for row in d["basins"]["rows"]:
            fr = row["fractions"]
            assert sum(f["fraction"] for f in fr.values()) == pytest.approx(1.0)
            for f in fr.values():
                lo, hi = f["ci95"]
                assert 0 <= lo <= f["fraction"] <= hi <= 1
        # At ω = 1.4 the middle gait is the only stable one: every start ends in it.
        at = next(r for r in d["basins"]["rows"] if r["omega"] == 1.4)
        middle = {"horse": "trot", "camel": "pace"}[preset]
        assert at["fractions"][middle]["fraction"] == 1.0
    claim = next(c for c in data["claims"] if c["id"] == "lowest-load")
    assert claim["verdict"] in ("holds", "partly", "does not hold")


def test_the_report_uses_marks_every_font_has_and_wraps_its_tables(report):
    from gaitmodes.reproduce.render import VERDICT_MARKS

    out, _ = report
    html = (out / "index.html").read_text()
    # No emoji (an empty box where no emoji font is installed): ✓ ✗ ◐ are text.
    for emoji in ("\u2705", "\u274c", "\u26a0", "\ufe0f"):
        assert emoji not in html
    assert f"{VERDICT_MARKS['holds']} holds" in html
    assert f"{VERDICT_MARKS['does not hold']} <strong>does not hold</strong>" in html
    assert html.count("<table>") == html.count('<div class="wide"><table>') > 0
    assert "name='viewport'" in html


def test_the_report_does_not_scroll_sideways_at_420_px(report):
    import os
    import shutil

    sync_api = pytest.importorskip("playwright.sync_api")
    chromium = os.environ.get("GAITMODES_CHROMIUM") or shutil.which("chromium")
    if chromium is None:
        pytest.skip("no Chromium (apt-get install chromium)")
    out, _ = report
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            page = b.new_page(viewport={"width": 420, "height": 800})
            page.goto((out / "index.html").as_uri())
            wide = page.evaluate(
                "document.documentElement.scrollWidth - document.documentElement.clientWidth"
            )
            assert wide <= 0, f"the page scrolls sideways by {wide} px at 420 px"
            # No text drawn in a fallback box: each character of the page, drawn in
            # the page's font, differs from a code point no font has (U+10FFFD).
            missing = page.evaluate(MISSING_GLYPHS)
            assert missing == [], missing
        finally:
            b.close()


MISSING_GLYPHS = r"""() => {
  const font = getComputedStyle(document.body).font.replace(/\d+(\.\d+)?px/, '32px');
  const c = document.createElement('canvas'); c.width = 48; c.height = 48;
  const g = c.getContext('2d', {willReadFrequently: true});
  const pixels = (ch) => { g.clearRect(0, 0, 48, 48); g.font = font; g.fillText(ch, 4, 36);
                           return g.getImageData(0, 0, 48, 48).data.join(','); };
  const box = pixels('\u{10FFFD}');
  const text = document.body.innerText;
  const seen = new Set([...text].filter((ch) => ch.trim() && ch.codePointAt(0) > 127));
  return [...seen].filter((ch) => pixels(ch) === box)
                  .map((ch) => 'U+' + ch.codePointAt(0).toString(16).toUpperCase());
}"""
