"""The command line: every option reaches the run, and what it prints is what
the Python API computes (compared value for value), plus errors and exit codes."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
import reference as ref
from gaitmodes.cli import main
from gaitmodes.jsonable import json_ready
from gaitmodes.ramps import hysteresis

EXE = Path(sys.executable).parent / "gaitmodes"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def cli_json(*args):
    r = run(*args, "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def api_json(d):
    """What the CLI's JSON of an API result is (NaN as null, tuples as lists)."""
    return json.loads(json.dumps(json_ready(d), allow_nan=False))


def test_version():
    # The version the package was built with, as Cargo.toml declares it (the one
    # place: pyproject.toml's version is dynamic).
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    root = Path(__file__).resolve().parents[1]
    declared = tomllib.loads((root / "Cargo.toml").read_text())["workspace"]["package"]["version"]
    r = run("--version")
    assert r.exit_code == 0
    assert r.output.strip() == f"gaitmodes, version {declared}"
    assert gm.__version__ == declared


def test_simulate_json():
    d = cli_json("simulate", "--preset", "camel", "--omega", 1.5, "--t-end", 3000)
    assert d["gait"] == "pace"
    assert d["phase_lag"][0] == 0.0 and d["legs"] == ["LF", "RF", "LH", "RH"]
    assert d["params"]["gamma_P"] == 1.8 and d["params"]["gamma_T"] == 2.0
    assert d["omega"] == 1.5 and d["dt"] == 0.01 and d["method"] == "euler"
    # The pace the equations settle on under Euler at dt = 0.01, measured by
    # the independent reference from the run's own final state.
    sim = gm.simulate("camel", 1.5, t_end=3000, record="none")
    o = ref.stepped_orbit(ref.params("camel"), 1.5, sim.final_state, "euler", 0.01, strides=8)
    assert d["stride_period"] == pytest.approx(o["stride_period"], rel=5e-7)
    np.testing.assert_allclose(d["duty_factor"], o["duty_factor"], atol=5e-6)
    assert d == api_json(sim.to_dict())


STANCE = 1.5 * math.pi
COUPLING = [[-1.0, -0.5, -1.0], [1.0, 1.0, -1.0], [-1.0, 1.0, 1.2], [1.0, -1.0, 1.0]]

# CLI options and the API arguments they stand for.
SIMULATE_OPTIONS = [
    (["--sigma", "0.05", "--seed", "7"], {"sigma": 0.05, "seed": 7}),
    (["--seed", "12"], {"seed": 12}),
    (["--method", "heun", "--dt", "0.02"], {"method": "heun", "dt": 0.02}),
    (["--method", "rk4"], {"method": "rk4"}),
    (["--init", "1.0"], {"init": 1.0}),
    (["--init", "stance", "--sigma", "0.02"], {"init": STANCE, "sigma": 0.02}),
    (["--set", f"n={json.dumps(COUPLING)}"], {"coupling": COUPLING}),
    (["--set", "gamma_P=1.8", "--set", "gamma_T=2.0"], {"gamma_P": 1.8, "gamma_T": 2.0}),
    (["--set", "sigma=0.03", "--sigma", "0.04"], {"sigma": 0.04}),
    (["--omega", "0:0.7,300:3.0"], {"omega": gm.Schedule([(0, 0.7), (300, 3.0)])}),
    (["--window", "100"], {"window": 100.0}),
    (["--preset", "camel"], {"model": "camel"}),
]
BASE = {"model": "horse", "omega": 1.5, "t_end": 600.0, "window": 200.0}


@pytest.mark.parametrize(("args", "kwargs"), SIMULATE_OPTIONS)
def test_simulate_options_reach_the_run(args, kwargs):
    d = cli_json("simulate", "--t-end", 600, "--window", 200, *args)
    kw = {**BASE, **kwargs}
    sim = gm.simulate(kw.pop("model"), kw.pop("omega"), record="none", **kw)
    assert d == api_json(sim.to_dict())
    # ... and the option changed the run.
    default = gm.simulate("horse", 1.5, t_end=600.0, window=200.0, record="none")
    assert d != api_json(default.to_dict())


