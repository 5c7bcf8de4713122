"""The benchmark harness works (tiny sizes); benchmarks themselves never run as tests."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benches" / "run.py"


@pytest.mark.subprocess
def test_bench_harness_smoke(tmp_path):
    out = tmp_path / "RESULTS.md"
    r = subprocess.run(
        [sys.executable, str(BENCH), "--smoke", "--peers", "gaitmodes,numpy", "--write", str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "check  gaitmodes: gait trot" in r.stdout
    assert "check      numpy: gait trot" in r.stdout  # the peer agrees before it is timed
    text = out.read_text()
    assert "| B | σ | gaitmodes (traj-steps/s) | numpy (traj-steps/s) | gaitmodes / numpy |" in text
    rows = [
        line for line in text.splitlines() if line.startswith("| 1 |") or line.startswith("| 8 |")
    ]
    assert len(rows) == 4 and all(line.rstrip().endswith("× |") for line in rows)


@pytest.mark.subprocess
def test_analysis_bench_smoke():
    script = BENCH.parent / "analysis.py"
    r = subprocess.run(
        [sys.executable, str(script), "--n", "64", "--rounds", "1"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert r.stdout.startswith("n = 64: engine ") and "x (median of 1;" in r.stdout
