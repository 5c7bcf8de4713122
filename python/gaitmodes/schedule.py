r"""The leg frequency :math:`\omega(t)` as data.

A schedule is a list of knots :math:`(t_j, \omega_j)` joined by straight
lines; before the first knot :math:`\omega` is the first value, after the
last knot the last value. A constant is one knot, a ramp two, the paper's
up-and-down sweep three. No expression is ever evaluated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .model import ConfigError

__all__ = ["Schedule", "as_schedule"]


class Schedule:
    r"""Piecewise-linear :math:`\omega(t)` through knots.

    Parameters
    ----------
    knots : sequence of (t, omega) pairs
        Finite values, times strictly increasing.

    Examples
    --------
    >>> s = Schedule.up_down(0.35, 3.0, rate=1e-4)
    >>> s.knots
    ((0.0, 0.35), (26500.0, 3.0), (53000.0, 0.35))
    >>> round(float(s(40000.0)), 12)
    1.65
    """

    __slots__ = ("_knots",)

    def __init__(self, knots: Sequence[Sequence[float]]) -> None:
        try:
            pairs = [(float(t), float(w)) for t, w in knots]
        except (TypeError, ValueError):
            raise ConfigError(
                f"omega = {knots!r}: expected a number or a list of (t, omega) pairs"
            ) from None
        if not pairs:
            raise ConfigError("omega: a schedule needs at least one knot")
        for j, (t, w) in enumerate(pairs):
            if not math.isfinite(t):
                raise ConfigError(f"omega knot {j}: time = {t}: must be finite")
            if not math.isfinite(w):
                raise ConfigError(f"omega knot {j}: omega = {w}: must be finite")
            if j and t <= pairs[j - 1][0]:
                raise ConfigError(
                    f"omega knot {j}: time = {t}: must be > {pairs[j - 1][0]} "
                    "(knot times strictly increasing)"
                )
        self._knots = tuple(pairs)

    @classmethod
    def constant(cls, omega: float) -> Schedule:
        """A constant frequency."""
        return cls([(0.0, omega)])

    @classmethod
    def ramp(cls, t0: float, omega0: float, t1: float, omega1: float) -> Schedule:
        """A linear ramp from ``omega0`` at ``t0`` to ``omega1`` at ``t1``, constant outside."""
        return cls([(t0, omega0), (t1, omega1)])

    @classmethod
    def up_down(
        cls, omega_min: float = 0.35, omega_max: float = 3.0, rate: float = 1e-4, t0: float = 0.0
    ) -> Schedule:
        """The paper's sweep: up from ``omega_min`` to ``omega_max`` at ``rate``, then back down."""
        if not (rate > 0 and math.isfinite(rate)):
            raise ConfigError(f"rate = {rate}: must be a finite number > 0")
        if not omega_max > omega_min:
            raise ConfigError(f"omega_max = {omega_max}: must be > omega_min = {omega_min}")
        # Rounded to 1e-6 so that e.g. 2.65 / 1e-4 gives the knot 26500, not 26499.999999999996.
        span = round((omega_max - omega_min) / rate, 6)
        return cls([(t0, omega_min), (t0 + span, omega_max), (t0 + 2 * span, omega_min)])

    @property
    def knots(self) -> tuple[tuple[float, float], ...]:
        """The knots ``((t, omega), ...)``."""
        return self._knots

    @property
    def times(self) -> np.ndarray:
        """Knot times."""
        return np.array([t for t, _ in self._knots])

    @property
    def values(self) -> np.ndarray:
        """Knot values."""
        return np.array([w for _, w in self._knots])

    def __call__(self, t: Any) -> np.ndarray:
        """ω at time(s) ``t``."""
        return np.interp(t, self.times, self.values)

    @property
    def is_constant(self) -> bool:
        """Whether ω never changes."""
        return bool(np.all(self.values == self.values[0]))

    def max(self) -> float:
        """The largest ω."""
        return float(self.values.max())

    def to_json(self) -> float | list[list[float]]:
        """A number for a constant, else a list of ``[t, omega]``."""
        if self.is_constant:
            return float(self.values[0])
        return [[t, w] for t, w in self._knots]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Schedule) and self._knots == other._knots

    def __hash__(self) -> int:
        return hash(self._knots)

    def __repr__(self) -> str:
        if len(self._knots) == 1:
            return f"Schedule.constant({self._knots[0][1]!r})"
        return f"Schedule({list(self._knots)!r})"


def as_schedule(omega: Any) -> Schedule:
    """A :class:`Schedule` from a number, a list of ``(t, omega)`` pairs, or a Schedule."""
    if isinstance(omega, Schedule):
        return omega
    if isinstance(omega, (int, float, np.floating, np.integer)) and not isinstance(omega, bool):
        w = float(omega)
        if not math.isfinite(w):
            raise ConfigError(f"omega = {w}: must be finite")
        return Schedule.constant(w)
    if isinstance(omega, str):
        raise ConfigError(
            f"omega = {omega!r}: expressions are not evaluated; give a number or (t, omega) knots"
        )
    return Schedule(omega)
