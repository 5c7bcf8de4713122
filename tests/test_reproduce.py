"""`gaitmodes reproduce` (quick and full) and `gaitmodes hysteresis`: the report's numbers, not only its files."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PAPER_GAITS
from gaitmodes.cli import main
from gaitmodes.hysteresis import find_transitions, hysteresis


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = CliRunner().invoke(main, ["reproduce", "--quick", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    return out, json.loads((out / "report.json").read_text())


@pytest.fixture(scope="module")
def full_report(tmp_path_factory):
    # The report `make reproduce` writes (about 25 s on 2 cores).
    out = tmp_path_factory.mktemp("full")
    r = CliRunner().invoke(main, ["reproduce", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "report.json").read_text())
    # What it prints is the report's claims, one line each.
    for c in data["claims"]:
        assert f"{c['verdict']:>14}  {c['claim']}" in r.output
    return out, data


def claim(data, cid):
    [c] = [c for c in data["claims"] if c["id"] == cid]
    return c


def test_report_files(report):
    out, data = report
    html = (out / "index.html").read_text()
    # six footfalls, two sweeps, two bifurcation diagrams, the plane, all embedded
    assert html.count("data:image/png;base64,") == 11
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


@pytest.mark.parametrize("which", ["report", "full_report"])
def test_report_fig1_gaits(request, euler_orbits, which):
    _, data = request.getfixturevalue(which)
    got = {(c["preset"], c["omega"]): c for c in data["fig1_gaits"]["cases"]}
    assert len(got) == 6
    for (preset, omega), gait in PAPER_GAITS.items():
        c = got[(preset, omega)]
        # The paper's gait, every seed.
        assert c["labels"] == [gait] * data["plan"]["seeds"]
        # The mean duty factor over legs and seeds is the Euler orbit's
        # (reference; a walk and its mirror image have the same mean).
        want = float(np.mean(euler_orbits[preset, omega]["duty_factor"]))
        assert c["duty_factor"]["mean"] == pytest.approx(want, abs=5e-6)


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


def test_full_report_claims(full_report):
    out, data = full_report
    assert data["quick"] is False and data["plan"]["seeds"] == 8
    assert data["plan"]["sweep_rate"] == 1e-4  # the paper's 0.0001 per time unit
    verdicts = {c["id"]: c["verdict"] for c in data["claims"]}
    # Measured (regression): the verdicts of the full report as of this
    # version; each is argued in the report itself.
    assert verdicts == {
        **{f"gait-{p}-{w:g}": "holds" for p, w in PAPER_GAITS},
        "duty-walk": "holds",
        "duty-trot": "holds",
        "duty-bound": "does not hold",
        "stand-omega0": "partly",
        "stop-small-omega": "holds",
        "no-gait-large-omega": "does not hold",
        "g0-no-walk": "holds",
        "horse-never-paces": "holds",
        "hysteresis": "holds",
        "walk-diagonality": "holds",
        "resonance": "holds",
        "transitions-at-stability-loss": "holds",
        # Up, the sweep keeps the middle gait where the bound's load is lower;
        # down, it takes the lower load: inside the loop it cannot hold both ways.
        "lowest-load": "partly",
    }
    assert (out / "index.html").stat().st_size > 100_000


# Transition points along the sweeps: measured (regression). They depend on
# the noise of each seed, and the engine's noise is bit-reproducible, so
# they are exact; the resolution of the analysis windows in ω is rate × step
# (0.025 in the quick report, 0.01 in the full one), a change of the model or
# of the analysis moves them by that or more.
SWEEP_POINTS = {
    "report": {
        "horse": [
            ("up", "walk", "trot", 1.2125),
            ("up", "trot", "bound", 2.45625),
            ("down", "bound", "trot", 1.8),
            ("down", "trot", "walk", 1.0125),
        ],
        "camel": [
            ("up", "walk", "pace", 1.0),
            ("up", "pace", "bound", 2.43125),
            ("down", "bound", "pace", 1.8),
            ("down", "pace", "walk", 0.825),
        ],
    },
    "full_report": {
        "horse": [
            ("up", "walk", "trot", 1.1583333333333),
            ("up", "trot", "bound", 2.4066666666667),
            ("down", "bound", "trot", 1.8658333333333),
            ("down", "trot", "walk", 1.09),
        ],
        "camel": [
            ("up", "walk", "pace", 0.9616666666667),
            ("up", "pace", "bound", 2.39),
            ("down", "bound", "pace", 1.8483333333333),
            ("down", "pace", "walk", 0.87),
        ],
    },
}


@pytest.mark.parametrize("which", ["report", "full_report"])
def test_report_sweeps(request, which):
    _, data = request.getfixturevalue(which)
    seeds = data["plan"]["sweep_seeds"]
    for preset, want in SWEEP_POINTS[which].items():
        s = data["fig1_sweeps"]["presets"][preset]
        got = [(t["direction"], t["from"], t["to"], t["mean"]) for t in s["transitions"]]
        assert [g[:3] for g in got] == [w[:3] for w in want]
        for g, w in zip(got, want, strict=True):
            assert g[3] == pytest.approx(w[3], abs=1e-9), (preset, g)
        assert all(t["n"] == seeds for t in s["transitions"])
        # Each loop's width is its up minus its down transition, seed by seed.
        up = {(t["from"], t["to"]): t for t in s["transitions"] if t["direction"] == "up"}
        for name, loop in s["hysteresis"].items():
            a, b = name.split("/")
            down = next(t for t in s["transitions"] if (t["from"], t["to"]) == (b, a))
            assert loop["mean"] == pytest.approx(up[(a, b)]["mean"] - down["mean"], abs=1e-9)
            assert loop["mean"] > 0  # the loops of Fig. 1i-j open the same way
    # From equal phases without noise the legs never separate.
    s0 = data["sensitivity"]["sweeps"][0]
    assert s0["sigma"] == 0.0 and set(s0["gaits_seen"]) <= {"pronk", "stand", "irregular"}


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
    import numpy as np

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
    from gaitmodes.reproduce.render import _contents, _pm, _slug, _spread

    assert _spread({"mean": 0.694, "sd": 0.0, "min": 0.694, "max": 0.694}) == "0.694 (every run)"
    assert _spread({"mean": 0.6, "sd": 0.01, "min": 0.58, "max": 0.61}) == (
        "0.600 ± 0.010 (range 0.580–0.610)"
    )
    assert _pm(0.3, 0.0) == "0.300" and _pm(0.3, 0.05) == "0.300 ± 0.050"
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
