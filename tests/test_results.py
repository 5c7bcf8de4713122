"""Result objects: xarray export, summaries, schedules, presets."""

import json

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes.fields import FIELDS
from gaitmodes.fields import attrs as field_attrs


def test_simulation_to_xarray():
    sim = gm.simulate("horse", 1.5, t_end=1000, window=100, seed=1, record_every=10)
    ds = sim.to_xarray()
    assert ds["theta"].dims == ("time", "leg")
    assert list(ds["leg"].values) == ["LF", "RF", "LH", "RH"]
    assert list(ds["mode"].values) == ["P", "T", "B"]
    assert ds["theta"].attrs["units"] == "rad"
    assert float(ds["theta"].min()) >= 0 and float(ds["theta"].max()) < 2 * np.pi
    assert ds["time"].values[0] == pytest.approx(900.0) and ds["time"].values[-1] == pytest.approx(
        1000.0
    )
    assert gm.GAITS[int(ds["gait"].values)] == sim.gait.gait
    run = json.loads(ds.attrs["run"])
    assert run["params"]["gamma_T"] == 1.8 and run["dt"] == 0.01


def test_ensemble_to_xarray_and_vocabulary():
    ens = gm.ensemble("camel", 1.5, n=5, t_end=2000, seed=1)
    ds = ens.to_xarray()
    assert ds.sizes["trajectory"] == 5 and ds["duty_factor"].dims == ("trajectory", "leg")
    # CF flags: the codes and their names, as the sweep store writes them.
    meanings = ds["gait"].attrs["flag_meanings"].split()
    assert ds["gait"].attrs["flag_values"] == [-1, *range(len(gm.GAITS))]
    assert meanings[1:] == list(gm.GAITS)
    codes = ds["gait"].values.tolist()
    assert [meanings[1 + c] for c in codes] == list(ens.labels)
    assert "time" not in ds.dims


def test_per_trajectory_params_and_omega():
    ens = gm.ensemble(["horse", "camel"], [1.5, 1.5], n=2, t_end=3000, seed=2)
    assert list(ens.labels) == ["trot", "pace"]
    ens = gm.ensemble("horse", [0.7, 1.5, 3.0], n=3, t_end=3000, seed=2)
    assert list(ens.labels) == ["walk", "trot", "bound"]


def test_schedule_forms():
    s = gm.Schedule.up_down(0.35, 3.0, 1e-4)
    assert s(26500.0) == pytest.approx(3.0)
    assert s(13250.0) == pytest.approx(0.35 + 1e-4 * 13250)
    assert s(60000.0) == pytest.approx(0.35)
    r = gm.Schedule.ramp(10, 1.0, 20, 2.0)
    assert r(0) == 1.0 and r(15) == 1.5 and r(30) == 2.0
    assert gm.Schedule.constant(2.0).to_json() == 2.0


def test_presets_and_overrides():
    h = gm.preset("horse")
    assert (h.g, h.gamma_P, h.gamma_T, h.gamma_B, h.k_P, h.k_T, h.k_B) == (
        0.5,
        2.0,
        1.8,
        4.0,
        3.9,
        4.0,
        16.0,
    )
    c = gm.preset("camel", k_B=15.0)
    assert (c.gamma_P, c.gamma_T, c.k_B) == (1.8, 2.0, 15.0)
    np.testing.assert_array_equal(h.coupling, gm.PAPER_COUPLING)
    # Each mode column of the paper's coupling sums to zero over the legs.
    np.testing.assert_array_equal(h.coupling.sum(axis=0), 0.0)


def test_progress_callback_and_interrupt():
    seen = []
    gm.ensemble("horse", 1.5, n=10, t_end=100, chunk=3, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(3, 10), (6, 10), (9, 10), (10, 10)]

    def stop(done, total):
        if done >= 6:
            raise KeyboardInterrupt

    with pytest.raises(gm.Interrupted) as info:
        gm.ensemble("horse", 1.5, n=10, t_end=100, chunk=3, progress=stop)
    assert len(info.value.partial) == 6
    full = gm.ensemble("horse", 1.5, n=10, t_end=100)
    np.testing.assert_array_equal(info.value.partial.raw["state"], full.raw["state"][:6])


def test_event_buffer_overflow_shortens_window():
    sim = gm.simulate("horse", 3.0, t_end=2000, window=1000, capacity=20, seed=1, record="none")
    t0, t1 = sim._ens.analysis_window(0)
    assert t0 > 1000.0 and t1 == 2000.0
    assert sim.gait.gait == "bound"
    assert all(len(x) == 20 for x in sim.touchdowns)
    assert all(n > 20 for n in sim._ens.raw["n_touchdown"][0])


