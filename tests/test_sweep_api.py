"""The sweep API's defaults and less used paths: where a sweep goes by
default, that it prints nothing unless asked, that [run] dt and method reach
the engine, a resume that lost its progress file, the bar's columns, TOML
text without a key, and the Dask arguments (in this process, so that the
code under test is the code that runs). Found by mutation testing: each test
failed on a mutant that the rest of the suite let through."""

import logging
import re

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError
from gaitmodes.gait import GAITS
from gaitmodes.sweeps import load_spec, sweep

TINY = """
preset = "horse"
[grid]
omega = [0.7, 1.5]
[run]
seeds = 2
t_end = 300.0
window = 100.0
"""

VARS = ("gait", "status", "duty_factor", "phase_lag", "stride_period", "mode_amplitude")


def assert_same(a, b):
    for v in VARS:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


def test_default_out_is_sweep_in_the_working_directory_and_quiet(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    ds = sweep(TINY)
    assert (tmp_path / "sweep" / "sweep.zarr").is_dir()
    assert (tmp_path / "sweep" / "progress.json").is_file()
    assert capsys.readouterr() == ("", "")  # no bar unless progress=True
    assert ds.sizes["omega"] == 2 and ds.sizes["seed"] == 2


def test_run_dt_and_method_reach_the_engine(tmp_path):
    text = TINY.replace("window = 100.0", "window = 100.0\ndt = 0.02\nmethod = 'heun'")
    ds = sweep(text, tmp_path)
    ens = gm.ensemble(
        [gm.Params.preset("horse")] * 4,
        [0.7, 0.7, 1.5, 1.5],
        n=4,
        t_end=300.0,
        window=100.0,
        dt=0.02,
        method="heun",
    )
    np.testing.assert_array_equal(
        ds["duty_factor"].values.reshape(4, 4), np.array([g.duty_factor for g in ens.gaits])
    )
    assert ds["gait"].values.ravel().tolist() == [GAITS.index(g) for g in ens.labels]
    # And not what the defaults (Euler at 0.01) give.
    euler = sweep(TINY, tmp_path / "euler")
    assert not np.array_equal(euler["duty_factor"].values, ds["duty_factor"].values)


def test_resume_without_a_progress_file_recomputes_every_chunk(tmp_path):
    whole = sweep(TINY, tmp_path / "whole")
    out = tmp_path / "lost"
    sweep(TINY, out)
    (out / "progress.json").unlink()
    seen = []
    again = sweep(TINY, out, resume=True, progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (0, 4) and seen[-1] == (4, 4)
    assert_same(again, whole)


def test_the_bar_shows_runs_done_rate_and_times(tmp_path, capsys):
    sweep(TINY.replace("seeds = 2", "seeds = 2\nchunk = 1"), tmp_path, progress=True)
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert re.fullmatch(r"runs ━+ 4/4 [\d,]+ runs/s \d+:\d\d:\d\d \d+:\d\d:\d\d", err), err


def test_toml_text_without_a_key_is_text_not_a_path():
    with pytest.raises(ConfigError) as e:
        load_spec("[run]\n")
    assert str(e.value) == (
        "grid: missing (a required key); run.seeds: missing (a required key); "
        "run.t_end: missing (a required key); run.window: missing (a required key)"
    )


def test_omega_neither_swept_nor_set_is_refused_before_anything_is_written(tmp_path):
    text = TINY.replace("omega = [0.7, 1.5]", "gamma_P = [1.8, 2.2]")
    msg = "omega: neither swept in [grid] nor set in [params]"
    with pytest.raises(ConfigError) as e:
        load_spec(text)
    assert str(e.value) == msg
    with pytest.raises(ConfigError) as e:
        sweep(text, tmp_path / "x")
    assert str(e.value) == msg
    assert not (tmp_path / "x").exists()


def test_a_wrong_grid_entry_is_named_without_pydantic_types():
    with pytest.raises(ConfigError) as e:
        load_spec(TINY.replace("omega = [0.7, 1.5]", 'omega = [0.7, "a"]'))
    msg = str(e.value)
    assert msg == (
        "grid.omega = [0.7, 'a']: allowed a list of numbers, a list of preset names, "
        "or { start, stop, num } (line 4)"
    )
    assert "list[" not in msg


def test_workers_start_a_local_cluster_of_that_many_single_threaded_workers(tmp_path, monkeypatch):
    # The cluster is built as asked, then run in this process (threads, not
    # worker processes) so that the chunks run the code under test.
    import distributed

    made, served = [], []

    class InProcess(distributed.LocalCluster):
        def __init__(self, **kw):
            made.append(kw)
            super().__init__(**{**kw, "processes": False})
            served.append(self.scheduler.http_server.port)

    monkeypatch.setattr(distributed, "LocalCluster", InProcess)
    ds = sweep(TINY, tmp_path / "dask", workers=2)
    assert made == [
        {
            "n_workers": 2,
            "threads_per_worker": 1,
            "processes": True,
            "silence_logs": logging.CRITICAL,  # the workers' own logs are not the output
            "dashboard_address": "127.0.0.1:0",  # not 8787 on every interface
        }
    ]
    # A port of its own: two suites (or sweeps) at once never clash on 8787.
    assert served and served[0] not in (0, 8787)
    assert_same(ds, sweep(TINY, tmp_path / "local"))


def test_a_scheduler_address_runs_the_chunks_there(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0"
    ) as cluster:
        ds = sweep(TINY, tmp_path / "dask", scheduler=cluster.scheduler_address)
        # Each chunk is one task named by its runs, run once (pure=False).
        names = set(cluster.scheduler.task_prefixes)
        assert "chunk" in names, names
    assert_same(ds, sweep(TINY, tmp_path / "local"))


def test_mode_amplitude_is_half_the_range_of_the_recorded_modes(tmp_path):
    # Run r of the sweep is trajectory r of one ensemble: simulate it alone
    # (trajectory_id = r), record its window, and take half the range of μ.
    ds = sweep(TINY, tmp_path)
    amp = ds["mode_amplitude"].values.reshape(4, 3)
    for r, omega in enumerate([0.7, 0.7, 1.5, 1.5]):
        sim = gm.simulate("horse", omega, t_end=300.0, window=100.0, trajectory_id=r)
        np.testing.assert_allclose(amp[r], np.ptp(sim.mu, axis=0) / 2, rtol=1e-12, atol=1e-15)
    assert (amp > 1e-3).any()


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        # The least value of a linspace, the greatest of a list, under either preset.
        (
            'preset = ["horse", "camel"]\ngamma_P = { start = -1.0, stop = 2.0, num = 4 }',
            "gamma_P = -1.0: allowed a finite number >= 0",
        ),
        ("k_B = [16.0, 8.0, -2.0]", "k_B = -2.0: allowed a finite number > 0"),
    ],
)
def test_a_grid_value_making_invalid_parameters_is_refused_before_anything_is_written(
    tmp_path, grid, message
):
    text = TINY.replace("omega = [0.7, 1.5]", f"omega = [0.7, 1.5]\n{grid}")
    with pytest.raises(ConfigError) as e:
        sweep(text, tmp_path / "x")
    assert str(e.value) == f"grid.{message}"
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("grid", "grid.sigma = [True]: allowed numbers (not true or false) (line 5)"),
        ("params", "params.sigma = True: allowed numbers (not true or false) (line 4)"),
    ],
)
def test_true_and_false_are_not_numbers(tmp_path, where, message):
    if where == "grid":
        text = TINY.replace("omega = [0.7, 1.5]", "omega = [0.7, 1.5]\nsigma = [true]")
    else:
        text = TINY.replace("[grid]", "[params]\nsigma = true\n[grid]")
    with pytest.raises(ConfigError) as e:
        sweep(text, tmp_path / "x")
    assert str(e.value) == message
    assert not (tmp_path / "x").exists()