def test_init_stance_is_three_halves_pi():
    # The documented meaning, value for value...
    a = cli_json("simulate", "--t-end", 300, "--window", 100, "--init", "stance")
    b = cli_json("simulate", "--t-end", 300, "--window", 100, "--init", repr(STANCE))
    assert a == b
    # ... and its events: all legs together at σ = 0 (modes never excited,
    # each leg dθ/dt = ω - g cos θ). From stance (3π/2) a leg lifts off at 2π
    # after ∫ dθ/(ω - g cos θ) over [3π/2, 2π] and lands at 3π a further half
    # period later; from π/2 (swing) it would land first.
    omega, g = 1.5, 0.5
    from scipy.integrate import quad

    lift = quad(lambda th: 1 / (omega - g * np.cos(th)), 1.5 * np.pi, 2 * np.pi)[0]
    land = lift + np.pi / np.sqrt(omega**2 - g**2)
    t_end = round((lift + land) / 2, 2)  # between the first lift-off and touchdown
    d = cli_json("simulate", "--t-end", t_end, "--window", t_end, "--init", "stance")
    assert d["n_touchdowns"] == [0, 0, 0, 0]
    d = cli_json("simulate", "--t-end", round(land + 0.05, 2), "--window", 2, "--init", "stance")
    assert d["n_touchdowns"] == [1, 1, 1, 1]


def test_simulate_set_and_table():
    r = run(
        "simulate", "--omega", 1.5, "--t-end", 2000, "--set", "gamma_P=1.8", "--set", "gamma_T=2.0"
    )
    assert r.exit_code == 0, r.output
    sim = gm.simulate("horse", 1.5, t_end=2000, gamma_P=1.8, gamma_T=2.0, record="none")
    g = sim.gait
    assert r.output.startswith(f"pace   {sim.params_label()}, ω = 1.5, euler, dt = 0.01")
    # The table's numbers are the gait's, rounded as shown.
    rows = {
        line.split("│")[1].strip(): [c.strip() for c in line.split("│")[2:-1]]
        for line in r.output.splitlines()
        if line.count("│") == 6
    }
    assert rows["duty factor"] == [f"{x:.2f}" for x in g.duty_factor]
    assert rows["lag behind LF"] == [f"{x:.2f}" for x in g.phase_lag]
    assert rows["lock"] == [f"{x:.3f}" for x in g.lock]
    assert f"stride period {g.stride_period:.3f}" in r.output
    assert f"limb phase {g.limb_phase:.3f}" in r.output


def test_simulate_plot(tmp_path):
    for name in ("f.png", "f.svg"):
        out = tmp_path / name
        r = run("simulate", "--omega", 3.0, "--t-end", 500, "--window", 100, "--plot", out)
        assert r.exit_code == 0, r.output
        data = out.read_bytes()
        assert data[:4] == b"\x89PNG" if name.endswith("png") else b"<svg" in data[:500]
        assert f"footfall diagram: {out}" in r.output


@pytest.mark.parametrize(("span", "drawn"), [(None, 30.0), (10.0, 10.0), (500.0, 100.0)])
def test_plot_span(tmp_path, monkeypatch, span, drawn):
    # The footfall diagram shows the last SPAN time units (30 by default),
    # never more than the recorded window.
    import gaitmodes.plot

    seen = {}
    monkeypatch.setattr(
        gaitmodes.plot, "save_footfall", lambda sim, path, window: seen.update(window=window)
    )
    args = ["simulate", "--t-end", 500, "--window", 100, "--plot", tmp_path / "f.png"]
    r = run(*args, *([] if span is None else ["--plot-span", span]))
    assert r.exit_code == 0, r.output
    assert seen["window"] == (500.0 - drawn, 500.0)


