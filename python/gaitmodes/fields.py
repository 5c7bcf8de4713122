"""The measures each run is stored with: one table for the sweep store and an ensemble's dataset.

Each variable's extra dimensions, type, fill value (which means missing),
long name and units, and the CF flag attributes of the coded ones, so that
``gaitmodes.sweeps`` and ``Ensemble.to_xarray`` write the same variables.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _engine
from .gait import GAITS, PAIRS
from .model import LEGS, MODES

__all__ = ["EXTRA_DIMS", "FIELDS", "FLAGS", "attrs"]

FIELDS: dict[str, tuple[tuple[str, ...], Any, Any, str, str]] = {
    # name: (extra dimensions, dtype, fill value meaning missing, long_name, units)
    "gait": ((), np.int8, -1, "gait label (code; see flag_meanings)", "1"),
    "status": ((), np.int8, -1, "run status (code; see flag_meanings)", "1"),
    "stride_period": ((), np.float64, np.nan, "mean stride period", "model time"),
    "limb_phase": (
        (),
        np.float64,
        np.nan,
        "limb phase (lag of the fore behind the hind legs)",
        "fraction of stride",
    ),
    "duty_factor": (("leg",), np.float64, np.nan, "duty factor", "fraction of stride"),
    "phase_lag": (("leg",), np.float64, np.nan, "phase lag behind LF", "fraction of stride"),
    "lock": (("leg",), np.float64, np.nan, "phase locking to LF (1: locked)", "1"),
    "mode_amplitude": (("mode",), np.float64, np.nan, "body mode amplitude", "model length"),
    "pair_lag": (
        ("pair",),
        np.float64,
        np.nan,
        "lag of a leg pair's second leg behind its first",
        "fraction of stride",
    ),
    "pair_lock": (("pair",), np.float64, np.nan, "lock of a leg pair's lag (1: locked)", "1"),
}
"""The stored variables. Every fill value means missing: a chunk that was
never written, or was lost, reads back as gait −1 and NaN, never as a gait."""


EXTRA_DIMS = {"leg": len(LEGS), "mode": len(MODES), "pair": len(PAIRS)}
"""Sizes of the dimensions a stored variable may have beyond the grid and seed."""


def flags(codes: dict[int, str]) -> dict[str, Any]:
    """CF flag attributes for integer codes (names with spaces joined by '_')."""
    return {
        "flag_values": list(codes),
        "flag_meanings": " ".join(v.replace(" ", "_") for v in codes.values()),
    }


FLAGS: dict[str, dict[str, Any]] = {
    "gait": flags({-1: "not run or failed", **dict(enumerate(GAITS))}),
    "status": flags({-1: "not run", **dict(_engine.STATUS)}),
}
"""The CF flag attributes of the coded variables."""


def attrs(name: str) -> dict[str, Any]:
    """The attributes of variable ``name``: long name, units and flags."""
    _, _, _, long_name, units = FIELDS[name]
    return {"long_name": long_name, "units": units, **FLAGS.get(name, {})}
