"""A sweep's progress: the callback's counts, the bar, resuming, the store's layout."""

import json

import numpy as np
import pytest
import zarr

import gaitmodes as gm
from gaitmodes.sweeps import load_spec, sweep

SPEC = """
preset = "horse"
[grid]
omega = [0.7, 1.5, 3.0]
gamma_P = [1.8, 2.0]
[run]
seeds = 2
t_end = 300.0
window = 100.0
chunk = 2
"""


class Stop(Exception):
    """Raised from a progress callback to stop a sweep part way."""


def test_progress_counts_runs_and_resumes_from_what_was_stored(tmp_path):
    # 6 grid points x 2 seeds, chunks of 2 points (4 runs): the callback
    # gets the runs done so far and the total, first the ones already stored.
    seen = []
    ds = sweep(SPEC, tmp_path / "a", progress=lambda d, t: seen.append((d, t)))
    assert seen == [(0, 12), (4, 12), (8, 12), (12, 12)]

    def stop_after_two(d, t):
        seen.append((d, t))
        if d >= 8:
            raise Stop

    seen = []
    with pytest.raises(Stop):
        sweep(SPEC, tmp_path / "b", progress=stop_after_two)
    progress = json.loads((tmp_path / "b" / "progress.json").read_text())
    assert progress["digest"] == load_spec(SPEC).digest()
    assert [e[:2] for e in progress["done"]] == [[0, 2], [2, 4]]
    assert not (tmp_path / "b" / "progress.json.tmp").exists()
    seen = []
    resumed = sweep(SPEC, tmp_path / "b", resume=True, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(8, 12), (12, 12)]
    for v in ("gait", "duty_factor", "stride_period", "mode_amplitude"):
        np.testing.assert_array_equal(resumed[v].values, ds[v].values, err_msg=v)


def test_the_progress_bar_reaches_the_total(tmp_path, capsys):
    ds = sweep(SPEC, tmp_path, progress=True)
    err = capsys.readouterr().err
    assert "runs" in err and "12/12" in err
    assert (ds["status"].values == 0).all()


def test_store_layout(tmp_path):
    ds = sweep(SPEC, tmp_path / "s", threads=1)
    assert sorted(ds.coords) == ["gamma_P", "leg", "mode", "omega", "pair", "seed"]
    assert dict(ds.sizes) == {"omega": 3, "gamma_P": 2, "seed": 2, "leg": 4, "mode": 3, "pair": 4}
    assert ds["pair"].values.tolist() == ["fore", "hind", "left", "right"]
    root = zarr.open_group(str(tmp_path / "s" / "sweep.zarr"), mode="r")
    # One Zarr chunk per work chunk: blocks of (1, 2) grid points, all seeds.
    assert root["gait"].chunks == (1, 2, 2)
    assert root["phase_lag"].chunks == (1, 2, 2, 4)
    assert root["mode_amplitude"].chunks == (1, 2, 2, 3)
    # Consolidated metadata: plain xarray opens it without listing the store.
    assert (tmp_path / "s" / "sweep.zarr" / ".zmetadata").exists()
    plain = gm.open_sweep(tmp_path / "s" / "sweep.zarr")
    np.testing.assert_array_equal(plain["gait"].values, ds["gait"].values)


def test_format_is_checked_before_anything_is_written(tmp_path):
    with pytest.raises(gm.ConfigError, match=r"^format = 'csv': allowed 'zarr', 'netcdf'$"):
        sweep(SPEC, tmp_path / "x", format="csv")
    assert not (tmp_path / "x").exists()
    # A nested output folder is created.
    sweep(SPEC, tmp_path / "deep" / "er", format="netcdf")
    assert (tmp_path / "deep" / "er" / "sweep.nc").exists()
