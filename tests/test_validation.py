"""Every validation error names the parameter and the allowed range."""

import math
import re

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError

ALLOWED_PARAMS = "g, gamma_P, gamma_T, gamma_B, k_P, k_T, k_B, sigma, n"
INIT_SHAPES = (
    "give a phase, 4 phases, a 10-state (4 phases, mu_P, mu_T, mu_B, dmu_P, dmu_T, dmu_B), "
    "or (1, 4) / (1, 10)"
)


# The whole message, word for word: it is what a user reads.
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "dt = 0.0: allowed a finite number > 0"),
        ({"dt": -0.01}, "dt = -0.01: allowed a finite number > 0"),
        ({"dt": math.nan}, "dt = nan: allowed a finite number > 0"),
        ({"dt": math.inf}, "dt = inf: allowed a finite number > 0"),
        ({"dt": "fast"}, "dt = 'fast': allowed a finite number > 0"),
        ({"t_end": 0.0}, "t_end = 0.0: allowed a finite number > 0"),
        ({"t_end": -5.0}, "t_end = -5.0: allowed a finite number > 0"),
        ({"t_end": 1.005, "dt": 0.01}, "t_end = 1.005: must be a whole number of steps dt = 0.01"),
        (
            {"t_end": 1e17, "dt": 1.0, "window": 1.0},
            "t_end = 1e+17: allowed t_end / dt <= 2**53 steps (dt = 1)",
        ),
        ({"window": 0.0}, "window = 0.0: allowed a finite number > 0"),
        ({"window": 50.0, "t_end": 10.0}, "window = 50.0: allowed 0 < window <= t_end = 10.0"),
        ({"method": "midpoint"}, "method = 'midpoint': allowed 'euler', 'heun', 'rk4'"),
        (
            {"method": "rk4", "sigma": 0.1},
            "sigma = 0.1: method 'rk4' is deterministic (sigma = 0); use 'euler' or 'heun' with noise",
        ),
        (
            {"sigma": -0.1},
            "sigma = -0.1: allowed a finite number >= 0",
        ),
        (
            {"gamma_P": math.nan},
            "gamma_P = nan: allowed a finite number >= 0",
        ),
        ({"k_T": 0.0}, "k_T = 0.0: allowed a finite number > 0"),
        ({"g": math.inf}, "g = inf: allowed a finite number"),
        (
            {"gamma_Q": 1.0},
            f"gamma_Q: unknown parameter (allowed: {ALLOWED_PARAMS})",
        ),
        (
            {"n": np.zeros((3, 3))},
            "n (coupling matrix) = array([[0., 0., 0.], [0., 0., 0.], [0., 0., 0.]]): "
            "allowed shape (4, 3) (legs x modes), not (3, 3)",
        ),
        (
            {"n": [[math.nan] * 3] * 4},
            "n (coupling matrix) = [[nan, nan, nan], [nan, nan, nan], [nan,… (68 characters): "
            "allowed finite entries",
        ),
        ({"init": np.zeros(5)}, f"init: shape (5,) not allowed; {INIT_SHAPES}"),
        ({"init": [math.nan] * 4}, "init = nan: allowed finite values"),
        ({"init": "upright"}, "init = 'upright': allowed 'random', 'stance', a phase, or an array"),
        ({"seed": -1}, "seed = -1: allowed an integer 0 <= seed <= 2**64 - 1"),
        ({"record": "some"}, "record = 'some': allowed 'window', 'all', 'none', or a time span"),
        ({"record": 20.0}, "record = 20.0: allowed a span 0 < record <= t_end = 10.0"),
        ({"record": -1.0}, "record = -1.0: allowed a finite number > 0"),
        ({"record_every": 0}, "record_every = 0: allowed an integer >= 1"),
        ({"record_every": 1.5}, "record_every = 1.5: allowed an integer >= 1"),
        ({"capacity": -1}, "capacity = -1: allowed an integer 0 <= capacity <= 1000000"),
        (
            {"capacity": 2_000_000},
            "capacity = 2000000: allowed an integer 0 <= capacity <= 1000000",
        ),
        ({"capacity": 2.5}, "capacity = 2.5: allowed an integer 0 <= capacity <= 1000000"),
        (
            {"gamma_T": 0.0},
            "gamma_T = 0.0: method 'euler' is unstable at every dt on an undamped mode; "
            "allowed gamma > 0, or use method 'rk4'",
        ),
    ],
)
def test_bad_input(kwargs, message):
    kw = {"t_end": 10.0, "window": 5.0, **kwargs}
    with pytest.raises(ConfigError) as info:
        gm.simulate("horse", 1.5, **kw)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("omega", "message"),
    [
        (math.nan, "omega = nan: must be finite"),
        (
            "1.5 + t",
            "omega = '1.5 + t': expressions are not evaluated; give a number or (t, omega) knots",
        ),
        (
            [(0.0, 1.0), (0.0, 2.0)],
            "omega knot 1: time = 0.0: must be > 0.0 (knot times strictly increasing)",
        ),
        ([(0.0, 1.0), (1.0, math.inf)], "omega knot 1: omega = inf: must be finite"),
        ([], "omega: a schedule needs at least one knot"),
    ],
)
def test_bad_omega(omega, message):
    with pytest.raises(ConfigError) as info:
        gm.simulate("horse", omega, t_end=10.0, window=5.0)
    assert str(info.value) == message


