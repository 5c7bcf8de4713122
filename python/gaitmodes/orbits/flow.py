"""The engine's orbit flow and Poincaré section at one parameter set and ω."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _engine
from ..errors import ConvergenceError
from ..model import Params

__all__ = ["MAX_SECTION_TIME", "MAX_STEPS", "ORBIT_METHODS", "Flow"]

ORBIT_METHODS = ("rk4", "heun", "euler")
"""The methods an orbit is computed with (deterministic), the default first."""
MAX_STEPS = 100_000
"""The most steps per period: one flow with its variations then takes about 0.2 s
(an engine call is not interrupted inside; Ctrl-C stops between calls)."""
MAX_SECTION_TIME = 2000.0
"""How long the search for the section waits for the front left leg to come round."""


class Flow:
    """One parameter set at one ω, as the engine's orbit functions take it.

    ``flow`` integrates the state (and its variational equations) over a
    time with the method's fixed steps; ``section`` runs to the Poincaré
    section θ_LF ≡ 0. A non-finite state is a :class:`ConvergenceError`.
    """

    def __init__(self, p: Params, omega: float, method: str, steps: int) -> None:
        self.p, self.omega, self.method, self.steps = p, omega, method, steps
        self.table = p.row().reshape(1, -1)
        self.coupling = np.asarray(p.coupling, dtype=float).reshape(1, 4, 3)

    def flow(
        self,
        y: np.ndarray,
        period: float,
        steps: int | None = None,
        sample: bool = False,
        variations: bool = True,
    ) -> dict[str, np.ndarray]:
        """The flow over ``period``; without ``variations`` only ``end`` (and ``samples``)."""
        return _no_orbit_if_nonfinite(
            _engine.orbit_flow,
            self.table,
            self.coupling,
            self.omega,
            np.ascontiguousarray(y, dtype=float),
            float(period),
            self.steps if steps is None else steps,
            method=self.method,
            variations=variations,
            sample=sample,
        )

    def section(self, y: np.ndarray, max_time: float) -> tuple[np.ndarray, float] | None:
        """The state and time where the front left leg next reaches the section (None: never)."""
        return _no_orbit_if_nonfinite(
            _engine.orbit_section,
            self.table,
            self.coupling,
            self.omega,
            np.ascontiguousarray(y, dtype=float),
            0.01,
            max_time,
            method="rk4",
        )


def _no_orbit_if_nonfinite(call: Any, *args: Any, **kwargs: Any) -> Any:
    """An engine orbit call, its non-finite state (ArithmeticError) a ConvergenceError."""
    try:
        return call(*args, **kwargs)
    except ArithmeticError as exc:
        raise ConvergenceError(f"no periodic orbit: {exc}") from None