def test_omega_knots_and_stance_init():
    d = cli_json(
        "simulate",
        "--omega",
        "0:0.7,1000:3.0",
        "--t-end",
        2000,
        "--window",
        300,
        "--init",
        "stance",
    )
    assert d["omega"] == [[0.0, 0.7], [1000.0, 3.0]]
    # From equal phases at σ = 0 nothing breaks the symmetry: every mode's
    # forcing Σ n_iX sin θ cancels, so the legs stay together (a pronk).
    assert d["gait"] == "pronk"
    assert d["mode_amplitude"] == {"P": 0.0, "T": 0.0, "B": 0.0}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--dt", "-1"], "error: --dt = -1.0: allowed a finite number > 0"),
        (["--set", "gamma_X=1"], "error: --set NAME = 'gamma_X': allowed one of g, gamma_P"),
        (["--set", "gamma_P"], "error: --set = 'gamma_P': allowed NAME=VALUE"),
        (["--set", "k_B=abc"], "error: --set k_B = 'abc': allowed a number"),
        (["--set", "n=[[1,2]]"], "allowed shape (4, 3) (legs x modes), not (1, 2)"),
        (["--set", "n=[[1,2"], "error: --set n = '[[1,2': allowed a 4x3 JSON matrix"),
        (["--omega", "fast"], "error: --omega = 'fast': allowed a number or knots"),
        (["--omega", "__import__('os')"], "allowed a number or knots"),
        (["--omega", "0:1,0:2"], "knot times strictly increasing"),
        (["--dt", "0.3"], "stability limit of mode B"),
        (["--init", "upright"], "allowed 'random', 'stance', or a phase"),
        (["--method", "rk4", "--sigma", "0.1"], "method 'rk4' is deterministic"),
        (["--seed", "-1"], "error: --seed = -1: allowed an integer 0 <= seed <= 2**64 - 1"),
        (["--window", "50"], "error: --window = 50.0: allowed 0 < window <= t_end"),
    ],
)
def test_cli_errors(args, message):
    r = run("simulate", "--t-end", 30, "--window", 3, *args)
    assert r.exit_code == 2, r.output
    assert message in r.output
    assert "Traceback" not in r.output
    assert r.output.count("\n") == 1, r.output


def test_cli_numerical_failure_exits_1():
    r = run("simulate", "--t-end", 10, "--window", 5, "--set", f"n={json.dumps([[1e200] * 3] * 4)}")
    assert r.exit_code == 1
    assert "went non-finite" in r.output


ENSEMBLE_OPTIONS = [
    (["--sigma", "0.05", "--seed", "3"], {"sigma": 0.05, "seed": 3}),
    (["--method", "rk4"], {"method": "rk4"}),
    (["--method", "heun", "--sigma", "0.02"], {"method": "heun", "sigma": 0.02}),
    (["--init", "1.0", "--sigma", "0.05"], {"init": 1.0, "sigma": 0.05}),
    (["--set", f"n={json.dumps(COUPLING)}"], {"coupling": COUPLING}),
    (["--preset", "camel", "--omega", "0.7"], {"model": "camel", "omega": 0.7}),
]


@pytest.mark.parametrize(("args", "kwargs"), ENSEMBLE_OPTIONS)
def test_ensemble_options_reach_the_run(args, kwargs):
    d = cli_json("ensemble", "--n", 24, "--t-end", 600, "--window", 200, "--no-progress", *args)
    kw = {"model": "horse", "omega": 1.5, "n": 24, "t_end": 600.0, "window": 200.0, **kwargs}
    ens = gm.ensemble(kw.pop("model"), kw.pop("omega"), **kw)
    assert d == api_json(ens.to_dict())
    default = gm.ensemble("horse", 1.5, n=24, t_end=600.0, window=200.0)
    assert d != api_json(default.to_dict())


def test_ensemble_json_and_threads():
    one = cli_json("ensemble", "--omega", 1.5, "--n", 40, "--t-end", 1000, "--threads", 1)
    two = cli_json("ensemble", "--omega", 1.5, "--n", 40, "--t-end", 1000, "--threads", 2)
    assert one == two  # the same numbers whatever the threads
    assert one["n"] == 40
    assert sum(v["count"] for v in one["gaits"].values()) == 40
    assert sum(v["fraction"] for v in one["gaits"].values()) == pytest.approx(1.0)
    ens = gm.ensemble("horse", 1.5, n=40, t_end=1000)
    assert one == api_json(ens.to_dict())