def test_unknown_preset():
    with pytest.raises(ConfigError, match=r"preset = 'zebra': unknown \(allowed: camel, horse\)"):
        gm.simulate("zebra", 1.5)


@pytest.mark.parametrize(
    ("method", "limit", "bad", "good"), [("euler", 0.25, 0.3, 0.2), ("heun", 0.5, 0.6, 0.4)]
)
def test_step_stability_limit(method, limit, bad, good):
    # The pitch mode (gamma_B = 4, k_B = 16, eigenvalues -2 ± i√12) sets the limit:
    # Euler's is gamma/k; Heun's |1 + z + z²/2| reaches 1 at z = 0.5 λ = -1 ± i√3.
    assert gm._engine.step_limit(method, 4.0, 16.0) == pytest.approx(limit, rel=1e-6)
    with pytest.raises(
        ConfigError,
        match=rf"dt = {bad}: allowed dt < {limit:g} for method '{method}' \(stability limit of mode B",
    ):
        gm.simulate("horse", 1.5, dt=bad, t_end=bad * 100, method=method, window=bad * 10)
    gm.simulate("horse", 1.0, dt=good, t_end=good * 100, method=method, window=good * 10)


def test_rk4_limit_is_wider():
    assert gm._engine.step_limit("rk4", 4.0, 16.0) > 0.25
    gm.simulate("horse", 1.5, dt=0.3, t_end=30.0, method="rk4", window=3.0)


def test_undamped_mode():
    with pytest.raises(ConfigError, match=r"gamma_T = 0.0: method 'euler' is unstable at every dt"):
        gm.simulate("horse", 1.5, gamma_T=0.0, t_end=10.0)
    gm.simulate("horse", 1.5, gamma_T=0.0, t_end=10.0, window=5.0, method="rk4")


def test_non_finite_trajectory_raises_with_when():
    huge = [[1e200] * 3] * 4
    with pytest.raises(
        gm.IntegrationError, match=r"trajectory 0 went non-finite at t = [0-9.]+ \(step \d+\)"
    ):
        gm.simulate("horse", 1.5, t_end=10.0, window=5.0, n=huge, throw=True)
    sim = gm.simulate("horse", 1.5, t_end=10.0, window=5.0, n=huge)
    assert re.match(r"the state went non-finite at t = [0-9.]+ \(step \d+\)", sim.message)


def test_non_finite_in_ensemble_is_a_status():
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ok = gm.Params.preset("horse")
    ens = gm.ensemble([ok, huge, ok], 1.5, n=3, t_end=20.0, window=10.0)
    assert list(ens.status_codes) == [0, 1, 0]
    assert list(ens.labels)[1] == "failed"
    assert ens.summary()["n_failed"] == 1
    assert 0 < ens.raw["fail_time"][1] < 20.0
    with pytest.raises(gm.IntegrationError, match=r"trajectory 1 went non-finite"):
        ens.raise_on_failure()


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        (("horse", 1.5), {"n": 0}, "n = 0: allowed an integer 1 <= n <= 2**32"),
        (("horse", 1.5), {"n": 2.0}, "n = 2.0: allowed an integer 1 <= n <= 2**32"),
        (("horse", 1.5), {"n": True}, "n = True: allowed an integer 1 <= n <= 2**32"),
        (
            ("horse", [1.0, 2.0]),
            {"n": 3},
            "omega = [1.0, 2.0]: allowed one omega for all trajectories, or one per trajectory (3)",
        ),
        (
            (["horse", "camel"], 1.5),
            {"n": 3},
            "model = ['horse', 'camel']: allowed one model for all trajectories, or one per "
            "trajectory (3)",
        ),
        (
            ("horse", 1.5),
            {"n": 2, "first_id": 2**32 - 1},
            "first_id = 4294967295: allowed an integer 0 <= first_id <= 4294967294",
        ),
        (
            ("horse", 1.5),
            {"n": 2, "first_id": -1},
            "first_id = -1: allowed an integer 0 <= first_id <= 4294967294",
        ),
        (("horse", 1.5), {"n": 2, "chunk": 0}, "chunk = 0: allowed an integer >= 1"),
        ((3.0, 1.5), {"n": 2}, "model = 3.0: allowed a preset name, a Params, or a list of them"),
        (("zebra", 1.5), {"n": 2}, "preset = 'zebra': unknown (allowed: camel, horse)"),
    ],
)
def test_ensemble_argument_errors(args, kwargs, message):
    with pytest.raises(ConfigError) as info:
        gm.ensemble(*args, t_end=10.0, window=5.0, **kwargs)
    assert str(info.value) == message


