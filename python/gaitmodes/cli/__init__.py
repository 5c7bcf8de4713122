"""The ``gaitmodes`` command line.

Every model parameter is settable with ``--set NAME=VALUE`` (repeatable;
names as in :class:`gaitmodes.Params`: ``g, gamma_P, gamma_T, gamma_B, k_P,
k_T, k_B, sigma``, and ``n`` as a JSON 4x3 list). ``--sigma`` is a shorthand.
``--omega`` takes a number or piecewise-linear knots ``t:omega,t:omega,...``.
Values are parsed as numbers or JSON, never evaluated.
"""

from . import (  # noqa: F401
    continuation,
    curves,
    demo,
    ensemble,
    explore,
    hysteresis,
    orbit,
    reproduce,
    robot,
    simulate,
    sweep,
)
from .app import main
from .options import parse_init, parse_omega, parse_sets, plot_target

__all__ = ["main", "parse_init", "parse_omega", "parse_sets", "plot_target"]
