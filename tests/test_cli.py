"""The command line: JSON output, readable tables, plots, errors."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from gaitmodes.cli import main


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_simulate_json():
    r = run("simulate", "--preset", "camel", "--omega", 1.5, "--t-end", 3000, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["gait"] == "pace"
    assert len(d["duty_factor"]) == len(d["phase_lag"]) == len(d["lock"]) == 4
    assert d["phase_lag"][0] == 0.0
    assert 5.5 < d["stride_period"] < 6.5
    assert d["params"]["gamma_P"] == 1.8
    assert d["omega"] == 1.5 and d["dt"] == 0.01 and d["method"] == "euler"


def test_simulate_set_and_table():
    r = run(
        "simulate", "--omega", 1.5, "--t-end", 2000, "--set", "gamma_P=1.8", "--set", "gamma_T=2.0"
    )
    assert r.exit_code == 0, r.output
    assert "pace" in r.output and "duty factor" in r.output


def test_simulate_plot(tmp_path):
    for name in ("f.png", "f.svg"):
        out = tmp_path / name
        r = run("simulate", "--omega", 3.0, "--t-end", 500, "--window", 100, "--plot", out)
        assert r.exit_code == 0, r.output
        data = out.read_bytes()
        assert data[:4] == b"\x89PNG" if name.endswith("png") else b"<svg" in data[:500]


def test_omega_knots_and_stance_init():
    r = run(
        "simulate",
        "--omega",
        "0:0.7,1000:3.0",
        "--t-end",
        2000,
        "--window",
        300,
        "--init",
        "stance",
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["omega"] == [[0.0, 0.7], [1000.0, 3.0]]
    # From equal phases at σ = 0 nothing breaks the symmetry: every mode's
    # forcing Σ n_iX sin θ cancels, so the legs stay together (a pronk).
    assert d["gait"] == "pronk"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--dt", "-1"], "dt = -1.0: allowed a finite number > 0"),
        (["--set", "gamma_X=1"], "gamma_X: unknown parameter"),
        (["--set", "gamma_P"], "expected NAME=VALUE"),
        (["--set", "k_B=abc"], "not a number"),
        (["--omega", "fast"], "expected a number or knots"),
        (["--omega", "__import__('os')"], "expected a number or knots"),
        (["--dt", "0.3"], "stability limit of mode B"),
    ],
)
def test_cli_errors(args, message):
    r = run("simulate", "--t-end", 30, "--window", 3, *args)
    assert r.exit_code == 2
    assert message in r.output


def test_ensemble_json():
    r = run("ensemble", "--omega", 1.5, "--n", 8, "--t-end", 3000, "--json", "--no-progress")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["n"] == 8
    assert sum(v["fraction"] for v in d["gaits"].values()) == pytest.approx(1.0)
    assert d["gaits"]["trot"]["count"] == 8
    assert len(d["gaits"]["trot"]["duty_factor"]) == 4


def test_ensemble_table():
    r = run("ensemble", "--omega", 3.0, "--n", 4, "--t-end", 1000, "--no-progress")
    assert r.exit_code == 0, r.output
    assert "bound" in r.output and "1.000" in r.output


def test_installed_entry_point():
    exe = Path(sys.executable).parent / "gaitmodes"
    out = subprocess.run(
        [exe, "simulate", "--omega", "0.7", "--t-end", "3000", "--json"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONWARNINGS": "error"},
    )
    assert json.loads(out.stdout)["gait"] == "walk"


def test_demo(tmp_path):
    r = run("demo", "--out", tmp_path, "--t-end", 2000)
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["gait"] for s in summary] == ["walk", "trot", "bound"]
    assert (tmp_path / "horse_omega1.5.png").stat().st_size > 10_000
    assert (tmp_path / "horse_omega3.svg").exists()


def test_cli_start_up_imports_nothing_heavy():
    # simulate/ensemble must not pay for plotting, xarray, zarr or dask at start-up.
    code = "import sys, gaitmodes.cli; print(sorted(m for m in ('xarray', 'matplotlib', 'zarr', 'dask', 'distributed') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
