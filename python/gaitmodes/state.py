"""Where a run ended, to continue from: :class:`RunState`.

``gm.simulate(..., state=sim.state)`` (or ``gm.ensemble(..., state=ens.state)``)
goes on from the step a run ended at. The state holds everything the engine's
loop depends on: the phases wrapped to [0, 2π) with their whole cycles, the
body modes and their velocities, each leg's highest half-cycle and stance,
and the analysis window's events and sums so far. A run split in two so
gives, in every output, the bits of one run over both spans.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _engine
from .checks import refuse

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

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, j: Any) -> RunState:
        sl = slice(j, j + 1 if j != -1 else None) if isinstance(j, (int, np.integer)) else j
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
        """Write the state to ``path`` (a NumPy ``.npz``: plain arrays, no pickles)."""
        np.savez(
            path,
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
        )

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
            n = len(d["ids"])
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
            return cls(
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
            )
        except (KeyError, ValueError, TypeError, OverflowError):
            raise refuse(name, str(path), what) from None
