"""Many robot runs at once: a grid over ω, gains, trunk settings and seeds, resumable in Zarr.

A grid spec is TOML in the sweep spec's form (docs/robot.md)::

    preset = "horse"

    [grid]
    omega = { start = 0.3, stop = 4.0, num = 12 }
    load_gain = [0.5, 1.0]

    [run]
    seeds = 5
    t_end = 200
    feedback = "load"

Every combination of the ``[grid]`` values is run ``seeds`` times (seed
``run.seed + s`` for the s-th; the same seeds at every point), each run a
physics run of :func:`~gaitmodes.robot.run` with the ``[run]`` settings and
the point's values. The runs go to worker processes (every core by
default), or to Dask; each finished run is written to ``out/robot.zarr``
at once, then marked done, so a grid stopped at any moment resumes with
``resume=True`` and recomputes only what was not marked. A run depends only
on its settings and seed, never on the worker or the order: the same spec
gives the same bits.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..checks import cores, count, max_threads, refuse
from ..gait import GAIT_PATTERNS, GAITS, limb_phase
from ..model import LEGS, MODES, PRESETS, ConfigError, as_params
from ..sweeps.spec import GridSpecBase, Linspace
from .body import BODIES, FEEDBACKS, TIME_SCALES, TRUNKS
from .trunk import TRUNK_JOINTS

__all__ = ["GRID_AXES", "RobotGridSpec", "grid", "load_grid_spec", "open_grid"]

STORE = "robot.zarr"

NUMBER_AXES = (
    "omega",
    "load_gain",
    "stiffness_scale",
    "damping_scale",
    "g",
    "gamma_P",
    "gamma_T",
    "gamma_B",
    "k_P",
    "k_T",
    "k_B",
)
NAME_AXES = {"preset": tuple(PRESETS), "feedback": FEEDBACKS, "trunk": TRUNKS, "impose": None}
GRID_AXES = (*NAME_AXES, *NUMBER_AXES)
"""What a grid may vary. ``impose`` takes gait names or ``"none"`` (emergent)."""
MODEL_KEYS = ("g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B")

MAX_GRID_RUNS = 100_000
"""The most runs one grid may hold."""

VARIABLES: dict[str, tuple[tuple[str, ...], str, Any]] = {
    "gait": ((), "int8", -1),
    "phase_gait": ((), "int8", -1),
    "fell": ((), "bool", False),
    "speed": ((), "float64", math.nan),
    "distance": ((), "float64", math.nan),
    "cost_of_transport": ((), "float64", math.nan),
    "froude": ((), "float64", math.nan),
    "stride_period": ((), "float64", math.nan),
    "limb_phase": ((), "float64", math.nan),
    "duty_factor": (("leg",), "float64", math.nan),
    "phase_lag": (("leg",), "float64", math.nan),
    "load": (("leg",), "float64", math.nan),
    "mode_rms": (("mode",), "float64", math.nan),
    "joint_rms": (("joint",), "float64", math.nan),
    "done": ((), "uint8", 0),
}
"""Each stored variable: its extra dimensions, dtype and fill value (``done``
is written last: 1 once the run's values are whole)."""
UNITS = {
    "speed": "m/s",
    "distance": "m",
    "cost_of_transport": "1",
    "froude": "1",
    "stride_period": "model time units",
    "load": "share of the static quarter of the weight (mean in the window)",
    "mode_rms": "model units (RMS)",
    "joint_rms": "rad (RMS)",
    "gait": f"code into {list(GAITS)}",
    "phase_gait": f"code into {list(GAITS)}",
}
EXTRA = {"leg": LEGS, "mode": MODES, "joint": TRUNK_JOINTS}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class RobotRunSettings(_Strict):
    """The ``[run]`` table: what every run of the grid shares."""

    seeds: int = Field(default=1, ge=1, le=10_000, description="runs per grid point, seeds seed..")
    seed: int = Field(default=0, ge=0, lt=2**32)
    t_end: float = Field(default=200.0, gt=0, le=1e5)
    window: float | None = Field(default=None, gt=0)
    body: str = "physics"
    feedback: str | None = None
    load_gain: float = Field(default=1.0, ge=0, le=10)
    trunk: str = "compliant"
    impose: str | None = None
    time_scale: float = Field(default=0.05, ge=TIME_SCALES[0], le=TIME_SCALES[1])
    settle: float = Field(default=200.0, ge=0, le=1e5)
    reach: bool | None = None
    stiffness_scale: float = Field(default=1.0, gt=0, le=1e3)
    damping_scale: float = Field(default=1.0, gt=0, le=1e3)

    @field_validator("body")
    @classmethod
    def _body(cls, v: str) -> str:
        return _one_of(v, BODIES)

    @field_validator("feedback")
    @classmethod
    def _feedback(cls, v: str | None) -> str | None:
        return None if v is None else _one_of(v, FEEDBACKS)

    @field_validator("trunk")
    @classmethod
    def _trunk(cls, v: str) -> str:
        return _one_of(v, TRUNKS)

    @field_validator("impose")
    @classmethod
    def _impose(cls, v: str | None) -> str | None:
        return None if v is None else _one_of(v, tuple(GAIT_PATTERNS))

    @model_validator(mode="after")
    def _window(self) -> RobotRunSettings:
        if self.window is not None and self.window > self.t_end:
            raise ValueError(f"window = {self.window}: allowed at most t_end = {self.t_end}")
        return self


def _one_of(v: str, allowed: tuple[str, ...]) -> str:
    if v not in allowed:
        raise ValueError(f"allowed one of {', '.join(allowed)}")
    return v


class RobotGridSpec(GridSpecBase):
    """A validated robot grid spec."""

    run: RobotRunSettings = RobotRunSettings()

    @field_validator("params")
    @classmethod
    def _params(cls, v: dict[str, float]) -> dict[str, float]:
        for k in v:
            if k not in MODEL_KEYS:
                raise ValueError(f"{k}: allowed keys {', '.join(MODEL_KEYS)}")
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict[str, Any]) -> dict[str, Any]:
        if not v:
            raise ValueError("allowed at least one of " + ", ".join(GRID_AXES))
        for k, vals in v.items():
            if k not in GRID_AXES:
                raise ValueError(f"{k}: allowed keys {', '.join(GRID_AXES)}")
            xs = vals.values() if isinstance(vals, Linspace) else vals
            if not xs:
                raise ValueError(f"{k}: allowed a non-empty list")
            if len(set(map(str, xs))) != len(xs):
                raise ValueError(f"{k}: allowed distinct values")
            if k in NAME_AXES:
                names = NAME_AXES[k] or ("none", *GAIT_PATTERNS)
                for x in xs:
                    if not isinstance(x, str) or x not in names:
                        raise ValueError(f"{k} = {x!r}: allowed {', '.join(names)}")
            elif any(isinstance(x, str) for x in xs):
                raise ValueError(f"{k}: allowed numbers")
        return v

    @model_validator(mode="after")
    def _points(self) -> RobotGridSpec:
        if self.n_runs > MAX_GRID_RUNS:
            raise ValueError(f"{self.n_runs} runs: allowed at most {MAX_GRID_RUNS}")
        for point in self.points():
            kw = self.kwargs(point)
            try:
                as_params(kw["model"], {k: kw[k] for k in MODEL_KEYS if k in kw})
            except ConfigError as e:
                raise ValueError(str(e)) from None
            w = kw["omega"]
            if not 0 <= w <= 20:
                raise ValueError(f"omega = {w}: allowed 0 <= omega <= 20")
            for k, lo, hi in (("load_gain", 0, 10), ("stiffness_scale", 0, 1e3)):
                if not lo <= kw[k] <= hi or (k == "stiffness_scale" and kw[k] == 0):
                    raise ValueError(f"{k} = {kw[k]}: allowed {lo} < {k} <= {hi}")
            if not 0 < kw["damping_scale"] <= 1e3:
                raise ValueError(f"damping_scale = {kw['damping_scale']}: allowed 0 < x <= 1000")
            if kw["feedback"] is not None and kw["body"] != "physics":
                raise ValueError("feedback: allowed only with body = 'physics'")
        return self

    def axes(self) -> dict[str, list[Any]]:
        """Each grid axis and its values, in the spec's order."""
        return {
            k: (v.values() if isinstance(v, Linspace) else list(v)) for k, v in self.grid.items()
        }

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid's shape (without the seeds)."""
        return tuple(len(v) for v in self.axes().values())

    @property
    def n_runs(self) -> int:
        """Runs in all: grid points times seeds."""
        return math.prod(self.shape) * self.run.seeds

    def points(self) -> list[dict[str, Any]]:
        """Every grid point, as axis values, in C order."""
        ax = self.axes()
        return [dict(zip(ax, combo, strict=True)) for combo in itertools.product(*ax.values())]

    def kwargs(self, point: dict[str, Any]) -> dict[str, Any]:
        """The keyword arguments of :func:`~gaitmodes.robot.run` at a grid point (no seed)."""
        r = self.run
        kw: dict[str, Any] = {
            "model": self.preset,
            "t_end": r.t_end,
            "window": r.window,
            "body": r.body,
            "feedback": r.feedback,
            "load_gain": r.load_gain,
            "trunk": r.trunk,
            "impose": r.impose,
            "time_scale": r.time_scale,
            "settle": r.settle,
            "reach": r.reach,
            "stiffness_scale": r.stiffness_scale,
            "damping_scale": r.damping_scale,
            "omega": 1.5,
            **self.params,
        }
        for k, v in point.items():
            if k == "preset":
                kw["model"] = v
            elif k == "impose":
                kw["impose"] = None if v == "none" else v
            else:
                kw[k] = v
        return kw

    def digest(self) -> str:
        """A checksum of the spec (a store holds the runs of one spec only)."""
        return hashlib.sha256(self.model_dump_json().encode()).hexdigest()[:16]


