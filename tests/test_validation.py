"""Every validation error names the parameter and the allowed range."""

import math

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.0}, r"dt = 0.0: allowed a finite number > 0"),
        ({"dt": -0.01}, r"dt = -0.01: allowed a finite number > 0"),
        ({"dt": math.nan}, r"dt = nan"),
        ({"dt": math.inf}, r"dt = inf"),
        ({"t_end": 0.0}, r"t_end = 0.0: allowed a finite number > 0"),
        ({"t_end": -5.0}, r"t_end = -5.0"),
        ({"t_end": 1.005, "dt": 0.01}, r"t_end = 1.005: must be a whole number of steps"),
        ({"window": 0.0}, r"window = 0.0"),
        ({"window": 50.0, "t_end": 10.0}, r"window = 50.0: allowed 0 < window <= t_end"),
        ({"method": "midpoint"}, r"method = 'midpoint': allowed 'euler', 'heun', 'rk4'"),
        ({"method": "rk4", "sigma": 0.1}, r"sigma = 0.1: method 'rk4' is deterministic"),
        ({"sigma": -0.1}, r"sigma = -0.1: Input should be greater than or equal to 0"),
        ({"gamma_P": math.nan}, r"gamma_P = nan"),
        ({"k_T": 0.0}, r"k_T = 0.0: Input should be greater than 0"),
        ({"g": math.inf}, r"g = inf"),
        ({"gamma_Q": 1.0}, r"gamma_Q: unknown parameter \(allowed: g, gamma_P"),
        (
            {"n": np.zeros((3, 3))},
            r"n \(coupling matrix\): coupling matrix must have shape \(4, 3\)",
        ),
        ({"n": [[math.nan] * 3] * 4}, r"coupling matrix entries must be finite"),
        ({"init": np.zeros(5)}, r"init: shape \(5,\) not allowed"),
        ({"init": [math.nan] * 4}, r"init: values must be finite"),
        ({"init": "upright"}, r"init = 'upright'"),
        ({"seed": -1}, r"seed = -1: allowed an integer in \[0, 2\*\*64\)"),
        ({"record": "some"}, r"record = 'some'"),
        ({"record_every": 0}, r"record_every = 0"),
    ],
)
def test_bad_input(kwargs, match):
    kw = {"t_end": 10.0, "window": 5.0, **kwargs}
    with pytest.raises(ConfigError, match=match):
        gm.simulate("horse", 1.5, **kw)


@pytest.mark.parametrize(
    ("omega", "match"),
    [
        (math.nan, r"omega = nan: must be finite"),
        ("1.5 + t", r"expressions are not evaluated"),
        ([(0.0, 1.0), (0.0, 2.0)], r"omega knot 1: time = 0.0: must be > 0.0"),
        ([(0.0, 1.0), (1.0, math.inf)], r"omega knot 1: omega = inf"),
        ([], r"at least one knot"),
    ],
)
def test_bad_omega(omega, match):
    with pytest.raises(ConfigError, match=match):
        gm.simulate("horse", omega, t_end=10.0, window=5.0)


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
    gm.simulate("horse", 1.5, dt=good, t_end=good * 100, method=method, window=good * 10)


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
        gm.simulate("horse", 1.5, t_end=10.0, window=5.0, n=huge)


def test_non_finite_in_ensemble_is_a_status():
    huge = gm.Params.preset("horse", n=[[1e200] * 3] * 4)
    ok = gm.Params.preset("horse")
    ens = gm.ensemble([ok, huge, ok], 1.5, n=3, t_end=20.0, window=10.0)
    assert list(ens.status) == [0, 1, 0]
    assert list(ens.labels)[1] == "failed"
    assert ens.summary()["n_failed"] == 1
    assert 0 < ens.raw["fail_time"][1] < 20.0
    with pytest.raises(gm.IntegrationError, match=r"trajectory 1 went non-finite"):
        ens.raise_on_failure()


def test_ensemble_argument_errors():
    with pytest.raises(ConfigError, match=r"n = 0: allowed an integer >= 1"):
        gm.ensemble("horse", 1.5, n=0)
    with pytest.raises(ConfigError, match=r"omega: got 2 entries for n = 3"):
        gm.ensemble("horse", [1.0, 2.0], n=3, t_end=10.0)
    with pytest.raises(ConfigError, match=r"first_id"):
        gm.ensemble("horse", 1.5, n=2, first_id=2**32 - 1, t_end=10.0)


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
    msg = str(info.value)
    assert msg.startswith("invalid parameters: ")
    parts = msg.removeprefix("invalid parameters: ").split("; ")
    assert len(parts) == 3
    assert parts[0] == "k_B = -1.0: Input should be greater than 0"
    assert parts[1] == "sigma = -2.0: Input should be greater than or equal to 0"
    assert parts[2].startswith("gamma_Q: unknown parameter (allowed: g, gamma_P")


def test_interrupted_says_so():
    exc = gm.Interrupted(None)
    assert str(exc) == "interrupted" and exc.partial is None
    assert isinstance(exc, KeyboardInterrupt)


def test_errors_after_the_coupling_and_every_unknown_name_are_kept():
    with pytest.raises(ConfigError) as info:
        gm.Params(n=np.zeros((3, 3)), gamma_Q=1.0, k_Z=2.0)
    parts = str(info.value).removeprefix("invalid parameters: ").split("; ")
    assert parts[0].startswith("n (coupling matrix): coupling matrix must have shape (4, 3)")
    assert parts[1].startswith("gamma_Q: unknown parameter")
    assert parts[2].startswith("k_Z: unknown parameter")
