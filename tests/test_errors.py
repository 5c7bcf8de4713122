"""Every exception in one module (gaitmodes.errors), the same class wherever it is imported from."""

from __future__ import annotations

import inspect
import json
import math

import numpy as np

import gaitmodes as gm
from gaitmodes import errors
from gaitmodes.jsonable import json_ready


def test_every_exception_of_the_package_is_defined_in_errors() -> None:
    exported = {n: getattr(gm, n) for n in gm.__all__ if inspect.isclass(getattr(gm, n))}
    excs = {n: c for n, c in exported.items() if issubclass(c, BaseException)}
    assert set(excs) == set(errors.__all__)
    for c in excs.values():
        assert c.__module__ == "gaitmodes.errors"
    # The old homes give the very same classes (nothing raised is lost to an
    # `except` written against them).
    from gaitmodes.checks import MissingExtra
    from gaitmodes.model import ConfigError
    from gaitmodes.orbits import ConvergenceError
    from gaitmodes.result import IntegrationError
    from gaitmodes.simulation import Interrupted

    assert (ConfigError, ConvergenceError, IntegrationError, Interrupted, MissingExtra) == (
        gm.ConfigError,
        gm.ConvergenceError,
        gm.IntegrationError,
        gm.Interrupted,
        gm.MissingExtra,
    )
    assert issubclass(gm.ConvergenceError, gm.IntegrationError)
    assert issubclass(gm.ConfigError, ValueError)


def test_json_ready_cleans_every_kind_of_value_all_the_way_down() -> None:
    v = {
        "nan": math.nan,
        "inf": (-math.inf, np.float32(np.inf)),
        3: [np.float64(1.5), np.int64(7), np.bool_(True), "x", None],
        "arr": np.array([[1.0, np.nan], [np.inf, 2.0]]),
        "deep": {"a": [{"b": np.float16(np.nan)}]},
    }
    out = json_ready(v)
    assert out == {
        "nan": None,
        "inf": [None, None],
        "3": [1.5, 7, True, "x", None],
        "arr": [[1.0, None], [None, 2.0]],
        "deep": {"a": [{"b": None}]},
    }
    assert type(out["3"][1]) is int and type(out["3"][2]) is bool
    json.dumps(out, allow_nan=False)  # strict JSON


def test_results_dicts_are_strict_json() -> None:
    sim = gm.simulate("horse", omega=1.5, t_end=400, window=200, seed=1)
    json.dumps(sim.gait.to_dict(), allow_nan=False)
    # A window too short for a stride has NaN measures: null in JSON.
    short = gm.simulate("horse", omega=0.3, t_end=5, window=5, seed=1).gait.to_dict()
    assert None in short["stride_periods"] or short["stride_period"] is None
    json.dumps(short, allow_nan=False)
