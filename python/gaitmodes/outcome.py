"""How a computation ended: one vocabulary of outcomes for every result.

Every result object (:class:`~gaitmodes.Simulation`, :class:`~gaitmodes.Ensemble`,
the ensemble's tally, :class:`~gaitmodes.Orbit`, a continuation and its
branches and bifurcations, a curve of stability changes, a hysteresis ramp, a
robot run and the robot's ramp) carries

* ``status``: one key of :data:`STATUSES`;
* ``success``: whether that outcome is a result to use (the status's entry);
* ``message``: one line saying what happened, for a person.

as scipy's ``solve_ivp`` result does. The functions that make them raise only
for bad input (:class:`~gaitmodes.errors.ConfigError`), unless asked to with
``throw=True``: then a failed outcome raises its error
(:class:`~gaitmodes.errors.IntegrationError` or
:class:`~gaitmodes.errors.ConvergenceError`) with the same message.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["STATUSES", "Outcome", "check_status", "worst"]


@dataclass(frozen=True)
class _Entry:
    success: bool
    meaning: str


STATUSES: dict[str, _Entry] = {
    "ok": _Entry(True, "done as asked"),
    "fell": _Entry(
        True, "the robot fell: a physical outcome, and the run up to the fall is the result"
    ),
    "out-of-range": _Entry(
        True, "stopped where a parameter leaves its allowed range (a branch's natural end)"
    ),
    "non-finite": _Entry(False, "the state became non-finite (NaN or inf); stopped there"),
    "no-convergence": _Entry(
        False, "Newton's iteration did not converge (no periodic orbit, or none located)"
    ),
    "budget": _Entry(False, "stopped when its budget (points or steps) was spent"),
    "interrupted": _Entry(False, "stopped by Ctrl-C; what finished is kept"),
}
"""Every outcome a result can have: whether it counts as success, and what it means.

The engine's per-trajectory codes (``gaitmodes.result.STATUS``) are names
from here."""

_ORDER = tuple(STATUSES)


def check_status(status: str) -> str:
    """``status`` if it is in the vocabulary (an internal check: a typo is a bug)."""
    if status not in STATUSES:
        raise AssertionError(f"unknown status {status!r}")
    return status


def worst(statuses: Iterable[str]) -> str:
    """The most serious of several outcomes (``ok`` when there are none).

    Failures rank above successes, and within each the later in the
    vocabulary above the earlier: a batch with any non-finite run is
    ``non-finite``.
    """
    rank = {s: (not STATUSES[s].success, i) for i, s in enumerate(_ORDER)}
    return max((check_status(s) for s in statuses), key=rank.__getitem__, default="ok")


class Outcome:
    """The ``status`` / ``success`` / ``message`` every result has.

    Subclasses set ``status`` and ``message`` (attributes, dataclass fields or
    properties); ``success`` follows from the status.
    """

    @property
    def status(self) -> str:
        """A key of :data:`STATUSES`."""
        raise NotImplementedError

    @property
    def message(self) -> str:
        """One line saying what happened."""
        raise NotImplementedError

    @property
    def success(self) -> bool:
        """Whether the outcome is a result to use (see :data:`STATUSES`)."""
        return STATUSES[self.status].success

    def outcome(self) -> dict[str, Any]:
        """``status``, ``success`` and ``message``: the head of every ``to_dict()``."""
        return {"status": self.status, "success": self.success, "message": self.message}
