"""Sweeps: spec validation, the dataset, chunking, kill and resume, Dask, failures."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes import ConfigError
from gaitmodes.cli import main
from gaitmodes.gait import GAITS
from gaitmodes.sweeps import gait_fractions, load_spec, open_sweep, sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SMALL = """
preset = "horse"
[params]
sigma = 0.0
[grid]
omega = [0.7, 1.5, 3.0]
[run]
seeds = 2
t_end = 1500.0
window = 200.0
"""

VARS = (
    "gait",
    "status",
    "duty_factor",
    "phase_lag",
    "lock",
    "stride_period",
    "limb_phase",
    "mode_amplitude",
)


def assert_same(a, b):
    for v in VARS:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


def test_small_sweep_dataset(tmp_path):
    ds = sweep(SMALL, tmp_path)
    assert dict(ds["gait"].sizes) == {"omega": 3, "seed": 2}
    assert ds["duty_factor"].dims == ("omega", "seed", "leg")
    labels = np.array(GAITS)[ds["gait"].values]
    assert labels.tolist() == [["walk"] * 2, ["trot"] * 2, ["bound"] * 2]
    assert (ds["status"].values == 0).all()
    # The paper's walk: "duty factors ... 0.69" (within 0.01; test_paper_gaits
    # has the precise numbers of the equations).
    np.testing.assert_allclose(ds["duty_factor"].sel(omega=0.7).values, 0.69, atol=0.01)
    plain = xr.open_zarr(tmp_path / "sweep.zarr")  # readable with plain xarray
    assert json.loads(plain.attrs["gait_vocabulary"]) == list(GAITS)
    assert (
        load_spec(plain.attrs["spec"] and json.loads(plain.attrs["spec"])).digest()
        == plain.attrs["spec_digest"]
    )
    frac = gait_fractions(ds)
    np.testing.assert_allclose(frac.sum("gait").values, 1.0)


def test_preset_is_a_grid_dimension(tmp_path):
    text = SMALL.replace('preset = "horse"', "").replace(
        "[grid]", '[grid]\npreset = ["horse", "camel"]'
    )
    ds = sweep(text, tmp_path)
    labels = np.array(GAITS)[ds["gait"].sel(omega=1.5).values]
    assert labels.tolist() == [["trot", "trot"], ["pace", "pace"]]
    assert list(open_sweep(tmp_path)["preset"].values) == ["horse", "camel"]
    from gaitmodes.plot import gait_map_1d

    fig = gait_map_1d(ds)
    assert [ax.get_title() for ax in fig.axes] == ["preset = horse", "preset = camel"]


def test_netcdf_output(tmp_path):
    a = sweep(SMALL, tmp_path, format="netcdf")
    b = xr.open_dataset(tmp_path / "sweep.nc", engine="scipy")
    assert_same(a, b)
    assert b.attrs["spec_digest"] == a.attrs["spec_digest"]


def test_chunking_does_not_change_bits(tmp_path):
    text = SMALL.replace(
        "omega = [0.7, 1.5, 3.0]", "omega = [0.7, 1.5, 3.0]\ngamma_P = [1.8, 2.0, 2.2]"
    )
    a = sweep(text, tmp_path / "a")
    # 1 point a chunk; 5: blocks of one row (3 points); 7: two whole rows.
    for chunk, block, n in ((1, (1, 1), 9), (5, (1, 3), 3), (7, (2, 3), 2)):
        spec = load_spec(text).model_dump()
        spec["run"]["chunk"] = chunk
        assert load_spec(spec).block() == block
        assert len(load_spec(spec).chunks()) == n
        b = sweep(spec, tmp_path / f"b{chunk}")
        assert_same(a, b)
        # The store has one Zarr chunk per work chunk.
        root = zarr.open_group(str(tmp_path / f"b{chunk}" / "sweep.zarr"), mode="r")
        assert root["status"].chunks == (*block, 2)
        assert root["duty_factor"].chunks == (*block, 2, 4)
    assert (a["status"].values == 0).all()


def test_work_chunks_tile_the_grid():
    for grid, chunk, block in (
        ({"omega": {"start": 0.4, "stop": 3.2, "num": 1000}}, 50, (50,)),
        ({"omega": [1.0, 2.0], "gamma_P": [1.0, 2.0, 3.0], "k_P": [1, 2, 3, 4, 5]}, 12, (1, 2, 5)),
        ({"omega": [1.0, 2.0], "gamma_P": [1.0, 2.0, 3.0], "k_P": [1, 2, 3, 4, 5]}, 40, (2, 3, 5)),
        ({"omega": [1.0, 2.0], "gamma_P": [1.0, 2.0, 3.0], "k_P": [1, 2, 3, 4, 5]}, 4, (1, 1, 4)),
    ):
        run = {"seeds": 2, "t_end": 10.0, "window": 5.0, "chunk": chunk}
        spec = load_spec({"preset": "horse", "grid": grid, "run": run})
        assert spec.block() == block
        ranges = spec.chunks()
        # Contiguous, in order, covering every point once, none larger than asked.
        assert [a for a, _ in ranges[1:]] == [b for _, b in ranges[:-1]]
        assert ranges[0][0] == 0 and ranges[-1][1] == spec.n_points
        assert all(0 < b - a <= chunk for a, b in ranges)


def test_grid_points_and_axes(monkeypatch):
    from gaitmodes import sweeps

    grid = {"omega": {"start": 0.5, "stop": 3.0, "num": 6}, "gamma_P": [1.0, 2.0]}
    spec = load_spec({"grid": grid, "run": {"seeds": 1, "t_end": 10.0, "window": 5.0}})
    omega = list(np.linspace(0.5, 3.0, 6))
    assert spec.shape == (6, 2)
    # C order: the last axis varies fastest.
    assert spec.point(0) == {"omega": 0.5, "gamma_P": 1.0}
    assert spec.point(7) == {"omega": omega[3], "gamma_P": 2.0}
    p, w = spec.params_at(11)
    assert (w, p.gamma[0]) == (3.0, 2.0)
    # axes() is the caller's copy.
    spec.axes()["omega"].clear()
    assert spec.point(11)["omega"] == 3.0
    # The grid is built once, not once per point (that made a sweep quadratic
    # in its number of points).
    calls = []
    values = sweeps.Linspace.values
    monkeypatch.setattr(sweeps.Linspace, "values", lambda self: calls.append(1) or values(self))
    big = load_spec(
        {
            "grid": {"omega": {"start": 0.4, "stop": 3.2, "num": 5000}},
            "run": {"seeds": 1, "t_end": 10.0, "window": 5.0},
        }
    )
    got = [big.params_at(i)[1] for i in range(big.n_points)]
    assert got == list(np.linspace(0.4, 3.2, 5000))
    assert len(calls) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            SMALL.replace("seeds = 2", "seeds = 2\nsteps = 9"),
            r"run.steps = 9: no such key \(see docs/sweeps.md\) \(line 9\)",
        ),
        (
            SMALL.replace("omega = [0.7, 1.5, 3.0]", "n = [1.0]"),
            r"grid.n = \[1.0\]: allowed a key that can be swept: preset, omega",
        ),
        (
            SMALL.replace('preset = "horse"', 'preset = "zebra"'),
            r"preset = 'zebra': allowed one of camel, horse \(line 2\)",
        ),
        (
            SMALL.replace("sigma = 0.0", "sigmaa = 0.0"),
            r"params.sigmaa = 0.0: allowed one of g, gamma_B",
        ),
        (
            SMALL.replace("seeds = 2", "seeds = 0"),
            r"run.seeds = 0: allowed >= 1 \(line 8\)",
        ),
        (
            SMALL.replace("omega = [0.7, 1.5, 3.0]", "omega = { start = 0.4, stop = 1.0 }"),
            r"grid.omega.num",
        ),
        (
            SMALL.replace("t_end = 1500.0", 't_end = "long"'),
            r"run.t_end = 'long': allowed a number \(line 9\)",
        ),
        ("preset = [", r"SPEC \(TOML text\): allowed valid TOML"),
    ],
)
def test_broken_specs(text, message):
    with pytest.raises(ConfigError, match=message):
        load_spec(text)


def test_store_is_not_mixed(tmp_path):
    sweep(SMALL, tmp_path)
    with pytest.raises(ConfigError, match="allowed a new or empty folder"):
        sweep(SMALL, tmp_path)
    with pytest.raises(ConfigError, match="different spec"):
        sweep(SMALL.replace("seeds = 2", "seeds = 3"), tmp_path, resume=True)


def test_non_finite_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = SMALL.replace("omega = [0.7, 1.5, 3.0]", "omega = [1.5]\ng = [0.5, 1e200]")
    ds = sweep(spec, tmp_path)
    assert (ds["status"].sel(g=0.5).values == 0).all()
    assert (ds["status"].sel(g=1e200).values == 1).all()
    assert (ds["gait"].sel(g=1e200).values == -1).all()
    assert (np.array(GAITS)[ds["gait"].sel(g=0.5).values] == "trot").all()


KILL_SPEC = """
preset = "camel"
[grid]
omega = { start = 0.5, stop = 3.0, num = 12 }
[run]
seeds = 2
t_end = 15000.0
window = 200.0
chunk = 1
"""


@pytest.mark.subprocess
def test_sigkill_and_resume_is_bit_identical(tmp_path):
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(KILL_SPEC)
    out = tmp_path / "killed"
    exe = Path(sys.executable).parent / "gaitmodes"
    proc = subprocess.Popen([exe, "sweep", str(spec_file), "--out", str(out), "--no-progress"])
    progress = out / "progress.json"
    deadline = time.time() + 120
    done = 0
    while time.time() < deadline and proc.poll() is None:
        if progress.exists():
            try:
                done = len(json.loads(progress.read_text())["done"])
            except (json.JSONDecodeError, KeyError):
                done = 0
            if done >= 3:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = len(json.loads(progress.read_text())["done"])
    assert 3 <= stored < 12
    seen = []
    resumed = sweep(spec_file, out, resume=True, progress=lambda d, t: seen.append(d))
    assert seen[0] == stored * 2  # the stored chunks were not recomputed
    assert seen[-1] == 24
    whole = sweep(spec_file, tmp_path / "whole")
    assert_same(resumed, whole)
    assert_same(open_sweep(out).load(), whole)


@pytest.mark.subprocess
def test_dask_local_cluster_gives_the_same_bits(tmp_path):
    a = sweep(SMALL, tmp_path / "local")
    b = sweep(SMALL, tmp_path / "dask", workers=2)
    assert_same(a, b)


@pytest.mark.subprocess
def test_lost_worker_costs_only_its_chunk(tmp_path):
    from distributed import LocalCluster

    spec = load_spec(KILL_SPEC)
    # Its HTTP server on a free port: 8787, the default, is taken by another test at once.
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0"
    ) as cluster:
        killed = []

        def kill_one(done, total):
            if done >= 4 and not killed:
                nanny = next(iter(cluster.workers.values()))
                killed.append(nanny)
                os.kill(nanny.process.process.pid, signal.SIGKILL)

        ds = sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=kill_one)
    assert killed
    whole = sweep(spec, tmp_path / "whole")
    assert_same(ds, whole)


def test_cli_sweep_json_and_plot(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        SMALL.replace("omega = [0.7, 1.5, 3.0]", "omega = [0.7, 1.5, 3.0]\ngamma_P = [1.8, 2.0]")
    )
    png, hil = tmp_path / "map.png", tmp_path / "hildebrand.svg"
    r = CliRunner().invoke(
        main,
        [
            "sweep",
            str(spec),
            "--out",
            str(tmp_path / "o"),
            "--json",
            "--plot",
            str(png),
            "--hildebrand",
            str(hil),
            "--no-progress",
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["n_runs"] == 12 and d["dims"] == {"omega": 3, "gamma_P": 2, "seed": 2}
    assert sum(d["gaits"].values()) == 12
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert b"<svg" in hil.read_bytes()[:500]
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("seeds = 2", "seeds = 2\nbogus = 1"))
    r = CliRunner().invoke(main, ["sweep", str(bad), "--out", str(tmp_path / "x")])
    assert (
        r.exit_code == 2
        and "error: run.bogus = 1: no such key (see docs/sweeps.md) (bad.toml, line 9)\n"
        == r.output
    )


def test_example_specs_are_valid():
    root = Path(__file__).resolve().parents[1] / "examples"
    for f in root.glob("*.toml"):
        spec = load_spec(f)
        assert spec.n_runs > 0


def test_store_schema_and_an_interrupted_sweep(tmp_path):
    # Ctrl-C after the first chunk: what was stored stays, the rest is marked
    # "not run" (-1, NaN), and a resume finishes with the same numbers as a
    # sweep run in one go.
    text = SMALL.replace("seeds = 2", "seeds = 2\nchunk = 1")

    def stop(done, total):
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(text, tmp_path / "s", progress=stop)
    ds = open_sweep(tmp_path / "s").load()
    [[a, b, digest]] = json.loads((tmp_path / "s" / "progress.json").read_text())["done"]
    assert (a, b) == (0, 1) and len(digest) == 32
    assert (ds["status"].values[0] == 0).all() and (ds["status"].values[1:] == -1).all()
    # Every stored field, from the one table of fields: its type, its fill
    # value in the chunks never run, and no fill in the run one's status.
    from gaitmodes.fields import FIELDS

    assert set(FIELDS) <= set(ds.data_vars)
    for name, (extra, dtype, fill, _, _) in FIELDS.items():
        v = ds[name].values
        assert v.dtype == np.dtype(dtype), name
        assert v.shape[1] == 2 and v.shape[2:] == tuple(ds.sizes[d] for d in extra), name
        unrun = v[1:]
        if isinstance(fill, float) and np.isnan(fill):
            assert np.isnan(unrun).all(), name
        else:
            assert (unrun == fill).all(), name
    assert (ds["gait"].values[0] >= 0).all() and np.isfinite(ds["stride_period"].values[0]).all()
    spec = load_spec(text)
    assert ds.attrs == {
        "title": "gaitmodes sweep",
        "spec": spec.model_dump_json(),
        "spec_digest": spec.digest(),
        "gaitmodes_version": gm.__version__,
        "gait_vocabulary": json.dumps(list(GAITS)),
        "Conventions": "CF-1.10",
    }
    # CF flags: the codes and their meanings, -1 (the fill value) for missing.
    gait = ds["gait"].attrs
    assert gait["flag_values"] == list(range(-1, len(GAITS)))
    meanings = gait["flag_meanings"].split()
    assert meanings == ["not_run_or_failed", *(g.replace(" ", "_") for g in GAITS)]
    assert ds["status"].attrs["flag_values"] == [-1, 0, 1]
    assert ds["status"].attrs["flag_meanings"] == "not_run ok non-finite"
    assert ds["gait"].attrs["_FillValue"] == -1
    for name in VARS:
        assert ds[name].attrs["long_name"] and ds[name].attrs["units"], name
    assert ds["phase_lag"].attrs["units"] == "fraction of stride"
    assert ds["stride_period"].attrs["units"] == "model time"
    # CF tools decode the fill value as missing, never as a gait.
    masked = xr.open_zarr(tmp_path / "s" / "sweep.zarr").load()
    assert np.isnan(masked["gait"].values[1:]).all() and not np.isnan(masked["gait"][0]).any()
    assert ds["omega"].values.tolist() == [0.7, 1.5, 3.0]
    assert ds["seed"].values.tolist() == [0, 1]
    assert ds["leg"].values.tolist() == ["LF", "RF", "LH", "RH"]
    assert ds["mode"].values.tolist() == ["P", "T", "B"]
    types = {v: str(ds[v].dtype) for v in VARS}
    assert types == {
        "gait": "int8",
        "status": "int8",
        "duty_factor": "float64",
        "phase_lag": "float64",
        "lock": "float64",
        "stride_period": "float64",
        "limb_phase": "float64",
        "mode_amplitude": "float64",
    }
    assert ds["duty_factor"].dims == ("omega", "seed", "leg")
    assert ds["mode_amplitude"].dims == ("omega", "seed", "mode")
    done = sweep(text, tmp_path / "s", resume=True)
    assert_same(done, sweep(SMALL, tmp_path / "whole"))


def test_omega_set_in_params_and_sweep_runs_are_the_ensembles(tmp_path):
    # ω fixed in [params] while γ_P is swept; run r of the sweep is
    # trajectory r of one ensemble of the same runs.
    text = """
