"""Checks of user input, in one voice.

Every refusal is a :class:`~gaitmodes.errors.ConfigError` whose message reads
``NAME = VALUE: allowed …``, with NAME a setting the user can change and
VALUE echoed in at most :data:`ECHO_LIMIT` characters. The public entry
points are strict: counts are ints, reals are ints or floats (NumPy scalars
included), and neither accepts a bool or a string.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from .errors import ConfigError, MissingExtra, warn_deprecated

__all__ = [
    "ECHO_LIMIT",
    "MissingExtra",
    "count",
    "max_threads",
    "real",
    "refuse",
    "renamed_span",
    "show",
    "span",
    "trim",
]

ECHO_LIMIT = 60
"""The most characters of a value a message echoes."""


def show(value: Any) -> str:
    """``repr(value)``, cut to :data:`ECHO_LIMIT` characters with its length noted."""
    try:
        text = repr(value)
    except Exception:  # a value whose repr fails is still named
        text = f"<{type(value).__name__}>"
    return trim(text)


def trim(text: str) -> str:
    """``text`` on one line, cut to :data:`ECHO_LIMIT` characters with its length noted."""
    text = " ".join(text.split())
    if len(text) <= ECHO_LIMIT:
        return text
    return f"{text[: ECHO_LIMIT - 20]}… ({len(text)} characters)"


def refuse(name: str, value: Any, allowed: str) -> ConfigError:
    """The error ``NAME = VALUE: allowed ALLOWED`` (raise it)."""
    return ConfigError(f"{name} = {show(value)}: allowed {allowed}")


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def real(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    why: str = "",
) -> float:
    """A finite real in the given range, as a float (``why`` explains the range)."""
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    allowed = " ".join(["a finite number", " and ".join(parts)]).rstrip()
    allowed += f" ({why})" if why else ""
    if not _is_real(value):
        raise refuse(name, value, allowed)
    v = float(value)
    if not math.isfinite(v):
        raise refuse(name, value, allowed)
    if low is not None and (v < low or (low_open and v == low)):
        raise refuse(name, value, allowed)
    if high is not None and (v > high or (high_open and v == high)):
        raise refuse(name, value, allowed)
    return v


def span(
    name: str,
    value: Any,
    *,
    low: float,
    high: float,
    ordered: bool = True,
    why: str = "",
) -> tuple[float, float]:
    """A pair ``(a, b)`` of finite reals in ``[low, high]``, ``a < b`` (``ordered``) or ``a != b``.

    The one spelling of a range in the API (``omega_range``, ``param_range``);
    the CLI spells it ``--from``/``--to``.
    """
    rel = "<" if ordered else "!="
    allowed = f"(a, b) with {low:g} <= a, b <= {high:g} and a {rel} b" + (
        f" ({why})" if why else ""
    )
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise refuse(name, value, allowed)
    a, b = value
    if not (_is_real(a) and _is_real(b)):
        raise refuse(name, value, allowed)
    fa, fb = float(a), float(b)
    ok = all(math.isfinite(v) and low <= v <= high for v in (fa, fb))
    if not ok or (fa >= fb if ordered else fa == fb):
        raise refuse(name, value, allowed)
    return fa, fb


def renamed_span(
    name: str, value: Any, old: dict[str, Any], default: tuple[float, float], where: str
) -> Any:
    """``value``, or the pair the deprecated two names in ``old`` give (with a warning).

    ``old`` maps each old keyword (first end, second end) to what was passed
    (None: not passed); an end not passed keeps ``default``'s.
    """
    given = {k: v for k, v in old.items() if v is not None}
    if not given:
        return default if value is None else value
    names = list(old)
    if value is not None:
        raise refuse(name, value, f"left out when {' and '.join(given)} is given (deprecated)")
    warn_deprecated(f"{where}({', '.join(f'{k}=' for k in names)})", f"{where}({name}=(a, b))")
    return (given.get(names[0], default[0]), given.get(names[1], default[1]))


def count(
    name: str, value: Any, *, low: int = 0, high: int | None = None, high_text: str | None = None
) -> int:
    """An integer in ``[low, high]``, as an int (``high_text`` writes the bound)."""
    if high is None:
        allowed = f"an integer >= {low}"
    else:
        allowed = f"an integer {low} <= {name} <= {high_text or high}"
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise refuse(name, value, allowed)
    v = int(value)
    if v < low or (high is not None and v > high):
        raise refuse(name, value, allowed)
    return v


def cores() -> int:
    """The cores this process may run on (its CPU affinity; the machine's count elsewhere)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def max_threads() -> int:
    """The most worker threads allowed: four per core, at least 64."""
    return max(64, 4 * (os.cpu_count() or 1))
