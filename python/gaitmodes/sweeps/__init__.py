"""Sweeps and gait maps: a grid over model parameters × random starts.

A sweep is described by a TOML spec (see ``docs/sweeps.md``)::

    preset = "horse"
    [params]            # overrides of the preset
    sigma = 0.0
    [grid]              # one dimension per key, in this order
    omega = { start = 0.4, stop = 3.2, num = 15 }
    gamma_P = [1.8, 2.0]
    [run]
    seeds = 8
    t_end = 2000.0
    window = 200.0
    dt = 0.01
    method = "euler"

Run ``r`` (grid points in C order, then seeds) is trajectory id ``r`` of the
noise and of its random initial phases, so every run's numbers are fixed by
the spec alone: the same whatever the chunking, the thread count, the number
of workers or which worker ran it. The work is cut into chunks of grid
points, each one batch-engine call; each finished chunk is written to the
Zarr store at once and recorded in ``progress.json``, so a killed sweep
resumes (``resume=True``) without recomputing what was stored.
"""

from ..fields import FIELDS
from .run import MAX_RUNS, MAX_STORE_BYTES, SCHEDULER_TIMEOUT, plan, run_chunk, sweep
from .spec import GRID_KEYS, Linspace, RunSettings, SweepSpec, load_spec
from .store import PROGRESS, STORE, gait_fractions, open_sweep, verify

__all__ = [
    "FIELDS",
    "GRID_KEYS",
    "MAX_RUNS",
    "MAX_STORE_BYTES",
    "PROGRESS",
    "SCHEDULER_TIMEOUT",
    "STORE",
    "Linspace",
    "RunSettings",
    "SweepSpec",
    "gait_fractions",
    "load_spec",
    "open_sweep",
    "plan",
    "run_chunk",
    "sweep",
    "verify",
]


def __getattr__(name: str) -> object:
    if name == "RunSpec":
        from . import spec

        return spec.RunSpec
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
