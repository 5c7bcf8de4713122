"""Where a run ended, to continue from: :class:`RunState`.

``gm.simulate(..., state=sim.state)`` (or ``gm.ensemble(..., state=ens.state)``)
goes on from the step a run ended at. The state holds everything the engine's
loop depends on: the phases wrapped to [0, 2π) with their whole cycles, the
body modes and their velocities, each leg's highest half-cycle and stance,
and the analysis window's events and sums so far. A run split in two so
gives, in every output, the bits of one run over both spans.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _engine
from .checks import refuse

if TYPE_CHECKING:
    from .model import Params

__all__ = ["CARRY_FIELDS", "RunState"]

CARRY_FIELDS: dict[str, slice] = {}
"""The columns of each field of a packed carried-state row (from the engine)."""
_at = 0
for _name, _width in _engine.CARRY_FIELDS:
    CARRY_FIELDS[_name] = slice(_at, _at + _width)
    _at += _width
CARRY_COLS = _at
"""Length of a packed row."""
FORMAT = "gaitmodes-run-state-1"
"""The tag of a saved state (:meth:`RunState.save`)."""


@dataclass(frozen=True, eq=False)
class RunState:
    """The state each trajectory of a run ended in, with the run's clock and settings.

    Take it from a result (:attr:`Simulation.state <gaitmodes.result.Simulation.state>`,
    :attr:`Ensemble.state <gaitmodes.result.Ensemble.state>`) and pass it back as
    ``state=``; index it (``state[j]``) for one trajectory's.
    """

    step: int
    """The step the run ended at (a continued run starts here)."""
    dt: float
    """The run's time step."""
    origin: tuple[int, float]
    """The run's clock: step ``n`` is at ``origin[1] + (n - origin[0]) * dt``."""
    method: str
    """The run's integration method."""
    seed: int
    """The run's noise seed (the default seed of a continued run)."""
    ids: np.ndarray
    """Trajectory ids (they key the noise), shape (n,)."""
    capacity: int
    """Events kept per leg and kind in the window's rings."""
    carry: np.ndarray
    """Packed rows (n, C), fields as :data:`CARRY_FIELDS` lays them out."""
    touchdown: np.ndarray
    """The window's touchdown rings (n, 4, capacity), oldest first, NaN-padded."""
    liftoff: np.ndarray
    """The window's lift-off rings, as ``touchdown``."""
    model: Params | None = None
    """The model every trajectory ran (None: mixed, or a state saved before it was recorded).

    A run continued with another model says so (a warning; the CLI's
    ``--from-state`` continues the state's model unless told otherwise).
    """

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, j: Any) -> RunState:
        if isinstance(j, (int, np.integer)) and not isinstance(j, bool):
            n = len(self)
            if not -n <= j < n:
                raise IndexError(f"trajectory {j}: the state holds {n} (0 to {n - 1})")
            j = int(j) % n
            sl: Any = slice(j, j + 1)
        else:
            sl = j
        return RunState(
            step=self.step,
            dt=self.dt,
            origin=self.origin,
            method=self.method,
            seed=self.seed,
            ids=self.ids[sl],
            capacity=self.capacity,
            carry=self.carry[sl],
            touchdown=self.touchdown[sl],
            liftoff=self.liftoff[sl],
            model=self.model,
        )

    def field(self, name: str) -> np.ndarray:
        """One field of every row (``"y"``, ``"cycles"``, ``"in_stance"``, …), shape (n, width)."""
        return self.carry[:, CARRY_FIELDS[name]]

    @property
    def time(self) -> float:
        """The time of :attr:`step` (by the run's clock, the engine's arithmetic)."""
        return self.origin[1] + float(self.step - self.origin[0]) * self.dt

    @property
    def y(self) -> np.ndarray:
        """The state (n, 10), phases unwrapped (``theta + 2π·cycles``)."""
        y = self.field("y").copy()
        y[:, :4] += self.field("cycles") * (2 * np.pi)
        return y

    @property
    def theta(self) -> np.ndarray:
        """The phases wrapped to [0, 2π), (n, 4), as the engine holds them."""
        return self.field("y")[:, :4]

    @property
    def mu(self) -> np.ndarray:
        """The body modes (n, 3)."""
        return self.field("y")[:, 4:7]

    @property
    def dmu(self) -> np.ndarray:
        """The body-mode velocities (n, 3)."""
        return self.field("y")[:, 7:10]

    @property
    def in_stance(self) -> np.ndarray:
        """Whether each leg is in stance (n, 4), as the window's event state says."""
        return self.field("in_stance") == 1.0

    @property
    def window_start_step(self) -> int | None:
        """First step of the analysis window the carried events belong to (None: none)."""
        w = float(self.carry[0, CARRY_FIELDS["window_start"]][0]) if len(self) else -1.0
        return None if w < 0 else int(w)

    @property
    def failed(self) -> np.ndarray:
        """Mask of trajectories that had gone non-finite."""
        return self.field("failed")[:, 0] == 1.0

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the state to ``path`` exactly (a NumPy ``.npz``: plain arrays, no pickles).

        Written aside and renamed, so that a fault leaves no partial file; a
        path that is not a regular file (``/dev/full``), or in a folder that
        cannot be written, is refused first (:func:`gaitmodes.files.check_target`).
        """
        from .files import atomic, check_target

        target = check_target("path", path)
        model = "" if self.model is None else self.model.model_dump_json()
        with atomic(target) as tmp, open(tmp, "wb") as f:
            np.savez(
                f,
                format=np.array(FORMAT),
                fields=np.array([f"{k}:{v.stop - v.start}" for k, v in CARRY_FIELDS.items()]),
                step=np.array(self.step, dtype=np.int64),
                dt=np.array(self.dt),
                origin_step=np.array(self.origin[0], dtype=np.int64),
                origin_time=np.array(self.origin[1]),
                method=np.array(self.method),
                seed=np.array(self.seed, dtype=np.uint64),
                ids=np.asarray(self.ids, dtype=np.uint64),
                capacity=np.array(self.capacity, dtype=np.int64),
                carry=self.carry,
                touchdown=self.touchdown,
                liftoff=self.liftoff,
                model=np.array(model),
            )
            f.flush()
            os.fsync(f.fileno())

    def check(self) -> None:
        """Raise ``ValueError`` naming what is inconsistent (a file edited by hand, damaged).

        The rows: phases in [0, 2π) with whole cycles, flags of 0 or 1,
        finite values where the run had not failed. The rings: no infinity,
        the events kept first (then NaN), in time order, inside the window
        that holds them and not after the state's time.
        """
        c = self.carry
        ok = ~self.failed
        y = self.field("y")
        if not np.isfinite(y[ok]).all():
            raise ValueError("a trajectory that had not failed holds a non-finite state")
        th = y[ok, :4]
        if ((th < 0) | (th >= 2 * np.pi)).any():
            raise ValueError("a phase outside [0, 2π)")
        cyc = self.field("cycles")
        if not (np.isfinite(cyc).all() and (cyc == np.round(cyc)).all()):
            raise ValueError("cycles that are not whole numbers")
        for name in ("failed", "in_stance"):
            v = self.field(name)
            if not np.isin(v, (0.0, 1.0)).all():
                raise ValueError(f"{name} flags other than 0 and 1")
        counts = c[:, CARRY_FIELDS["n_touchdown"].start : CARRY_FIELDS["n_liftoff"].stop]
        if not (np.isfinite(counts).all() and (counts >= 0).all()):
            raise ValueError("negative or non-finite event counts")
        if self.touchdown.shape[2] != self.capacity:
            raise ValueError(f"rings of {self.touchdown.shape[2]} events, capacity {self.capacity}")
        w = self.window_start_step
        t0 = -np.inf if w is None else self.origin[1] + float(w - self.origin[0]) * self.dt
        slack = self.dt * (1 + 1e-9) + 1e-9 * abs(self.time)
        for name, ring in (("touchdown", self.touchdown), ("liftoff", self.liftoff)):
            if np.isinf(ring).any():
                raise ValueError(f"an infinite {name} time")
            kept = np.isfinite(ring)
            if (kept[..., 1:] & ~kept[..., :-1]).any():
                raise ValueError(f"a {name} ring with an event after its padding")
            if (np.diff(ring, axis=-1) < 0).any():
                raise ValueError(f"{name} times out of order")
            times = ring[kept]
            if times.size and (times.min() < t0 - slack or times.max() > self.time + slack):
                raise ValueError(f"a {name} time outside the window [{t0:g}, {self.time:g}]")

    @classmethod
    def load(cls, path: str | os.PathLike[str], name: str = "state") -> RunState:
        """Read a state :meth:`save` wrote; anything else is refused as ``name``."""
        what = f"a state file gaitmodes saved ({FORMAT})"
        try:
            # Opened here, so that a file np.load refuses is closed too.
            with open(path, "rb") as f, np.load(f, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise refuse(name, str(path), "an existing file") from None
        except (
            OSError,
            ValueError,
            EOFError,
            zipfile.BadZipFile,
            KeyError,
            TypeError,
            AttributeError,
        ):
            raise refuse(name, str(path), what) from None
        expect = [f"{k}:{v.stop - v.start}" for k, v in CARRY_FIELDS.items()]
        try:
            if str(d["format"]) != FORMAT or d["fields"].tolist() != expect:
                raise ValueError("format")
            ids = d["ids"]
            if ids.ndim != 1 or ids.dtype.kind not in "ui" or (ids.size and ids.min() < 0):
                raise ValueError("its trajectory ids are not a list of whole numbers")
            if ids.size and ids.max() >= 2**32:
                raise ValueError("a trajectory id past 2**32")
            n = len(ids)
            carry = np.asarray(d["carry"], dtype=np.float64)
            td = np.asarray(d["touchdown"], dtype=np.float64)
            lo = np.asarray(d["liftoff"], dtype=np.float64)
            if carry.shape != (n, CARRY_COLS) or td.ndim != 3 or td.shape[:2] != (n, 4):
                raise ValueError("shape")
            if lo.shape != td.shape or int(d["capacity"]) < 0:
                raise ValueError("shape")
            dt = float(d["dt"])
            origin_time = float(d["origin_time"])
            if not (np.isfinite(dt) and dt > 0 and np.isfinite(origin_time)):
                raise ValueError("clock")
            step, origin_step = int(d["step"]), int(d["origin_step"])
            if not 0 <= origin_step <= step:
                raise ValueError("clock")
            method = str(d["method"])
            if method not in _engine.METHODS:
                raise ValueError("method")
            model = _model_of(str(d["model"])) if "model" in d else None
            state = cls(
                step=step,
                dt=dt,
                origin=(origin_step, origin_time),
                method=method,
                seed=int(d["seed"]),
                ids=np.asarray(d["ids"], dtype=np.uint64),
                capacity=int(d["capacity"]),
                carry=carry,
                touchdown=td,
                liftoff=lo,
                model=model,
            )
            state.check()
        except (KeyError, ValueError, TypeError, OverflowError) as exc:
            why = f" ({exc})" if isinstance(exc, ValueError) and str(exc)[:1].islower() else ""
            raise refuse(name, str(path), what + why) from None
        return state


def _model_of(text: str) -> Params | None:
    """The model a state file recorded (empty: none)."""
    from pydantic import ValidationError

    from .model import Params

    if not text:
        return None
    try:
        return Params.model_validate(json.loads(text))
    except (ValidationError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError("its model is not a valid one") from exc
