"""A sweep's spec: the grid, the run settings, and its loading from TOML with one error per key."""

from __future__ import annotations

import hashlib
import math
import re
import sys
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..model import PRESETS, ConfigError, Params

__all__ = ["GRID_KEYS", "GridSpecBase", "Linspace", "RunSettings", "SweepSpec", "load_spec"]

GRID_KEYS = ("preset", "omega", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B", "sigma")
"""What a sweep's ``[grid]`` may vary, in the order its dimensions take."""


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


class RunSettings(_Strict):
    """The ``[run]`` table: the settings of every run of the sweep.

    (Called ``RunSpec`` before, the name of the engine's checked run plan
    :class:`gaitmodes.simulation.RunSpec` too; as the robot grid's
    ``RobotRunSettings``.)
    """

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
        from ..simulation import METHODS

        if v not in METHODS:
            raise ValueError(f"allowed {', '.join(map(repr, METHODS))}")
        return v


class GridSpecBase(_Strict):
    """What a sweep spec and a robot grid spec share: the preset, fixed parameters, the grid."""

    preset: str = "horse"
    params: dict[str, float] = {}
    grid: dict[str, list[float] | list[str] | Linspace]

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


class SweepSpec(GridSpecBase):
    """A validated sweep spec."""

    run: RunSettings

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
        self._check_runs()
        return self

    def _check_runs(self) -> None:
        """Refuse the [run] table as the engine would, at every point, before a store exists.

        The run's settings (window within t_end, whole steps, the method and
        noise) with the step's stability limit of every mode at every pair
        of its damping and stiffness the grid holds, and ω·dt at the
        largest ω: what ``ensemble`` would refuse at the first chunk.
        """
        from ..schedule import Schedule
        from ..simulation import run_spec

        r = self.run
        axes = self._axes
        omegas = axes["omega"] if "omega" in axes else [self.params["omega"]]
        models = []
        for preset in axes.get("preset", [self.preset]):
            base = self._params_of(preset, {})
            for mode in "PTB":
                g, k = f"gamma_{mode}", f"k_{mode}"
                for gv in axes.get(g, [getattr(base, g)]):
                    for kv in axes.get(k, [getattr(base, k)]):
                        models.append(self._params_of(preset, {g: gv, k: kv}))
            models.append(self._params_of(preset, {"sigma": max(axes.get("sigma", [base.sigma]))}))
        try:
            run_spec(
                method=r.method,
                dt=r.dt,
                t_end=r.t_end,
                window=r.window,
                record="none",
                record_every=1,
                capacity=None,
                seed=r.seed,
                params=models,
                schedules=[
                    Schedule([(0.0, float(min(omegas)))]),
                    Schedule([(0.0, float(max(omegas)))]),
                ],
            )
        except ConfigError as exc:
            raise ValueError(f"run.{exc}") from None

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
    from ..checks import show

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


def __getattr__(name: str) -> Any:
    if name == "RunSpec":
        from ..errors import warn_deprecated

        warn_deprecated("gaitmodes.sweeps.RunSpec", "gaitmodes.sweeps.RunSettings")
        return RunSettings
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
