"""`gaitmodes reproduce` as `make reproduce` runs it: the full report's numbers.

Apart from the quick report's tests (test_reproduce.py) so that the two
reports are built side by side when the suite runs on several workers.
"""

import json

import pytest
from click.testing import CliRunner

from conftest import PAPER_GAITS
from gaitmodes.cli import main
from report_checks import check_fig1_gaits, check_sweeps


@pytest.fixture(scope="module")
def full_report(tmp_path_factory):
    # The report `make reproduce` writes (a few minutes on 2 cores).
    out = tmp_path_factory.mktemp("full")
    r = CliRunner().invoke(main, ["reproduce", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "report.json").read_text())
    # What it prints is the report's claims, one line each.
    for c in data["claims"]:
        assert f"{c['verdict']:>14}  {c['claim']}" in r.output
    return out, data


def test_full_report_fig1_gaits(full_report, euler_orbits):
    check_fig1_gaits(full_report[1], euler_orbits)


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
        # Tightened (issue 25): each transition within its delay, twice the
        # seeds' spread or the windows' resolution of the predicted ω, no
        # fixed 0.05. The horse's walk→trot comes at 1.158, 0.036 before the
        # predicted 1.194 (the walk's end is 1.184): the noise carries it
        # over where its leading multiplier nears 1. The other seven hold.
        "transitions-at-stability-loss": "partly",
        # Up, the sweep keeps the middle gait where the bound's load is lower;
        # down, it takes the lower load: inside the loop it cannot hold both ways.
        "lowest-load": "partly",
    }
    assert (out / "index.html").stat().st_size > 100_000


def test_full_report_sweeps(full_report):
    check_sweeps(full_report[1], "full_report")
