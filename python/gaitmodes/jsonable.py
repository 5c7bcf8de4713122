"""One JSON cleaner for every result, the CLI's ``--json``, the report and the explorer."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_ready"]


def json_ready(v: Any) -> Any:
    """``v`` with NaN and infinities as None (JSON has none), NumPy values as Python's.

    Dicts (keys as strings), lists and tuples (as lists) and arrays are
    cleaned all the way down; anything else is returned as it is.

    >>> json_ready({"a": float("nan"), 1: (np.float64(2.0), np.int32(3))})
    {'a': None, '1': [2.0, 3]}
    """
    if isinstance(v, np.generic):  # before float: np.float64 is a float
        return json_ready(v.item())
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {str(k): json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_ready(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_ready(v.tolist())
    return v