def load_grid_spec(spec: str | Path | dict[str, Any] | RobotGridSpec) -> RobotGridSpec:
    """A grid spec from a TOML file, TOML text or a dict; one line per refused key."""
    if isinstance(spec, RobotGridSpec):
        return spec
    if isinstance(spec, dict):
        data = spec
    else:
        import tomllib

        text = str(spec)
        path = Path(text)
        try:
            if "\n" not in text and path.suffix == ".toml":
                text = path.read_text()
            data = tomllib.loads(text)
        except FileNotFoundError:
            raise refuse("spec", str(spec), "a TOML file that exists") from None
        except (OSError, UnicodeDecodeError) as e:
            raise refuse(
                "spec", str(spec), f"a readable TOML file ({e.__class__.__name__})"
            ) from None
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"spec: not valid TOML ({e})") from None
    try:
        return RobotGridSpec.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(x) for x in err["loc"] if not isinstance(x, int))
        msg = err["msg"].removeprefix("Value error, ")
        raise ConfigError(f"spec {where}: {msg}" if where else f"spec: {msg}") from None


@functools.lru_cache(maxsize=4)
def _parsed(spec_json: str) -> tuple[RobotGridSpec, list[dict[str, Any]]]:
    """A worker's spec and its points, parsed once (not once a run)."""
    spec = RobotGridSpec.model_validate_json(spec_json)
    return spec, spec.points()