preset = "camel"
[params]
omega = 1.5
sigma = 0.01
[grid]
gamma_P = [1.8, 2.2]
[run]
seeds = 3
t_end = 600.0
window = 200.0
seed = 5
"""
    ds = sweep(text, tmp_path)
    params = [
        gm.Params.preset("camel", gamma_P=gp, sigma=0.01) for gp in (1.8, 2.2) for _ in range(3)
    ]
    ens = gm.ensemble(params, 1.5, n=6, t_end=600.0, window=200.0, seed=5)
    np.testing.assert_array_equal(
        ds["duty_factor"].values.reshape(6, 4), np.array([g.duty_factor for g in ens.gaits])
    )
    assert ds["gait"].values.ravel().tolist() == [GAITS.index(g) for g in ens.labels]
    with pytest.raises(
        ConfigError, match=r"omega: neither swept in \[grid\] nor set in \[params\]"
    ):
        sweep(text.replace("omega = 1.5\n", ""), tmp_path / "x")


def test_run_init_and_chunk_defaults():
    # Equal phases from [run] init (the paper's 3π/2) at σ = 0 stay together: a pronk.
    spec = load_spec(SMALL.replace("seeds = 2", "seeds = 2\ninit = 4.71238898038469"))
    out = __import__("gaitmodes.sweeps", fromlist=["run_chunk"]).run_chunk(
        spec.model_dump_json(), 0, 3
    )
    assert (np.array(GAITS)[out["gait"]] == "pronk").all()
    # Without [run] chunk, a chunk is about 512 runs: 512 // seeds grid points.
    for seeds, points in ((1, 512), (2, 256), (100, 5), (1000, 1)):
        s = load_spec(SMALL.replace("seeds = 2", f"seeds = {seeds}"))
        assert s.chunk_points() == points


def test_gait_fractions_leave_out_runs_that_failed_or_did_not_run():
    import xarray as xr

    codes = np.array([[2, 2, 3, -1], [-1, -1, -1, -1], [0, 4, 4, 4]], dtype=np.int8)
    ds = xr.Dataset({"gait": (("omega", "seed"), codes)}, coords={"omega": [1.0, 2.0, 3.0]})
    f = gait_fractions(ds)
    assert f.dims == ("gait", "omega") and f["gait"].values.tolist() == list(GAITS)
    np.testing.assert_allclose(f.sel(omega=1.0, gait="trot"), 2 / 3)
    np.testing.assert_allclose(f.sel(omega=1.0, gait="pace"), 1 / 3)
    np.testing.assert_allclose(f.sel(omega=3.0, gait="bound"), 3 / 4)
    np.testing.assert_allclose(f.sel(omega=3.0, gait="stand"), 1 / 4)
    assert np.isnan(f.sel(omega=2.0)).all()  # no run finished there


def test_spec_sources_and_digest(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(SMALL)
    a, b = load_spec(path), load_spec(str(path))
    c = load_spec(SMALL)
    d = load_spec(
        {
            "preset": "horse",
            "params": {"sigma": 0.0},
            "grid": {"omega": [0.7, 1.5, 3.0]},
            "run": {"seeds": 2, "t_end": 1500.0, "window": 200.0},
        }
    )
    assert a == b == c == d and len({a.digest(), c.digest(), d.digest()}) == 1
    assert load_spec(SMALL.replace("seeds = 2", "seeds = 3")).digest() != a.digest()
    with pytest.raises(
        ConfigError, match=r"SPEC = .*nope.toml: allowed a sweep spec file \(no such file\)"
    ):
        load_spec(tmp_path / "nope.toml")
    with pytest.raises(
        ConfigError, match=r"grid.omega.num = 1000000: allowed <= 100000 \(line 6\)"
    ):
        text = SMALL.replace(
            "omega = [0.7, 1.5, 3.0]", "omega = { start = 0.4, stop = 1.0, num = 1000000 }"
        )
        load_spec(text)
    with pytest.raises(
        ConfigError,
        match=r"^run.t_end = -1.0: allowed > 0 \(line 9\); run.window = .* \(line 10\)$",
    ):
        load_spec(
            SMALL.replace("t_end = 1500.0", "t_end = -1.0").replace(
                "window = 200.0", "window = 0.0"
            )
        )
    with pytest.raises(
        ConfigError,
        match=r"^grid = \{\}: allowed at least one swept parameter$",
    ):
        load_spec({"grid": {}, "run": {"seeds": 1, "t_end": 1.0, "window": 1.0}})
    with pytest.raises(
        ConfigError,
        match=r"grid.preset = \['zebra'\]: allowed a list of preset names \(camel, horse\)",
    ):
        load_spec(SMALL.replace("omega = [0.7, 1.5, 3.0]", 'omega = [1.5]\npreset = ["zebra"]'))
    with pytest.raises(ConfigError, match=r"grid.g = \['a'\]: allowed numbers \(line 7\)"):
        load_spec(SMALL.replace("omega = [0.7, 1.5, 3.0]", 'omega = [1.5]\ng = ["a"]'))
    with pytest.raises(
        ConfigError, match=r"grid.k_P = \[\]: allowed a list of at least one value \(line 7\)"
    ):
        load_spec(SMALL.replace("omega = [0.7, 1.5, 3.0]", "omega = [1.5]\nk_P = []"))


@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_every_shipped_example_runs_with_every_plot_flag(tmp_path, example):
    # Shortened (t_end and window only), so that each runs in seconds; the
    # grid, its axes (a preset axis included) and the plots are the example's.
    text = (EXAMPLES / example).read_text()
    text = re.sub(r"(?m)^t_end = .*$", "t_end = 200.0", text)
    text = re.sub(r"(?m)^window = .*$", "window = 100.0", text)
    spec = tmp_path / example
    spec.write_text(text)
    r = CliRunner().invoke(
        main,
        [
            "sweep",
            str(spec),
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
            "--json",
            "--plot",
            str(tmp_path / "map.svg"),
            "--hildebrand",
            str(tmp_path / "h.png"),
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["plot"] == str(tmp_path / "map.svg") and d["hildebrand"] == str(tmp_path / "h.png")
    assert b"<svg" in (tmp_path / "map.svg").read_bytes()[:500]
    assert (tmp_path / "h.png").read_bytes()[:4] == b"\x89PNG"
