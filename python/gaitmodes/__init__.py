"""gaitmodes: the body-coupled oscillator model of quadruped gait (Tero et al.).

Four leg phase oscillators, not connected to each other, interact only through
three damped body modes (roll, twist, pitch) and switch between walk, trot or
pace, and bound as the leg frequency ω rises.

>>> import gaitmodes
>>> sim = gaitmodes.simulate("horse", omega=3.0, t_end=2000, window=200, seed=2)
>>> sim.gait.gait
'bound'
"""

from importlib.metadata import PackageNotFoundError, version

from . import errors, outcome
from .continuation import Continuation, continuation
from .control import ControllerOutput, GaitController
from .curves import Curves, bifurcation_curves
from .errors import ConfigError, ConvergenceError, IntegrationError, Interrupted, MissingExtra
from .gait import GAITS, GaitSummary, analyse_events, classify, events_from_phases, gait_along
from .model import LEGS, MODES, PAPER_COUPLING, PRESETS, Params, preset
from .orbit import Multipliers, Orbit, orbit
from .result import Ensemble, Simulation
from .schedule import Schedule
from .simulate import ensemble, simulate
from .state import RunState
from .sweeps import SweepSpec, gait_fractions, load_spec, open_sweep, sweep

try:
    __version__ = version("gaitmodes")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = [
    "GAITS",
    "LEGS",
    "MODES",
    "PAPER_COUPLING",
    "PRESETS",
    "ConfigError",
    "Continuation",
    "ControllerOutput",
    "ConvergenceError",
    "Curves",
    "Ensemble",
    "GaitController",
    "GaitSummary",
    "IntegrationError",
    "Interrupted",
    "MissingExtra",
    "Multipliers",
    "Orbit",
    "Params",
    "RunState",
    "Schedule",
    "Simulation",
    "SweepSpec",
    "__version__",
    "analyse_events",
    "bifurcation_curves",
    "classify",
    "continuation",
    "ensemble",
    "errors",
    "events_from_phases",
    "gait_along",
    "gait_fractions",
    "load_spec",
    "open_sweep",
    "orbit",
    "outcome",
    "preset",
    "simulate",
    "sweep",
]