# The export's schema: every variable's dimensions, type and attributes; the
# measures carry the sweep store's attributes (gaitmodes.fields).
_FIELD = {name: (("trajectory", *more), np.dtype(t).name) for name, (more, t, *_) in FIELDS.items()}
SCHEMA = {
    **{name: (dims, dtype, field_attrs(name)) for name, (dims, dtype) in _FIELD.items()},
    "stance_time": (("trajectory", "leg"), "float64", {}),
    "mode_rms": (("trajectory", "mode"), "float64", {}),
    "final_state": (("trajectory", "state"), "float64", {}),
    "theta": (
        ("trajectory", "time", "leg"),
        "float64",
        {"units": "rad", "description": "leg phase wrapped to [0, 2pi)"},
    ),
    "mu": (("trajectory", "time", "mode"), "float64", {}),
    "dmu": (("trajectory", "time", "mode"), "float64", {}),
    "omega": (("trajectory",), "float64", {}),
}


def test_ensemble_to_xarray_schema_and_values():
    e = gm.ensemble(
        ["horse", "camel"],
        [1.5, 0.7],
        n=2,
        t_end=300,
        window=100,
        record="window",
        record_every=10,
        seed=4,
        first_id=5,
    )
    ds = e.to_xarray()
    assert dict(ds.sizes) == {
        "trajectory": 2,
        "leg": 4,
        "mode": 3,
        "pair": 4,
        "state": 10,
        "time": 1001,
    }
    assert set(ds.data_vars) == set(SCHEMA)
    for name, (dims, dtype, attrs) in SCHEMA.items():
        assert (ds[name].dims, str(ds[name].dtype), ds[name].attrs) == (dims, dtype, attrs), name
    assert ds["trajectory"].values.tolist() == [5, 6] and ds["trajectory"].dtype == np.int64
    assert ds["leg"].values.tolist() == ["LF", "RF", "LH", "RH"]
    assert ds["mode"].values.tolist() == ["P", "T", "B"]
    assert ds["state"].values.tolist() == [
        "theta_LF",
        "theta_RF",
        "theta_LH",
        "theta_RH",
        "mu_P",
        "mu_T",
        "mu_B",
        "dmu_P",
        "dmu_T",
        "dmu_B",
    ]
    assert ds["time"].attrs == {"units": "model time"}
    np.testing.assert_allclose(ds["time"].values, np.arange(200.0, 300.01, 0.1), rtol=1e-12)
    g = e.gaits
    assert ds["gait"].values.tolist() == [gm.GAITS.index(x.gait) for x in g]
    assert [x.gait for x in g] == list(e.labels)
    assert ds["status"].values.tolist() == [0, 0]
    for name in ("duty_factor", "phase_lag", "lock", "stride_period", "limb_phase"):
        np.testing.assert_array_equal(ds[name].values, [getattr(x, name) for x in g], name)
    r = e.raw
    np.testing.assert_array_equal(ds["stance_time"].values, r["stance_time"])
    np.testing.assert_array_equal(ds["mode_amplitude"].values, (r["mode_max"] - r["mode_min"]) / 2)
    np.testing.assert_array_equal(ds["mode_rms"].values, r["mode_rms"])
    np.testing.assert_array_equal(ds["final_state"].values, r["state"])
    np.testing.assert_array_equal(ds["theta"].values, np.mod(r["records"][:, :, :4], 2 * np.pi))
    np.testing.assert_array_equal(ds["mu"].values, r["records"][:, :, 4:7])
    np.testing.assert_array_equal(ds["dmu"].values, r["records"][:, :, 7:10])
    np.testing.assert_array_equal(ds["omega"].values, [1.5, 0.7])
    assert ds.attrs == {
        "title": "gaitmodes ensemble",
        "run": json.dumps(e.run_info()),
        "window": json.dumps([200.0, 300.0]),
    }
    # One trajectory: its slice, and ω along the record.
    one = e[1].to_xarray()
    assert int(one["trajectory"]) == 6 and gm.GAITS[int(one["gait"].values)] == g[1].gait
    np.testing.assert_array_equal(one["theta"].values, ds["theta"].values[1])
    np.testing.assert_array_equal(one["omega_t"].values, np.full(1001, 0.7))
    assert one["omega_t"].dims == ("time",)


def test_ensemble_to_xarray_without_records_or_per_run_omega():
    ds = gm.ensemble("horse", 1.5, n=3, t_end=100, window=50).to_xarray()
    assert "time" not in ds.dims and "theta" not in ds and "omega" not in ds
    assert json.loads(ds.attrs["run"])["omega"] == 1.5
    assert json.loads(ds.attrs["run"])["params"]["gamma_P"] == 2.0
    sim = gm.simulate("horse", 1.5, t_end=100, window=50, record="none")
    assert "omega_t" not in sim.to_xarray()


