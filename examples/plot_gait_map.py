"""
A gait map
==========

The most frequent gait of random starts on a grid of (ω, γ_P), from a
sweep: 8 values of ω, 3 of the roll damping γ_P, 4 random starts each,
stored as Zarr (a sweep can be resumed, or run on a Dask cluster). The
opacity of a cell is the share of its starts in the gait drawn.
"""

import tempfile
from pathlib import Path

import gaitmodes as gm
from gaitmodes import plot

spec = {
    "preset": "horse",
    "params": {"sigma": 0.0},
    "grid": {"omega": {"start": 0.5, "stop": 3.0, "num": 8}, "gamma_P": [1.8, 2.0, 2.2]},
    "run": {"seeds": 4, "t_end": 1000.0, "window": 150.0, "dt": 0.01, "method": "euler"},
}
out = Path(tempfile.mkdtemp()) / "sweep.zarr"
ds = gm.sweep(spec, out, yes=True)
print(gm.gait_fractions(ds).sel(gait="trot").round(2).to_pandas() if hasattr(ds, "sel") else ds)
fig = plot.gait_map_2d(ds, "omega", "gamma_P")