def run_point(spec_json: str, index: int, seed_index: int) -> dict[str, Any]:
    """One run of a grid: point ``index`` (C order) with its ``seed_index``-th seed."""
    from .runs import run

    spec, points = _parsed(spec_json)
    kw = spec.kwargs(points[index])
    model = kw.pop("model")
    omega = kw.pop("omega")
    r = run(model, omega, seed=spec.run.seed + seed_index, **kw)
    g = r.gait
    t = r.trace_t
    inside = t >= r.window[0]
    share = r.mass * 9.81 / 4
    load = r.trace_load[inside].mean(axis=0) / share if inside.any() else np.full(4, math.nan)
    return {
        "gait": GAITS.index(g.gait),
        "phase_gait": GAITS.index(r.phase_gait.gait),
        "fell": r.fell,
        "speed": r.speed,
        "distance": r.distance,
        "cost_of_transport": r.cost_of_transport,
        "froude": r.froude,
        "stride_period": g.stride_period,
        "limb_phase": limb_phase(g.phase_lag),
        "duty_factor": np.asarray(g.duty_factor, dtype=float),
        "phase_lag": np.asarray(g.phase_lag, dtype=float),
        "load": load,
        "mode_rms": np.array([r.mode_rms[m] for m in MODES]),
        "joint_rms": np.array([r.joint_rms[j] for j in TRUNK_JOINTS]),
    }


