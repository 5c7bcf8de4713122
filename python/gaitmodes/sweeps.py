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

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import sys
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .checks import count, max_threads, refuse
from .gait import GAITS, PAIRS
from .model import LEGS, MODES, PRESETS, ConfigError, Params
from .simulate import ensemble

__all__ = [
    "SweepSpec",
    "gait_fractions",
    "load_spec",
    "open_sweep",
    "plan",
    "run_chunk",
    "sweep",
    "verify",
]

GRID_KEYS = ("preset", "omega", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B", "sigma")
Record = Callable[[int, int, dict[str, np.ndarray]], None]
"""Stores one finished chunk ``(a, b, results)``."""
STORE = "sweep.zarr"
SCHEDULER_TIMEOUT = 5
"""Seconds to wait for a dask scheduler to answer."""
PROGRESS = "progress.json"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Linspace(_Strict):
    """``{ start, stop, num }``: ``num`` evenly spaced values, both ends included."""

    start: float
    stop: float
    num: int = Field(ge=1, le=100_000)

    def values(self) -> list[float]:
        """The grid values."""
        return [float(x) for x in np.linspace(self.start, self.stop, self.num)]


class RunSpec(_Strict):
    """The ``[run]`` table."""

    seeds: int = Field(ge=1, le=1_000_000, description="random initial conditions per grid point")
    t_end: float = Field(gt=0)
    window: float = Field(gt=0)
    dt: float = Field(0.01, gt=0)
    method: str = "euler"
    seed: int = Field(0, ge=0, lt=2**64, description="seed of the noise and initial phases")
    init: Literal["random"] | float = "random"
    chunk: int | None = Field(None, ge=1, description="most grid points per engine call")

    @field_validator("method")
    @classmethod
    def _method(cls, v: str) -> str:
        from .simulate import METHODS

        if v not in METHODS:
            raise ValueError(f"allowed {', '.join(map(repr, METHODS))}")
        return v


class SweepSpec(_Strict):
    """A validated sweep spec."""

    preset: str = "horse"
    params: dict[str, float] = {}
    grid: dict[str, list[float] | list[str] | Linspace]
    run: RunSpec

    @field_validator("preset")
    @classmethod
    def _preset(cls, v: str) -> str:
        if v not in PRESETS:
            raise ValueError(f"allowed one of {', '.join(sorted(PRESETS))}")
        return v

    @field_validator("params", "grid", mode="before")
    @classmethod
    def _no_booleans(cls, v: Any) -> Any:
        # TOML's true and false would pass as 1.0 and 0.0.
        if isinstance(v, dict):
            for k, x in v.items():
                xs = x if isinstance(x, list) else list(x.values()) if isinstance(x, dict) else [x]
                if any(isinstance(y, bool) for y in xs):
                    raise ValueError(f"{k}: allowed numbers (not true or false)")
        return v

    @field_validator("params")
    @classmethod
    def _params(cls, v: dict[str, float]) -> dict[str, float]:
        # ω too: fixed for the whole sweep when it is not a grid dimension.
        allowed = (set(Params.field_names()) - {"n"}) | {"omega"}
        for k in v:
            if k not in allowed:
                raise ValueError(f"{k}: allowed one of {', '.join(sorted(allowed))}")
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict[str, Any]) -> dict[str, Any]:
        if not v:
            raise ValueError("allowed at least one swept parameter")
        for k, vals in v.items():
            if k not in GRID_KEYS:
                raise ValueError(f"{k}: allowed a key that can be swept: {', '.join(GRID_KEYS)}")
            if isinstance(vals, list) and not vals:
                raise ValueError(f"{k}: allowed a list of at least one value")
            if k == "preset":
                if not isinstance(vals, list) or any(x not in PRESETS for x in vals):
                    raise ValueError(
                        f"preset: allowed a list of preset names ({', '.join(sorted(PRESETS))})"
                    )
            elif isinstance(vals, list) and any(isinstance(x, str) for x in vals):
                raise ValueError(f"{k}: allowed numbers")
        return v

    @model_validator(mode="after")
    def _points(self) -> SweepSpec:
        # Refused here, before a store is written: ω missing, or a value that
        # makes invalid parameters. Params' checks are a range per field (and
        # the grid holds finite numbers only), so the least and greatest value
        # of each axis, with each preset, cover every point of the grid.
        if "omega" not in self.grid and "omega" not in self.params:
            raise ValueError("omega: neither swept in [grid] nor set in [params]")
        for preset in self._axes.get("preset", [self.preset]):
            try:
                self._params_of(preset, {})
            except ConfigError as exc:
                raise ValueError(f"params.{exc}") from None
            for k, vals in self._axes.items():
                if k not in ("preset", "omega"):
                    for v in {min(vals), max(vals)}:
                        try:
                            self._params_of(preset, {k: v})
                        except ConfigError as exc:
                            raise ValueError(f"grid.{exc}") from None
        return self

    def _params_of(self, preset: str, swept: dict[str, float]) -> Params:
        """The Params of ``preset`` with [params] (less ω) and then ``swept`` applied."""
        fixed = {k: v for k, v in self.params.items() if k != "omega"}
        return Params.preset(preset, **{**fixed, **swept})

    @cached_property
    def _axes(self) -> dict[str, list[Any]]:
        # Computed once: point() runs for every grid point, and rebuilding a
        # long axis there made a sweep quadratic in its number of points.
        return {
            k: (
                v.values()
                if isinstance(v, Linspace)
                else [x if k == "preset" else float(x) for x in v]
            )
            for k, v in self.grid.items()
        }

    def axes(self) -> dict[str, list[float]]:
        """Grid values per swept parameter, in spec order."""
        return {k: list(v) for k, v in self._axes.items()}

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (without seeds)."""
        return tuple(len(v) for v in self._axes.values())

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return math.prod(self.shape)

    @property
    def n_runs(self) -> int:
        """Number of runs (grid points × seeds)."""
        return self.n_points * self.run.seeds

    def point(self, flat: int) -> dict[str, Any]:
        """The parameter values of grid point ``flat`` (C order)."""
        idx = np.unravel_index(flat, self.shape)
        return {k: v[i] for (k, v), i in zip(self._axes.items(), idx, strict=True)}

    def params_at(self, flat: int) -> tuple[Params, float]:
        """Model parameters and ω of grid point ``flat``."""
        pt = self.point(flat)
        preset = pt.pop("preset", self.preset)
        # The spec's validator made sure ω is in one or the other.
        omega = pt.pop("omega") if "omega" in pt else self.params["omega"]
        return self._params_of(preset, pt), float(omega)

    def chunk_points(self) -> int:
        """Grid points per engine call."""
        if self.run.chunk:
            return self.run.chunk
        return max(1, 512 // self.run.seeds)

    def block(self) -> tuple[int, ...]:
        """Shape of a work chunk in the grid (also the store's Zarr chunk).

        At most ``chunk_points()`` points: whole rows of the inner axes as
        far as they fit, then a run along the next axis, so that every block
        is one contiguous range of grid points in C order.
        """
        shape, cap = self.shape, self.chunk_points()
        out = [1] * len(shape)
        for ax in reversed(range(len(shape))):
            out[ax] = max(1, min(shape[ax], cap))
            if out[ax] < shape[ax]:
                break
            cap //= shape[ax]
        return tuple(out)

    def chunks(self) -> list[tuple[int, int]]:
        """Work chunks as ranges of grid points: the blocks of ``block()``."""
        shape, blk = self.shape, self.block()
        counts = [-(-n // b) for n, b in zip(shape, blk, strict=True)]
        out = []
        for bi in np.ndindex(*counts):
            lo = [i * b for i, b in zip(bi, blk, strict=True)]
            hi = [min(n, x + b) for n, x, b in zip(shape, lo, blk, strict=True)]
            a = int(np.ravel_multi_index(lo, shape))
            out.append((a, a + math.prod(h - x for h, x in zip(hi, lo, strict=True))))
        return out

    def digest(self) -> str:
        """Hash of everything that determines the results."""
        return hashlib.sha256(self.model_dump_json().encode()).hexdigest()[:16]


def _line_of(text: str, key: str, table: str | None = None) -> int | None:
    inside = table is None
    for n, line in enumerate(text.splitlines(), 1):
        if table is not None and line.strip().startswith("["):
            inside = line.strip() == f"[{table}]"
        if line.strip() == f"[{key}]" or (inside and re.match(rf"\s*{re.escape(key)}\s*=", line)):
            return n
    return None


GRID_ALLOWED = "a list of numbers, a list of preset names, or { start, stop, num }"
_BOUNDS = (
    ("greater than or equal to", ">="),
    ("greater than", ">"),
    ("less than or equal to", "<="),
    ("less than", "<"),
    ("a valid number", "a number"),
    ("a valid integer", "an integer"),
    ("a finite number", "a finite number"),
)


def _allowed_of(err: Any) -> str:
    msg = str(err["msg"]).removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        return "no such key (see docs/sweeps.md)"
    if err["type"] == "missing":
        return "missing (a required key)"
    if msg.startswith("Input should be "):
        msg = msg.removeprefix("Input should be ").split(", unable to")[0]
        for words, op in _BOUNDS:
            msg = msg.replace(words, op)
    return msg


def _spec_error(exc: ValidationError, data: dict[str, Any], text: str, where: str) -> str:
    """One line per key at fault (a union's alternatives folded into one)."""
    from .checks import show

    lines: dict[str, str] = {}
    for err in exc.errors():
        loc = [str(p) for p in err["loc"]]
        named = re.match(r"^Value error, (\w+): (.*)$", str(err["msg"]))
        if loc in (["grid"], ["params"]) and named and named[1] in data.get(loc[0], {}):
            # A table's validator names the key at fault: report it as that key's.
            loc = [loc[0], named[1]]
            err = {**err, "msg": f"Value error, {named[2]}"}
        table = data.get(loc[0], {}) if loc else {}
        value = table.get(loc[1]) if len(loc) >= 2 and isinstance(table, dict) else None
        allowed = _allowed_of(err)
        if loc[:1] == ["grid"] and "Linspace" in loc and isinstance(value, dict):
            # { start, stop, num }: the range's own error, not the union's.
            loc = ["grid", loc[1], *loc[loc.index("Linspace") + 1 :]]
            value = err.get("input")
        elif loc[:1] in (["grid"], ["params"]) and len(loc) >= 2:
            # The key's whole value; a grid's union says what a grid entry may be.
            loc = loc[:2]
            if loc[0] == "grid" and err["type"] != "value_error":
                if isinstance(value, dict):
                    continue  # a { start, stop, num }: its own errors say it
                allowed = GRID_ALLOWED
        else:
            loc = [p for p in loc if not p.startswith(("list[", "Linspace"))]
            value = err.get("input")
        key = ".".join(loc)
        if key in lines:
            continue
        if not key:  # the spec as a whole (a model validator's own line)
            lines[key] = allowed
            continue
        nested = len(loc) > 1
        line = _line_of(text, loc[1] if nested else loc[0], loc[0] if nested else None)
        at = f" ({where}line {line})" if line else (f" ({where.rstrip(', ')})" if where else "")
        shown = "" if err["type"] == "missing" or value is None else f" = {show(value)}"
        plain = allowed.startswith(("allowed", "no such", "neither", "missing"))
        lines[key] = f"{key}{shown}: {allowed if plain else 'allowed ' + allowed}{at}"
    return "; ".join(lines.values())


def load_spec(source: str | Path | dict[str, Any]) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML file, TOML text, or a dict.

    Errors name the key, its value, what is allowed and the key's line in the file.
    """
    text = ""
    where = ""
    if isinstance(source, dict):
        data = source
    else:
        if sys.version_info >= (3, 11):
            import tomllib
        else:  # pragma: no cover - Python 3.10
            import tomli as tomllib
        is_text = isinstance(source, str) and ("\n" in source or "=" in source)
        path = None if is_text else Path(source)
        if path is not None and not path.is_file():
            raise ConfigError(f"SPEC = {source}: allowed a sweep spec file (no such file)")
        try:
            text = path.read_text(encoding="utf-8") if path is not None else str(source)
        except UnicodeDecodeError:
            raise ConfigError(
                f"SPEC = {source}: allowed a TOML text file (this one is not UTF-8 text)"
            ) from None
        where = f"{path.name}, " if path is not None else ""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            name = f"SPEC = {source}" if path is not None else "SPEC (TOML text)"
            raise ConfigError(f"{name}: allowed valid TOML ({exc})") from None
    try:
        return SweepSpec(**data)
    except ValidationError as exc:
        raise ConfigError(_spec_error(exc, data, text, where)) from None


# ---------------------------------------------------------------------------


FIELDS: dict[str, tuple[tuple[str, ...], Any, Any, str, str]] = {
    # name: (extra dimensions, dtype, fill value meaning missing, long_name, units)
    "gait": ((), np.int8, -1, "gait label (code; see flag_meanings)", "1"),
    "status": ((), np.int8, -1, "run status (code; see flag_meanings)", "1"),
    "stride_period": ((), np.float64, np.nan, "mean stride period", "model time"),
    "limb_phase": (
        (),
        np.float64,
        np.nan,
        "limb phase (lag of the fore behind the hind legs)",
        "fraction of stride",
    ),
    "duty_factor": (("leg",), np.float64, np.nan, "duty factor", "fraction of stride"),
    "phase_lag": (("leg",), np.float64, np.nan, "phase lag behind LF", "fraction of stride"),
    "lock": (("leg",), np.float64, np.nan, "phase locking to LF (1: locked)", "1"),
    "mode_amplitude": (("mode",), np.float64, np.nan, "body mode amplitude", "model length"),
    "pair_lag": (
        ("pair",),
        np.float64,
        np.nan,
        "lag of a leg pair's second leg behind its first",
        "fraction of stride",
    ),
    "pair_lock": (("pair",), np.float64, np.nan, "lock of a leg pair's lag (1: locked)", "1"),
}
"""The stored variables. Every fill value means missing: a chunk that was
never written, or was lost, reads back as gait −1 and NaN, never as a gait."""
EXTRA_DIMS = {"leg": len(LEGS), "mode": len(MODES), "pair": len(PAIRS)}
"""Sizes of the dimensions a stored variable may have beyond the grid and seed."""


def run_chunk(spec_json: str, a: int, b: int, threads: int = 0) -> dict[str, np.ndarray]:
    """Integrate and analyse grid points ``a..b`` (all seeds): one engine call.

    A pure function of the spec and the range, so any process may run it.
    """
    spec = SweepSpec.model_validate_json(spec_json)
    seeds = spec.run.seeds
    cases = [spec.params_at(p) for p in range(a, b)]
    params = [c[0] for c in cases for _ in range(seeds)]
    omegas = [c[1] for c in cases for _ in range(seeds)]
    ens = ensemble(
        params,
        omegas,
        n=len(params),
        t_end=spec.run.t_end,
        window=spec.run.window,
        dt=spec.run.dt,
        method=spec.run.method,
        seed=spec.run.seed,
        init=spec.run.init,
        first_id=a * seeds,
        threads=threads,
    )
    shape = (b - a, seeds)
    out = {
        "gait": ens.gait_codes.copy().reshape(shape),
        "status": ens.status.astype(np.int8).reshape(shape),
        "stride_period": ens.stride_period.reshape(shape),
        "limb_phase": ens.limb_phase.reshape(shape),
        "mode_amplitude": ens.mode_amplitude.reshape((*shape, 3)),
    }
    # The engine's per-leg and per-pair measures, as it returned them.
    for name in ("duty_factor", "phase_lag", "lock", "pair_lag", "pair_lock"):
        out[name] = ens.raw[f"gait_{name}"].reshape((*shape, -1))
    # A failed run has no gait; its status says why.
    out["gait"][out["status"] != 0] = -1
    return out


def _flags(codes: dict[int, str]) -> dict[str, Any]:
    """CF flag attributes for integer codes (names with spaces joined by '_')."""
    return {
        "flag_values": list(codes),
        "flag_meanings": " ".join(v.replace(" ", "_") for v in codes.values()),
    }


def _create_store(out: Path, spec: SweepSpec) -> None:
    """Create the empty store: metadata only, built aside and renamed into place.

    Nothing is allocated per run (unwritten chunks read as the fill values),
    and a kill at any moment leaves either no store or a whole one.
    """
    import shutil

    import zarr

    from . import __version__
    from .result import STATUS

    tmp = out / f".{STORE}.partial"
    if tmp.exists():
        shutil.rmtree(tmp)
    root = zarr.open_group(str(tmp), mode="w", zarr_format=2)
    root.attrs.update(
        {
            "title": "gaitmodes sweep",
            "Conventions": "CF-1.10",
            "spec": spec.model_dump_json(),
            "spec_digest": spec.digest(),
            "gaitmodes_version": __version__,
            "gait_vocabulary": json.dumps(list(GAITS)),
        }
    )
    axes = spec.axes()
    dims = (*axes, "seed")
    shape = (*spec.shape, spec.run.seeds)
    # One Zarr chunk per work chunk: a chunk's write replaces whole Zarr
    # chunks of its own and touches nothing else.
    blk = {**dict(zip(axes, spec.block(), strict=True)), "seed": spec.run.seeds}
    extra = EXTRA_DIMS
    flags = {
        "gait": _flags({-1: "not run or failed", **dict(enumerate(GAITS))}),
        "status": _flags({-1: "not run", **STATUS}),
    }
    for name, (more, dtype, fill, long_name, units) in FIELDS.items():
        full_dims = (*dims, *more)
        full = shape + tuple(extra[d] for d in more)
        chunks = tuple(blk.get(d, extra.get(d, 1)) for d in full_dims)
        arr = root.create_array(name, shape=full, chunks=chunks, dtype=dtype, fill_value=fill)
        arr.attrs.update(
            {
                "_ARRAY_DIMENSIONS": list(full_dims),
                "long_name": long_name,
                "units": units,
                **flags.get(name, {}),
            }
        )
    coords = {
        **{k: np.array(v) for k, v in axes.items()},
        "seed": np.arange(spec.run.seeds),
        "leg": np.array(LEGS),
        "mode": np.array(MODES),
        "pair": np.array(PAIRS),
    }
    names = {"seed": "random start", "leg": "leg", "mode": "body mode", "pair": "leg pair"}
    for k, v in coords.items():
        arr = root.create_array(k, shape=v.shape, dtype=v.dtype, fill_value=None)
        arr[:] = v
        arr.attrs.update({"_ARRAY_DIMENSIONS": [k], "long_name": names.get(k, k), "units": "1"})
    zarr.consolidate_metadata(str(tmp))
    os.replace(tmp, out / STORE)


def _block_of(spec: SweepSpec, a: int, b: int) -> tuple[slice, ...]:
    lo = [int(i) for i in np.unravel_index(a, spec.shape)]
    size = [min(k, s - x) for k, s, x in zip(spec.block(), spec.shape, lo, strict=True)]
    if math.prod(size) != b - a:
        raise RuntimeError(f"chunk {a}..{b} has {b - a} points, its block {size}")
    return tuple(slice(x, x + k) for x, k in zip(lo, size, strict=True))


def chunk_digest(res: dict[str, np.ndarray]) -> str:
    """A checksum of one chunk's results (every stored variable, in a fixed order)."""
    h = hashlib.sha256()
    for name, (_, dtype, *_rest) in FIELDS.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(res[name], dtype=dtype).tobytes())
    return h.hexdigest()[:32]


def _write_chunk(store: Path, spec: SweepSpec, a: int, b: int, res: dict[str, np.ndarray]) -> None:
    import zarr

    root = zarr.open_group(str(store), mode="r+", zarr_format=2)
    sel = _block_of(spec, a, b)
    size = [s.stop - s.start for s in sel]
    for name, arr in res.items():
        _array(root, name)[sel] = arr.reshape(*size, *arr.shape[1:])


def _array(root: Any, name: str) -> Any:
    """The Zarr array ``name`` of a group (a damaged store may hold something else)."""
    import zarr

    arr = root[name]
    if not isinstance(arr, zarr.Array):
        raise ValueError(f"{name}: not an array")
    return arr


def _read_chunk(store: Path, spec: SweepSpec, a: int, b: int) -> dict[str, np.ndarray] | None:
    """A stored chunk as run_chunk returns it, or None where it cannot be read."""
    import zarr

    try:
        root = zarr.open_group(str(store), mode="r", zarr_format=2)
        sel = _block_of(spec, a, b)
        out = {}
        for name in FIELDS:
            arr = np.asarray(_array(root, name)[sel])
            out[name] = arr.reshape(b - a, *arr.shape[len(sel) :])
        return out
    except Exception:
        return None


def _read_progress(out: Path) -> dict[str, Any]:
    p = out / PROGRESS
    if not p.exists():
        return {"done": []}
    try:
        prog = json.loads(p.read_text())
        if not (isinstance(prog, dict) and isinstance(prog.get("done"), list)):
            raise ValueError("no list 'done'")
        for entry in prog["done"]:
            a, b, digest = entry
            if not (isinstance(a, int) and isinstance(b, int) and isinstance(digest, str)):
                raise ValueError("bad entry")
        return prog
    except (ValueError, TypeError, UnicodeDecodeError):
        raise ConfigError(
            f"{p} = (damaged): allowed a progress file written by gaitmodes; delete it and "
            "run with --resume again: every stored chunk is then recomputed"
        ) from None


def _write_progress(out: Path, progress: dict[str, Any]) -> None:
    tmp = out / (PROGRESS + ".tmp")
    tmp.write_text(json.dumps(progress))
    os.replace(tmp, out / PROGRESS)


def verify(out: str | Path) -> dict[str, Any]:
    """Check every chunk that ``out/progress.json`` marks done against its checksum.

    Returns ``{"chunks", "done", "ok", "damaged", "missing"}``: ``damaged`` lists
    the chunks ``[a, b]`` whose stored data no longer matches (deleted,
    truncated or altered), ``missing`` the chunks not yet run. A resume
    recomputes both.
    """
    out = Path(out)
    spec = _stored_spec(out)
    prog = _read_progress(out)
    damaged = _damaged(out / STORE, spec, prog)
    done = {(a, b) for a, b, _ in prog["done"]}
    missing = [list(c) for c in spec.chunks() if c not in done]
    return {
        "out": str(out),
        "chunks": len(spec.chunks()),
        "done": len(done),
        "ok": len(done) - len(damaged),
        "damaged": [list(c) for c in damaged],
        "missing": missing,
    }


def _damaged(store: Path, spec: SweepSpec, prog: dict[str, Any]) -> list[tuple[int, int]]:
    bad = []
    for a, b, digest in prog["done"]:
        res = _read_chunk(store, spec, a, b)
        if res is None or chunk_digest(res) != digest:
            bad.append((a, b))
    return bad


def _stored_spec(out: Path) -> SweepSpec:
    """The spec a stored sweep was written with; one clear line if it cannot be read."""
    meta = out / STORE / ".zmetadata"
    if not (out / STORE).is_dir():
        raise refuse("out", str(out), "a folder that holds a gaitmodes sweep (none is stored here)")
    try:
        attrs = json.loads(meta.read_text())["metadata"][".zattrs"]
        return SweepSpec.model_validate_json(attrs["spec"])
    except (OSError, ValueError, KeyError, TypeError, ValidationError):
        raise ConfigError(
            f"{meta} = (damaged): allowed the store's metadata; the chunks cannot be read "
            f"without it: move {out} aside and run the sweep again"
        ) from None


MAX_RUNS = 10**7
"""Sweeps of more runs than this need ``yes=True`` (``--yes``)."""
MAX_STORE_BYTES = 10 * 10**9
"""Sweeps whose store would exceed this need ``yes=True`` (``--yes``)."""
_STEPS_PER_SECOND = 4.0e7
"""Trajectory-steps per second per core, for the up-front time estimate: the
slow phase of a noisy ensemble in benches/RESULTS.md (0.85·10⁸ on 2 cores),
less the gait analysis. A sweep of examples/basin_omega.toml measured 6·10⁷."""


def plan(spec: SweepSpec, threads: int = 0) -> dict[str, Any]:
    """What a sweep will cost: runs, store size and an estimated time, before it starts."""
    per_run = sum(
        np.dtype(dtype).itemsize * math.prod(EXTRA_DIMS[d] for d in more)
        for more, dtype, *_ in FIELDS.values()
    )
    steps = spec.n_runs * round(spec.run.t_end / spec.run.dt)
    cores = threads or os.cpu_count() or 1
    return {
        "n_runs": spec.n_runs,
        "n_chunks": math.prod(-(-n // b) for n, b in zip(spec.shape, spec.block(), strict=True)),
        "store_bytes": per_run * spec.n_runs,
        "estimated_s": steps / (_STEPS_PER_SECOND * cores),
    }


def _check_plan(cost: dict[str, Any], yes: bool) -> None:
    if yes:
        return
    if cost["n_runs"] > MAX_RUNS:
        raise refuse(
            "grid",
            f"{cost['n_runs']:.3g} runs",
            f"at most {MAX_RUNS:.0e} runs without --yes (about "
            f"{cost['store_bytes'] / 1e9:.3g} GB and {cost['estimated_s'] / 3600:.3g} h)",
        )
    if cost["store_bytes"] > MAX_STORE_BYTES:
        raise refuse(
            "grid",
            f"{cost['store_bytes'] / 1e9:.3g} GB",
            f"a store of at most {MAX_STORE_BYTES / 1e9:g} GB without --yes",
        )


def sweep(
    spec: SweepSpec | str | Path | dict[str, Any],
    out: str | Path = "sweep",
    *,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    threads: int = 0,
    progress: bool | Callable[[int, int], None] = False,
    format: Literal["zarr", "netcdf"] = "zarr",
    yes: bool = False,
) -> Any:
    """Run a sweep into ``out/sweep.zarr`` and return it as an xarray Dataset.

    Parameters
    ----------
    spec : SweepSpec, path, TOML text or dict
        What to run.
    out : path
        Output folder: ``sweep.zarr`` and ``progress.json``. A new sweep needs
        a new or empty folder.
    resume : bool
        Finish a sweep that was stopped: every chunk recorded as done is
        checked against its checksum, and what is missing or damaged is
        recomputed. A store written by a different spec is refused.
    scheduler : str, optional
        Address of a running dask.distributed scheduler (``tcp://host:8786``).
    workers : int, optional
        Start a local dask.distributed cluster of this many worker processes.
    threads : int
        Engine threads per chunk (0: all cores; under Dask, 1 per worker thread).
    progress : bool or callable
        A progress bar, or ``progress(runs_done, runs_total)`` after each chunk.
    format : {"zarr", "netcdf"}
        ``"netcdf"`` also writes the finished dataset to ``out/sweep.nc``
        (the Zarr store stays, as the resumable working copy).
    yes : bool
        Run a sweep of more than :data:`MAX_RUNS` runs or a store over
        :data:`MAX_STORE_BYTES` (refused otherwise, before anything is written).

    Returns
    -------
    xarray.Dataset
        Dimensions: one per swept parameter, ``seed``, ``leg``, ``mode``.
    """
    if format not in ("zarr", "netcdf"):
        raise refuse("format", format, "'zarr', 'netcdf'")
    threads = count("threads", threads, low=0, high=max_threads())
    if workers is not None:
        workers = count("workers", workers, low=1, high=max_threads())
    if scheduler is not None and not (
        isinstance(scheduler, str) and re.fullmatch(r"(tcp|tls|inproc|ws|wss)://\S+", scheduler)
    ):
        raise refuse("scheduler", scheduler, "an address such as tcp://host:8786")
    spec = spec if isinstance(spec, SweepSpec) else load_spec(spec)
    _check_plan(plan(spec, threads), yes)
    out = Path(out)
    store = out / STORE
    if resume:
        if not (store.exists() or (out / f".{STORE}.partial").exists()):
            raise refuse("out", str(out), "a folder that holds a sweep to resume (none is here)")
        if store.exists():
            have = _stored_spec(out).digest()
            if have != spec.digest():
                raise refuse(
                    "out",
                    str(out),
                    f"a sweep of this spec (the store there is of a different spec: digest "
                    f"{have}, this spec {spec.digest()}); refusing to mix them",
                )
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise refuse(
            "out", str(out), "a new or empty folder (or --resume to finish the sweep there)"
        )
    with _runner(scheduler, workers, threads) as run:  # connected before anything is written
        out.mkdir(parents=True, exist_ok=True)
        if not store.exists():
            _create_store(out, spec)
            if (out / PROGRESS).exists():
                (out / PROGRESS).unlink()  # from a store that never was whole
        prog = _read_progress(out)
        damaged = set(_damaged(store, spec, prog)) if prog["done"] else set()
        prog = {"digest": spec.digest(), **prog}
        prog["done"] = [e for e in prog["done"] if (e[0], e[1]) not in damaged]
        done = {(a, b) for a, b, _ in prog["done"]}
        todo = [c for c in spec.chunks() if c not in done]
        total = spec.n_runs
        finished = sum((b - a) * spec.run.seeds for a, b in done)
        tick = _bar(progress, total)
        tick(finished)

        def record(a: int, b: int, res: dict[str, np.ndarray]) -> None:
            nonlocal finished
            _write_chunk(store, spec, a, b, res)
            prog["done"].append([a, b, chunk_digest(res)])
            _write_progress(out, prog)  # after the data: a chunk marked done is stored
            finished += (b - a) * spec.run.seeds
            tick(finished)

        try:
            run(spec, todo, record)
        finally:
            tick(None)
    ds = _open(store).load()
    if format == "netcdf":
        ds.to_netcdf(out / "sweep.nc", engine="scipy")
    return ds


def _open(store: Path) -> Any:
    # Without dask (its task graph cost 4× the reading itself), and without
    # CF masking, so that codes stay integers (−1: missing).
    import xarray as xr

    return xr.open_zarr(store, chunks=None, mask_and_scale=False)


class _runner:
    """Runs chunks locally or on Dask; the connection is made on entry."""

    def __init__(self, scheduler: str | None, workers: int | None, threads: int) -> None:
        self.scheduler, self.workers, self.threads = scheduler, workers, threads
        self.client: Any = None
        self.cluster: Any = None

    def __enter__(self) -> Callable[..., None]:
        if not (self.scheduler or self.workers):
            return self._local
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise refuse(
                    "scheduler",
                    self.scheduler,
                    f"the address of a running dask scheduler (none answered within "
                    f"{SCHEDULER_TIMEOUT} s: {type(exc).__name__})",
                ) from None
        else:
            import logging

            self.cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                silence_logs=logging.ERROR,  # a Ctrl-C's cancelled tasks are expected
            )
            self.client = Client(self.cluster)
        return self._dask

    def __exit__(self, kind: Any, *exc: Any) -> None:
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            # Stopping the cluster mid-task: its cancelled tasks are expected.
            import logging

            logging.getLogger("distributed").setLevel(logging.ERROR)
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def _local(self, spec: SweepSpec, todo: list[tuple[int, int]], record: Record) -> None:
        spec_json = spec.model_dump_json()
        for a, b in todo:
            record(a, b, run_chunk(spec_json, a, b, self.threads))

    def _dask(self, spec: SweepSpec, todo: list[tuple[int, int]], record: Record) -> None:
        from distributed import as_completed

        spec_json = spec.model_dump_json()
        futures = {
            self.client.submit(run_chunk, spec_json, a, b, 1, pure=False, key=f"chunk-{a}-{b}"): (
                a,
                b,
            )
            for a, b in todo
        }
        # On Ctrl-C, leaving the context closes the client and the cluster,
        # which stops the tasks in flight; their chunks are never recorded.
        for fut in as_completed(futures):
            a, b = futures[fut]
            record(a, b, fut.result())


def _bar(progress: Any, total: int) -> Callable[[int | None], None]:
    if callable(progress):
        return lambda done: None if done is None else progress(done, total)
    if not progress:
        return lambda done: None
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task: Any) -> Text:
            return Text(f"{task.speed:,.0f} runs/s" if task.speed else "")

    from rich.console import Console

    bar = Progress(
        TextColumn("runs"),
        BarColumn(),
        MofNCompleteColumn(),
        Rate(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),  # stdout carries the results (--json)
    )
    task = bar.add_task("sweep", total=total)
    bar.start()

    def tick(done: int | None) -> None:
        if done is None:
            bar.stop()
        else:
            bar.update(task, completed=done)

    return tick


def open_sweep(out: str | Path) -> Any:
    """Open a stored sweep (``out`` or ``out/sweep.zarr``) as an xarray Dataset."""
    import xarray as xr

    p = Path(out)
    if (p / STORE).exists():
        p = p / STORE
    return xr.open_zarr(p, mask_and_scale=False)


def gait_fractions(ds: Any) -> Any:
    """Fraction of runs in each gait per grid point: a DataArray with a ``gait`` dimension."""
    import xarray as xr

    codes = ds["gait"]
    ok = codes >= 0
    n = ok.sum("seed")
    frac = xr.concat([((codes == c) & ok).sum("seed") / n for c in range(len(GAITS))], dim="gait")
    return frac.rename("fraction").assign_coords(gait=list(GAITS))
