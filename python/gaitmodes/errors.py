"""Every exception gaitmodes raises, in one place (re-exported by the package).

Bad input is a :class:`ConfigError` (exit 2 from the CLI); a numerical
failure an :class:`IntegrationError` or its :class:`ConvergenceError` (exit
1); something the environment lacks a :class:`MissingExtra` (exit 3); an
output the system would not let be written an :class:`OutputError` (exit 74); an
interrupted ensemble an :class:`Interrupted` (exit 130), holding what
finished.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .result import Ensemble, Tally

__all__ = [
    "ConfigError",
    "ConvergenceError",
    "IntegrationError",
    "Interrupted",
    "MissingExtra",
    "ModelChangeWarning",
    "OutputError",
]


def warn_deprecated(old: str, new: str) -> None:
    """One DeprecationWarning for a name kept for one release, pointing at its caller."""
    import warnings

    warnings.warn(f"{old} is deprecated: use {new}", DeprecationWarning, stacklevel=3)


class ConfigError(ValueError):
    """Invalid user input; the message names the parameter and the allowed range."""


class IntegrationError(RuntimeError):
    """A trajectory's state became non-finite."""


class ConvergenceError(IntegrationError):
    """Newton's iteration found no periodic orbit (a numerical failure: exit 1)."""


class MissingExtra(RuntimeError):
    """Something the environment lacks (an extra, a browser); the message says how to add it."""


class OutputError(RuntimeError):
    """An output could not be written (no space, an I/O error); the message names the path.

    Nothing partial is left under the path (see :mod:`gaitmodes.files`).
    """


class ModelChangeWarning(UserWarning):
    """A run continued from a :class:`~gaitmodes.RunState` with another model than the state's."""


class Interrupted(KeyboardInterrupt):
    """Raised when an ensemble is interrupted; ``.partial`` holds what finished."""

    def __init__(self, partial: Ensemble | Tally | None) -> None:
        super().__init__("interrupted")
        self.partial = partial