def test_summary_is_the_mean_of_the_trajectories():
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ens = gm.ensemble([gm.Params()] * 5 + [huge], [1.5] * 3 + [3.0] * 3, n=6, t_end=1000, seed=2)
    s = ens.summary()
    assert s["n"] == 6 and s["n_failed"] == 1
    assert list(ens.labels) == ["trot"] * 3 + ["bound"] * 2 + ["failed"]
    for gait, idx in (("trot", [0, 1, 2]), ("bound", [3, 4])):
        g = s["gaits"][gait]
        assert g["count"] == len(idx) and g["fraction"] == len(idx) / 6
        want = np.mean([ens.gaits[j].duty_factor for j in idx], axis=0)
        np.testing.assert_allclose(g["duty_factor"], want, rtol=1e-15)
        period = np.mean([ens.gaits[j].stride_period for j in idx])
        assert g["stride_period"] == pytest.approx(period, rel=1e-15)
    # The failed run has its own entry, with no gait measures.
    assert s["gaits"]["failed"]["count"] == 1 and s["gaits"]["failed"]["fraction"] == 1 / 6
    assert list(s["gaits"]) == ["trot", "bound", "failed"]  # vocabulary order


def test_params_label_names_the_nearest_preset():
    assert gm.Params.preset("horse").label() == "horse"
    assert gm.Params.preset("camel").label() == "camel"
    assert gm.Params.preset("camel", sigma=0.01).label() == "camel (sigma=0.01)"
    # γ_P of the horse and γ_T of the camel: one difference from each; the first wins.
    assert gm.Params(gamma_P=2.0, gamma_T=2.0).label() == "horse (gamma_T=2)"
    assert gm.Params(n=np.zeros((4, 3)), k_B=15).label() == "horse (k_B=15, n=custom)"


def test_simulation_json_document():
    # simulate --json's object: the gait summary (without its internal
    # details), the legs, status, mode amplitudes, the run's settings, the
    # parameters, ω and the trajectory id; NaN as None.
    sim = gm.simulate("horse", 0.0, t_end=10.0, window=5.0, seed=3, trajectory_id=7)
    d = sim.to_dict()
    assert sorted(d) == sorted(
        [
            "gait",
            "sequence",
            "success",
            "message",
            "stride_period",
            "duty_factor",
            "phase_lag",
            "lock",
            "limb_phase",
            "stride_periods",
            "n_touchdowns",
            "window",
            "pair_lag",
            "pair_lock",
            "pairs",
            "legs",
            "status",
            "mode_amplitude",
            "method",
            "dt",
            "t_end",
            "window_length",
            "seed",
            "version",
            "params",
            "omega",
            "trajectory_id",
        ]
    )
    assert (d["gait"], d["status"], d["trajectory_id"], d["seed"]) == ("stand", "ok", 7, 3)
    assert d["stride_period"] is None and d["duty_factor"] == [None] * 4
    assert d["legs"] == ["LF", "RF", "LH", "RH"] and d["omega"] == 0.0
    assert d["params"] == gm.Params().as_dict() and d["version"] == gm.__version__
    assert set(d["mode_amplitude"]) == {"P", "T", "B"}
    # One member of an ensemble with its own parameters and ω.
    ens = gm.ensemble(["horse", "camel"], [1.5, 0.7], n=2, t_end=50.0, window=20.0)
    e = ens[1].to_dict()
    assert e["params"] == gm.Params.preset("camel").as_dict() and e["omega"] == 0.7
    assert "params" not in ens.run_info() and "omega" not in ens.run_info()
    # A failed run: its status, and no amplitudes.
    bad = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, coupling=[[1e200] * 3] * 4, throw=False)
    b = bad.to_dict()
    assert b["status"] == "non-finite"
    assert b["mode_amplitude"] == {"P": None, "T": None, "B": None}
    assert bad.gait.to_dict()["stride_period"] is None


def test_an_ensembles_dataset_holds_what_a_sweep_stores(tmp_path):
    # The same runs, as an ensemble's dataset and as a stored sweep: the same
    # variables, codes, values and attributes.
    spec = {
        "preset": "camel",
        "grid": {"omega": [0.7, 1.5]},
        "run": {"seeds": 3, "t_end": 300.0, "window": 100.0, "dt": 0.01, "seed": 2},
    }
    stored = gm.sweep(spec, tmp_path / "s")
    ens = gm.ensemble("camel", [0.7] * 3 + [1.5] * 3, n=6, t_end=300, window=100, seed=2)
    ds = ens.to_xarray()
    assert set(ens.run_fields()) == set(FIELDS)
    for name in FIELDS:
        a = stored[name].values.reshape(ds[name].shape)
        np.testing.assert_array_equal(a, ds[name].values, name)
        assert {k: stored[name].attrs[k] for k in field_attrs(name)} == ds[name].attrs, name
