"""Arguments of simulate() and ensemble() at their documented edges: overrides
on a Params and on a list of models, the default t_end, the limits of
first_id, window, record and capacity taken at equality, the stability check
of every trajectory's modes, the progress callback's counts and the bar as a
terminal shows it. Found by mutation testing (tests/MUTATION.md): each test
failed on a mutant that the rest of the suite let through."""

import re

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError


def test_overrides_apply_to_a_params_and_to_every_model_of_a_list():
    horse = gm.Params.preset("horse")
    one = gm.ensemble(horse, 1.5, n=1, t_end=10, g=0.3)
    assert one.params_of(0) == horse.replace(g=0.3)
    two = gm.ensemble(["horse", "camel"], 1.5, n=2, t_end=10, g=0.3)
    assert two.params_of(0) == gm.Params.preset("horse", g=0.3)
    assert two.params_of(1) == gm.Params.preset("camel", g=0.3)


def test_a_list_of_one_model_is_that_model():
    a = gm.ensemble(["camel"], 1.5, n=1, t_end=50, seed=2)
    b = gm.ensemble("camel", 1.5, n=1, t_end=50, seed=2)
    assert a.params_of(0) == b.params_of(0) == gm.Params.preset("camel")
    assert (a.raw["state"] == b.raw["state"]).all()


def test_default_t_end_is_ten_thousand():
    ens = gm.ensemble("horse", 1.5, n=1, window=10.0)
    assert ens.spec.t_end == 10_000.0 and ens.spec.n_steps == 1_000_000


def test_the_last_trajectory_id_is_two_to_the_32_minus_one():
    ens = gm.ensemble("horse", 1.5, n=2, t_end=1, first_id=2**32 - 2)
    assert ens.ids.tolist() == [2**32 - 2, 2**32 - 1]
    with pytest.raises(ConfigError) as e:
        gm.ensemble("horse", 1.5, n=2, t_end=1, first_id=2**32 - 1)
    assert str(e.value) == "first_id = 4294967295: allowed an integer 0 <= first_id <= 4294967294"


def test_window_and_record_may_span_the_whole_run_and_no_more():
    ens = gm.ensemble("horse", 1.5, n=1, t_end=100, window=100.0, record=100.0)
    assert ens.spec.window_start_step == 0 and ens.spec.record_start_step == 0
    assert ens.raw["records"].shape[1] == 10_001  # every step, both ends
    for kw, msg in [
        ({"window": 100.5}, "window = 100.5: allowed 0 < window <= t_end = 100.0"),
        ({"record": 100.5}, "record = 100.5: allowed a span 0 < record <= t_end = 100.0"),
    ]:
        with pytest.raises(ConfigError) as e:
            gm.ensemble("horse", 1.5, n=1, t_end=100, **kw)
        assert str(e.value) == msg


def test_capacity_zero_keeps_no_events_but_counts_them():
    ens = gm.ensemble("horse", 1.5, n=1, t_end=100, capacity=0)
    assert ens.spec.capacity == 0
    assert ens.raw["touchdown"].shape[-1] == 0
    assert (ens.raw["n_touchdown"] > 10).all()


def test_every_trajectorys_modes_are_checked_even_when_one_mode_repeats():
    # The second model shares mode P's (gamma, k) with the first, and its
    # mode T is too stiff for dt = 0.01 under Euler.
    stiff = gm.Params.preset("horse", k_T=1e5)
    with pytest.raises(ConfigError) as e:
        gm.ensemble(["horse", stiff], 1.5, n=2, t_end=10)
    assert str(e.value).startswith("dt = 0.01: allowed dt < 1.8e-05 for method 'euler'")
    assert "mode T with gamma_T = 1.8, k_T = 100000.0" in str(e.value)


def test_the_progress_callback_gets_each_chunk_of_256():
    seen = []
    gm.ensemble("horse", 1.5, n=600, t_end=200, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(256, 600), (512, 600), (600, 600)]


def test_the_bar_on_a_terminal(capsys, monkeypatch):
    # FORCE_COLOR makes rich treat the captured stderr as a terminal.
    monkeypatch.setenv("FORCE_COLOR", "1")
    monkeypatch.setenv("COLUMNS", "100")
    gm.ensemble("horse", 1.5, n=600, t_end=200, progress=True)
    out, err = capsys.readouterr()
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", err)
    frames = [f.strip() for f in re.split(r"[\r\n]", text) if f.strip()]
    assert out == ""
    assert re.fullmatch(r"trajectories ━+ +0/600 \d+:\d\d:\d\d -:--:--", frames[0]), frames
    assert re.fullmatch(r"trajectories ━+ 600/600 \d+:\d\d:\d\d \d+:\d\d:\d\d", frames[-1]), frames
    assert err.endswith("\x1b[2K")  # and then cleared (transient)


def test_threads_govern_the_gait_measures_too():
    # One owner of threads: the Ensemble keeps the run's setting and its gait
    # measures (measure_windows) run on it, with the same numbers.
    from gaitmodes import _engine

    one = gm.ensemble("horse", 1.5, n=8, t_end=200, window=100, threads=1)
    assert one.threads == 1
    every = gm.ensemble("horse", 1.5, n=8, t_end=200, window=100)
    assert every.threads == 0
    assert [g.to_dict() for g in one.gaits] == [g.to_dict() for g in every.gaits]
    t0, t1 = one.analysis_windows()
    a = _engine.measure_windows(one.raw["touchdown"], one.raw["liftoff"], t0, t1, threads=1)
    b = _engine.measure_windows(one.raw["touchdown"], one.raw["liftoff"], t0, t1, threads=3)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_the_vocabularies_come_from_the_core():
    # One definition each, in the Rust core; the package and the stored
    # datasets read theirs from the binding.
    from gaitmodes import _engine
    from gaitmodes.model import LEGS, MODES
    from gaitmodes.result import STATUS
    from gaitmodes.simulation import METHODS

    assert METHODS == tuple(_engine.METHODS) == ("euler", "heun", "rk4")
    assert STATUS == dict(_engine.STATUS) == {0: "ok", 1: "non-finite"}
    assert LEGS == tuple(_engine.LEGS) == ("LF", "RF", "LH", "RH")
    assert MODES == tuple(_engine.MODES) == ("P", "T", "B")