def _create(out: Path, spec: RobotGridSpec) -> None:
    """The empty store, built aside and renamed into place (a kill leaves none or a whole one)."""
    import zarr

    from ..sweeps.store import new_store_aside

    tmp, root = new_store_aside(out, STORE, spec, {"title": "gaitmodes robot grid"})
    axes = spec.axes()
    dims = (*axes, "seed")
    shape = (*spec.shape, spec.run.seeds)
    for name, (more, dtype, fill) in VARIABLES.items():
        full = shape + tuple(len(EXTRA[d]) for d in more)
        # One chunk per run: a run's write touches its own chunks only.
        chunks = (1,) * len(shape) + tuple(len(EXTRA[d]) for d in more)
        root.create_array(
            name,
            shape=full,
            chunks=chunks,
            dtype=dtype,
            fill_value=fill,
            attributes={"_ARRAY_DIMENSIONS": [*dims, *more], "units": UNITS.get(name, "1")},
        )
    coords: dict[str, np.ndarray] = {k: np.array(v) for k, v in axes.items()}
    coords["seed"] = spec.run.seed + np.arange(spec.run.seeds)
    coords.update({k: np.array(v) for k, v in EXTRA.items()})
    for k, v in coords.items():
        arr = root.create_array(
            k, shape=v.shape, dtype=v.dtype, fill_value=None, attributes={"_ARRAY_DIMENSIONS": [k]}
        )
        arr[:] = v
    zarr.consolidate_metadata(str(tmp))
    os.replace(tmp, out / STORE)


def open_grid(out: str | Path) -> Any:
    """A grid's store as an xarray Dataset, with ``gait`` and ``phase_gait`` as labels."""
    import xarray as xr

    store = Path(out) / STORE
    if not store.is_dir():
        raise refuse("out", str(out), f"a folder that holds a robot grid ({STORE})")
    ds = xr.open_zarr(str(store), consolidated=True, mask_and_scale=False, chunks=None).load()
    for name in ("gait", "phase_gait"):
        codes = ds[name].values
        labels = np.where(codes >= 0, np.array(GAITS, dtype=object)[np.clip(codes, 0, None)], "")
        ds[f"{name}_label"] = (ds[name].dims, labels.astype(str))
    return ds


def _stored_digest(store: Path) -> str:
    import zarr

    try:
        return str(zarr.open_group(str(store), mode="r").attrs["spec_digest"])
    except Exception:
        raise refuse("out", str(store.parent), "a folder with a readable robot grid") from None