def test_ensemble_progress_goes_to_stderr():
    r = CliRunner().invoke(
        main, ["ensemble", "--n", "300", "--t-end", "100", "--json", "--progress"]
    )
    assert r.exit_code == 0
    d = json.loads(r.stdout)
    quiet = cli_json("ensemble", "--n", 300, "--t-end", 100, "--no-progress")
    assert d == quiet
    assert r.stdout.startswith("{")  # nothing of the bar on stdout


def test_ensemble_table():
    r = run("ensemble", "--omega", 3.0, "--n", 4, "--t-end", 1000, "--no-progress")
    assert r.exit_code == 0, r.output
    ens = gm.ensemble("horse", 3.0, n=4, t_end=1000)
    period = ens.summary()["gaits"]["bound"]["stride_period"]
    assert "bound" in r.output and "1.000" in r.output and f"{period:.3f}" in r.output
    assert r.output.startswith("4 trajectories, horse, ω = 1.5".replace("1.5", "3.0"))


@pytest.mark.subprocess
def test_installed_entry_point():
    out = subprocess.run(
        [EXE, "simulate", "--omega", "0.7", "--t-end", "3000", "--json"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONWARNINGS": "error"},
    )
    d = json.loads(out.stdout)
    assert d["gait"] == "walk"
    assert d == api_json(gm.simulate("horse", 0.7, t_end=3000, record="none").to_dict())


def test_demo(tmp_path):
    r = run("demo", "--out", tmp_path, "--t-end", 2000)
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["gait"] for s in summary] == ["walk", "trot", "bound"]
    for s, omega in zip(summary, (0.7, 1.5, 3.0), strict=True):
        sim = gm.simulate("horse", omega, t_end=2000, window=300.0, seed=1)
        assert s == api_json(sim.to_dict())
    assert (tmp_path / "horse_omega1.5.png").stat().st_size > 10_000
    assert (tmp_path / "horse_omega3.svg").exists()


HYSTERESIS_OPTIONS = [
    (
        ["--preset", "camel", "--rate", "2e-3", "--width", "40", "--step", "20", "--seed", "3"],
        {"model": "camel", "rate": 2e-3, "width": 40.0, "step": 20.0, "seed": 3},
    ),
    (
        ["--from", "0.5", "--to", "2.0", "--rate", "2e-3", "--sigma", "0.02"],
        {"omega_range": (0.5, 2.0), "rate": 2e-3, "sigma": 0.02},
    ),
    (  # the old names of --from/--to, kept for one release
        ["--omega-min", "0.5", "--omega-max", "2.0", "--rate", "2e-3"],
        {"omega_range": (0.5, 2.0), "rate": 2e-3},
    ),
    (
        ["--rate", "2e-3", "--method", "heun", "--dt", "0.02", "--init", "2.0"],
        {"rate": 2e-3, "method": "heun", "dt": 0.02, "init": 2.0},
    ),
    (["--rate", "2e-3", "--set", "k_B=15"], {"rate": 2e-3, "k_B": 15.0}),
    (["--rate", "2e-3", "--set", "sigma=0.03"], {"rate": 2e-3, "sigma": 0.03}),
    (
        ["--rate", "2e-3", "--set", "sigma=0.03", "--sigma", "0.02"],
        {"rate": 2e-3, "sigma": 0.02},
    ),
    (["--rate", "2e-3", "--set", f"n={json.dumps(COUPLING)}"], {"rate": 2e-3, "n": COUPLING}),
]


