"""`gaitmodes reproduce --quick` and `gaitmodes hysteresis`: the report's numbers, not only its files."""

import json

import pytest
from click.testing import CliRunner

from gaitmodes.cli import main
from gaitmodes.hysteresis import find_transitions, hysteresis


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = CliRunner().invoke(main, ["reproduce", "--quick", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    return out, json.loads((out / "report.json").read_text())


def claim(data, cid):
    [c] = [c for c in data["claims"] if c["id"] == cid]
    return c


def test_report_files(report):
    out, data = report
    html = (out / "index.html").read_text()
    assert html.count("data:image/png;base64,") == 8  # six footfalls, two sweeps, all embedded
    assert 'src="figures/' not in html  # nothing loaded from disk or network
    md = (out / "report.md").read_text()
    assert "## Claim by claim" in md and "does not hold" in md
    for c in data["fig1_gaits"]["cases"]:
        for name in c["figure"]:
            assert (out / "figures" / name).stat().st_size > 5_000
    assert data["version"] and data["plan"]["method"] == "euler" and data["plan"]["dt"] == 0.01


def test_report_fig1_gaits(report):
    _, data = report
    got = {(c["preset"], c["omega"]): c for c in data["fig1_gaits"]["cases"]}
    for (preset, omega), gait in {
        ("horse", 0.7): "walk",
        ("horse", 1.5): "trot",
        ("horse", 3.0): "bound",
        ("camel", 1.5): "pace",
    }.items():
        c = got[(preset, omega)]
        assert c["labels"] == [gait] * data["plan"]["seeds"]
    assert got[("horse", 0.7)]["duty_factor"]["mean"] == pytest.approx(0.69, abs=0.01)
    assert got[("horse", 1.5)]["duty_factor"]["mean"] == pytest.approx(0.60, abs=0.01)
    assert got[("horse", 3.0)]["duty_factor"]["mean"] == pytest.approx(0.50, abs=0.01)


def test_report_claims(report):
    _, data = report
    assert claim(data, "gait-camel-1.5")["verdict"] == "holds"
    assert claim(data, "duty-walk")["verdict"] == "holds"
    # Measured 0.50 against the paper's 0.60: said plainly.
    assert claim(data, "duty-bound")["verdict"] == "does not hold"
    assert claim(data, "horse-never-paces")["data"]["horse"].get("pace", 0) == 0
    assert claim(data, "g0-no-walk")["verdict"] == "holds"
    assert claim(data, "hysteresis")["verdict"] == "holds"
    assert claim(data, "no-gait-large-omega")["verdict"] == "does not hold"
    ids = {c["id"] for c in data["claims"]}
    for cid in ("stand-omega0", "stop-small-omega", "walk-diagonality", "resonance"):
        assert cid in ids


def test_report_sweeps(report):
    _, data = report
    horse = data["fig1_sweeps"]["presets"]["horse"]
    tr = {(t["direction"], t["from"], t["to"]): t for t in horse["transitions"]}
    up, down = tr[("up", "trot", "bound")], tr[("down", "bound", "trot")]
    assert up["mean"] > down["mean"] + 0.3
    assert 2.0 < up["mean"] < 2.8
    assert horse["hysteresis"]["trot/bound"]["mean"] == pytest.approx(
        up["mean"] - down["mean"], abs=1e-9
    )
    camel = data["fig1_sweeps"]["presets"]["camel"]
    assert any(t["to"] == "pace" for t in camel["transitions"])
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