def test_engine_rejects_bad_arrays_itself():
    # The binding validates too, so a caller of the raw engine gets errors, not panics.
    e = gm._engine
    ok = dict(method="euler", dt=0.01, n_steps=10, seed=0)
    p = np.array([[0.5, 2.0, 1.8, 4.0, 3.9, 4.0, 16.0, 0.0]])
    n = np.array([gm.Params().coupling])
    kt, kw, kc = np.zeros((1, 1)), np.ones((1, 1)), np.ones(1, dtype=np.int64)
    y0, ids = np.zeros((1, 10)), np.zeros(1, dtype=np.uint64)
    with pytest.raises(ValueError, match="params: expected 8 columns"):
        e.run_batch(p[:, :7], n, kt, kw, kc, y0, ids, **ok)
    with pytest.raises(ValueError, match="initial state: expected 10 columns"):
        e.run_batch(p, n, kt, kw, kc, y0[:, :9], ids, **ok)
    with pytest.raises(ValueError, match="k_B = -1"):
        e.run_batch(p * np.array([1, 1, 1, 1, 1, 1, -1 / 16, 1]), n, kt, kw, kc, y0, ids, **ok)
    with pytest.raises(ValueError, match="dt = 0.5"):
        e.run_batch(p, n, kt, kw, kc, y0, ids, **{**ok, "dt": 0.5})
    with pytest.raises(ValueError, match="method"):
        e.run_batch(p, n, kt, kw, kc, y0, ids, **{**ok, "method": "x"})


def test_every_bad_parameter_is_named_at_once():
    # Several problems in one call: each is reported, in order, "; " apart.
    with pytest.raises(ConfigError) as info:
        gm.Params(gamma_Q=1.0, k_B=-1.0, sigma=-2.0)
    parts = str(info.value).split("; ")
    assert len(parts) == 3
    assert parts[0] == "k_B = -1.0: allowed a finite number > 0"
    assert parts[1] == "sigma = -2.0: allowed a finite number >= 0"
    assert parts[2].startswith("gamma_Q: unknown parameter (allowed: g, gamma_P")


def test_interrupted_says_so():
    exc = gm.Interrupted(None)
    assert str(exc) == "interrupted" and exc.partial is None
    assert isinstance(exc, KeyboardInterrupt)


def test_errors_after_the_coupling_and_every_unknown_name_are_kept():
    with pytest.raises(ConfigError) as info:
        gm.Params(n=np.zeros((3, 3)), gamma_Q=1.0, k_Z=2.0)
    parts = str(info.value).split("; ")
    assert parts[0].endswith(": allowed shape (4, 3) (legs x modes), not (3, 3)")
    assert parts[1].startswith("gamma_Q: unknown parameter")
    assert parts[2].startswith("k_Z: unknown parameter")


def test_params_takes_the_coupling_matrix_by_either_name_once() -> None:
    m = np.array(gm.PAPER_COUPLING) * -1.0
    a = gm.Params(coupling=m)
    assert a == gm.Params(n=m.tolist()) and np.array_equal(a.coupling, m)
    assert gm.Params.preset("camel", coupling=m).coupling.tolist() == m.tolist()
    assert gm.Params().replace(coupling=m) == a
    with pytest.raises(ConfigError, match="coupling and n"):
        gm.Params(coupling=m, n=m)
    with pytest.raises(ConfigError, match="coupling and n"):
        gm.Params().replace(coupling=m, n=m)
    # Every function's **overrides take it (their n may be a trajectory count).
    o = gm.orbit("horse", 1.5, gait="trot", steps=200, coupling=gm.PAPER_COUPLING)
    assert o.params.coupling.tolist() == [list(r) for r in gm.PAPER_COUPLING]
    ctl = gm.GaitController("horse", coupling=m)
    assert np.array_equal(ctl.params.coupling, m)
    with pytest.raises(ConfigError, match="n \\(coupling matrix\\)"):
        gm.Params(coupling=[[1.0, 2.0]])