@pytest.mark.parametrize(("args", "kwargs"), HYSTERESIS_OPTIONS)
def test_hysteresis_options_reach_the_sweep(args, kwargs):
    d = cli_json("hysteresis", "--width", 50, "--step", 25, *args)
    kw = {"model": "horse", "width": 50.0, "step": 25.0, **kwargs}
    [sweep] = hysteresis(kw.pop("model"), **kw)
    want = {**sweep.to_dict(), "dt": kw.get("dt", 0.01), "method": kw.get("method", "euler")}
    assert d == api_json({**want, "rate": kw["rate"]})
    # The schedule and the windows the options ask for.
    lo, hi = kw.get("omega_range", (0.35, 3.0))
    span = (hi - lo) / kw["rate"]
    np.testing.assert_allclose(np.array(d["omega"]), [[0, lo], [span, hi], [2 * span, lo]])
    t = np.array([w["t"] for w in d["windows"]])
    np.testing.assert_allclose(np.diff(t), kw["step"])
    assert t[0] == pytest.approx(kw["width"] / 2)


@pytest.mark.subprocess
def test_sweep_cli_workers(tmp_path):
    # A local cluster of two worker processes: the same numbers as in-process.
    from test_sweep import SMALL

    spec = tmp_path / "spec.toml"
    spec.write_text(SMALL)
    codes = gm.sweep(SMALL, tmp_path / "api")["gait"].values
    w = cli_json("sweep", spec, "--out", tmp_path / "w", "--workers", 2, "--no-progress")
    assert w["gaits"] == {"walk": 2, "trot": 2, "bound": 2}
    np.testing.assert_array_equal(gm.open_sweep(tmp_path / "w")["gait"].values, codes)


def test_sweep_cli_format_scheduler_and_resume(tmp_path):
    from distributed import LocalCluster

    from test_sweep import SMALL

    spec = tmp_path / "spec.toml"
    spec.write_text(SMALL)
    local = gm.sweep(SMALL, tmp_path / "api")
    codes = local["gait"].values

    d = cli_json("sweep", spec, "--out", tmp_path / "nc", "--format", "netcdf", "--no-progress")
    assert d["out"] == str(tmp_path / "nc" / "sweep.nc")
    import xarray as xr

    with xr.open_dataset(tmp_path / "nc" / "sweep.nc", engine="scipy") as nc:
        np.testing.assert_array_equal(nc["gait"].values, codes)
    assert d["gaits"] == {"walk": 2, "trot": 2, "bound": 2}
    assert d["spec_digest"] == local.attrs["spec_digest"]

    w = cli_json("sweep", spec, "--out", tmp_path / "w", "--no-progress", "--threads", 1)
    assert w["gaits"] == d["gaits"]
    np.testing.assert_array_equal(gm.open_sweep(tmp_path / "w")["gait"].values, codes)

    # Its HTTP server on a free port: 8787, the default, is taken by another test at once.
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0"
    ) as cluster:
        s = cli_json(
            "sweep",
            spec,
            "--out",
            tmp_path / "s",
            "--scheduler",
            cluster.scheduler_address,
            "--no-progress",
        )
    assert s["gaits"] == d["gaits"]

    # Resuming a finished sweep recomputes nothing and reports the same.
    again = cli_json("sweep", spec, "--out", tmp_path / "w", "--resume", "--no-progress")
    assert again == {**w}
    r = run("sweep", spec, "--out", tmp_path / "w", "--no-progress")
    assert r.exit_code == 2 and "allowed a new or empty folder (or --resume" in r.output
    other = tmp_path / "other.toml"
    other.write_text(SMALL.replace("seeds = 2", "seeds = 3"))
    r = run("sweep", other, "--out", tmp_path / "w", "--resume", "--no-progress")
    assert r.exit_code == 2 and "different spec" in r.output
    r = run("sweep", spec, "--out", tmp_path / "x", "--scheduler", "tcp://h:1", "--workers", 2)
    assert r.exit_code == 2 and "no --workers with --scheduler" in r.output
    assert not (tmp_path / "x").exists()


@pytest.mark.subprocess
def test_cli_start_up_imports_nothing_heavy():
    # simulate/ensemble must not pay for plotting, xarray, zarr or dask at start-up.
    code = "import sys, gaitmodes.cli; print(sorted(m for m in ('xarray', 'matplotlib', 'zarr', 'dask', 'distributed') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
