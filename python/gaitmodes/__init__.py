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
from .branches import Continuation, continuation
from .control import ControllerOutput, GaitController
from .curves import Curves, bifurcation_curves
from .errors import (
    ConfigError,
    ConvergenceError,
    IntegrationError,
    Interrupted,
    MissingExtra,
    ModelChangeWarning,
    OutputError,
)
from .gait import GAITS, GaitSummary, analyse_events, classify, events_from_phases, gait_along
from .model import LEGS, MODES, PAPER_COUPLING, PRESETS, Params, preset
from .orbits import Multipliers, Orbit, orbit
from .ramps import Ramp, hysteresis
from .result import Ensemble, Simulation
from .schedule import Schedule
from .simulation import ensemble, simulate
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
    "ModelChangeWarning",
    "Multipliers",
    "Orbit",
    "OutputError",
    "Params",
    "Ramp",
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
    "hysteresis",
    "load_spec",
    "open_sweep",
    "orbit",
    "outcome",
    "preset",
    "simulate",
    "sweep",
]


# The modules that were named after their main function (and so were
# shadowed by it here) have their own names now: gaitmodes.orbits,
# .branches, .simulation, .ramps. Their old paths still import, for one
# release, with a DeprecationWarning; `gaitmodes.orbit` & co. stay the
# functions.
_MOVED = {
    "gaitmodes.orbit": "gaitmodes.orbits",
    "gaitmodes.continuation": "gaitmodes.branches",
    "gaitmodes.simulate": "gaitmodes.simulation",
    "gaitmodes.hysteresis": "gaitmodes.ramps",
}


def _install_moved() -> None:
    import importlib
    import importlib.abc
    import importlib.machinery
    import sys
    import types
    from collections.abc import Sequence

    class Moved(importlib.abc.MetaPathFinder, importlib.abc.Loader):
        def find_spec(
            self,
            name: str,
            path: Sequence[str] | None,
            target: types.ModuleType | None = None,
            /,
        ) -> importlib.machinery.ModuleSpec | None:
            if name not in _MOVED:
                return None
            return importlib.machinery.ModuleSpec(name, self)

        def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
            return None  # a plain module, filled in below

        def exec_module(self, module: types.ModuleType) -> None:
            # A stand-in that reads every name from the new module.
            errors.warn_deprecated(f"the module {module.__name__}", _MOVED[module.__name__])
            target = importlib.import_module(_MOVED[module.__name__])
            module.__doc__ = target.__doc__
            setattr(module, "__all__", list(getattr(target, "__all__", ())))  # noqa: B010
            module.__getattr__ = lambda name: getattr(target, name)  # type: ignore[method-assign]

    class Package(types.ModuleType):
        def __setattr__(self, name: str, value: object) -> None:
            # Importing an old path binds it on the package: keep the function.
            if f"{__name__}.{name}" in _MOVED and isinstance(value, types.ModuleType):
                return
            super().__setattr__(name, value)

    sys.meta_path.append(Moved())
    sys.modules[__name__].__class__ = Package


_install_moved()
