"""A sweep's store: the Zarr layout, chunks with their checksums, progress, and reading back."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..checks import refuse
from ..fields import EXTRA_DIMS, FIELDS, attrs
from ..gait import GAITS, PAIRS
from ..model import LEGS, MODES, ConfigError
from .spec import SweepSpec

__all__ = ["PROGRESS", "STORE", "gait_fractions", "open_sweep", "verify"]

STORE = "sweep.zarr"
"""The store's name inside a sweep's ``--out`` folder."""


PROGRESS = "progress.json"
"""The file beside the store that records the chunks done (a resumed sweep reads it)."""


def new_store_aside(out: Path, name: str, spec: Any, attrs: dict[str, Any]) -> tuple[Path, Any]:
    """An empty Zarr group at ``out/.name.partial`` with the spec and the vocabulary in its attrs.

    The caller fills it, consolidates its metadata and renames it to
    ``out/name`` (``os.replace``), so that a kill at any moment leaves either
    no store or a whole one.
    """
    import shutil

    import zarr

    from .. import __version__

    tmp = out / f".{name}.partial"
    if tmp.exists():
        shutil.rmtree(tmp)
    root = zarr.open_group(str(tmp), mode="w", zarr_format=2)
    root.attrs.update(
        {
            **attrs,
            "spec": spec.model_dump_json(),
            "spec_digest": spec.digest(),
            "gaitmodes_version": __version__,
            "gait_vocabulary": json.dumps(list(GAITS)),
        }
    )
    return tmp, root


def create_store(out: Path, spec: SweepSpec) -> None:
    """Create the empty store: metadata only, built aside and renamed into place.

    Nothing is allocated per run (unwritten chunks read as the fill values),
    and a kill at any moment leaves either no store or a whole one.
    """
    import zarr

    tmp, root = new_store_aside(
        out, STORE, spec, {"title": "gaitmodes sweep", "Conventions": "CF-1.10"}
    )
    axes = spec.axes()
    dims = (*axes, "seed")
    shape = (*spec.shape, spec.run.seeds)
    # One Zarr chunk per work chunk: a chunk's write replaces whole Zarr
    # chunks of its own and touches nothing else.
    blk = {**dict(zip(axes, spec.block(), strict=True)), "seed": spec.run.seeds}
    extra = EXTRA_DIMS
    for name, (more, dtype, fill, _, _) in FIELDS.items():
        full_dims = (*dims, *more)
        full = shape + tuple(extra[d] for d in more)
        chunks = tuple(blk.get(d, extra.get(d, 1)) for d in full_dims)
        root.create_array(
            name,
            shape=full,
            chunks=chunks,
            dtype=dtype,
            fill_value=fill,
            attributes={"_ARRAY_DIMENSIONS": list(full_dims), **attrs(name)},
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
        arr = root.create_array(
            k,
            shape=v.shape,
            dtype=v.dtype,
            fill_value=None,
            attributes={"_ARRAY_DIMENSIONS": [k], "long_name": names.get(k, k), "units": "1"},
        )
        arr[:] = v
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


def write_chunk(store: Path, spec: SweepSpec, a: int, b: int, res: dict[str, np.ndarray]) -> None:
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


def read_progress(out: Path) -> dict[str, Any]:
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


def write_progress(out: Path, progress: dict[str, Any]) -> None:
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
    spec = stored_spec(out)
    prog = read_progress(out)
    damaged = damaged_chunks(out / STORE, spec, prog)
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


def damaged_chunks(store: Path, spec: SweepSpec, prog: dict[str, Any]) -> list[tuple[int, int]]:
    bad = []
    for a, b, digest in prog["done"]:
        res = _read_chunk(store, spec, a, b)
        if res is None or chunk_digest(res) != digest:
            bad.append((a, b))
    return bad


def stored_spec(out: Path) -> SweepSpec:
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


def open_store(store: Path) -> Any:
    # Without dask (its task graph cost 4× the reading itself), and without
    # CF masking, so that codes stay integers (−1: missing).
    import xarray as xr

    return xr.open_zarr(store, chunks=None, mask_and_scale=False)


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