def grid(
    spec: RobotGridSpec | str | Path | dict[str, Any],
    out: str | Path = "robot-grid",
    *,
    resume: bool = False,
    processes: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | Callable[[int, int], None] = False,
) -> Any:
    """Run a robot grid into ``out/robot.zarr``; returns it as :func:`open_grid` does.

    ``processes``: local worker processes (0: one per core,
    :func:`~gaitmodes.checks.cores`). ``workers``: a
    local Dask cluster of that many single-threaded workers instead;
    ``scheduler``: a running Dask scheduler's address. ``resume``: go on
    with a grid that was stopped (the store must be of the same spec).
    """
    from ..sweeps.run import SCHEDULER_ADDRESS, Runner, sweep_bar

    spec = load_grid_spec(spec)
    processes = count("processes", processes, low=0, high=max_threads())
    if workers is not None:
        workers = count("workers", workers, low=1, high=max_threads())
    if scheduler is not None and not (
        isinstance(scheduler, str) and SCHEDULER_ADDRESS.fullmatch(scheduler)
    ):
        raise refuse("scheduler", scheduler, "an address such as tcp://host:8786")
    out = Path(out)
    store = out / STORE
    if resume:
        if not store.exists():
            raise refuse(
                "out", str(out), "a folder that holds a robot grid to resume (none is here)"
            )
        have = _stored_digest(store)
        if have != spec.digest():
            raise refuse(
                "out",
                str(out),
                f"a grid of this spec (the store there is of another: digest {have}, "
                f"this spec {spec.digest()}); refusing to mix them",
            )
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise refuse(
            "out", str(out), "a new or empty folder (or --resume to finish the grid there)"
        )
    from .body import mujoco_module

    mujoco_module()  # the extra is there before any work
    import zarr

    runner = Runner(scheduler, workers, 1)
    with runner:  # connected before anything is written
        out.mkdir(parents=True, exist_ok=True)
        if not store.exists():
            _create(out, spec)
        root = zarr.open_group(str(store), mode="r+", zarr_format=2)
        arrays = {name: _arr(root, name) for name in VARIABLES}  # opened once
        done = np.asarray(arrays["done"][...]).reshape(-1)
        n_seeds = spec.run.seeds
        todo = [j for j in range(done.size) if not done[j]]
        tick = sweep_bar(progress, spec.n_runs)
        finished = done.size - len(todo)
        tick(finished)
        spec_json = spec.model_dump_json()
        jobs = [(f"run-{j}", (spec_json, j // n_seeds, j % n_seeds)) for j in todo]

        def record(key: str, res: dict[str, Any]) -> None:
            nonlocal finished
            j = int(key.split("-")[1])
            at = tuple(int(i) for i in np.unravel_index(j, (*spec.shape, n_seeds)))
            for name, v in res.items():
                arrays[name][at] = v
            arrays["done"][at] = 1  # last: a run marked done is stored whole
            finished += 1
            tick(finished)

        n_proc = processes or cores()
        try:
            runner.map(run_point, jobs, record, processes=min(n_proc, max(1, len(jobs))))
        finally:
            tick(None)
    return open_grid(out)


def summary(ds: Any) -> list[dict[str, Any]]:
    """Per grid point: the gaits from the contacts over the seeds (counts), mean speed and CoT."""
    axes = [d for d in ds["gait"].dims if d != "seed"]
    rows = []
    labels = ds["gait_label"]
    for idx in itertools.product(*(range(ds.sizes[a]) for a in axes)):
        sel = dict(zip(axes, idx, strict=True))
        g = labels.isel(sel).values.tolist()
        counts: dict[str, int] = {}
        for x in g:
            counts[x or "(not run)"] = counts.get(x or "(not run)", 0) + 1
        sp = ds["speed"].isel(sel).values
        cot = ds["cost_of_transport"].isel(sel).values
        fin = np.isfinite(cot)
        rows.append(
            {
                **{a: _plain(ds[a].values[i]) for a, i in sel.items()},
                "gaits": counts,
                "speed": float(np.nanmean(sp)) if np.isfinite(sp).any() else None,
                "cost_of_transport": float(np.mean(cot[fin])) if fin.any() else None,
                "fell": int(ds["fell"].isel(sel).values.sum()),
            }
        )
    return rows


def _plain(x: Any) -> Any:
    return x.item() if hasattr(x, "item") else x


def _arr(root: Any, name: str) -> Any:
    """A store's array (typed as Any: zarr's stubs do not take tuples of ints)."""
    return root[name]
