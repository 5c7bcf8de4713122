"""Result objects: an :class:`Ensemble` of runs and a single :class:`Simulation`."""

from __future__ import annotations

import json
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _engine
from .errors import IntegrationError
from .fields import FIELDS
from .fields import attrs as field_attrs
from .gait import (
    GAITS,
    PAIRS,
    GaitSummary,
    analyse_events,
    classify_batch,
    events_from_phases,
    limb_phases,
    mean_stride_period,
    summarise,
)
from .jsonable import json_ready
from .model import LEGS, MODES, Params
from .outcome import Outcome, worst
from .state import RunState

if TYPE_CHECKING:
    import xarray as xr

    from .schedule import Schedule
    from .simulation import RunSpec

__all__ = ["LABELS", "STATUS", "Ensemble", "IntegrationError", "Simulation", "Tally"]

STATUS: dict[int, str] = dict(_engine.STATUS)
"""Engine status codes."""


def _version() -> str:
    from . import __version__

    return __version__


class Ensemble(Outcome):
    """Results of a batch: per-trajectory status, events, gait summaries, states.

    Index it (``ens[j]``) for one :class:`Simulation`.
    """

    def _repr_html_(self) -> str:
        """How it shows itself in Jupyter (:mod:`gaitmodes.notebook`)."""
        from .notebook import ensemble_html

        return ensemble_html(self)

    def __init__(
        self,
        *,
        raw: dict[str, np.ndarray],
        params: list[Params],
        schedules: list[Schedule],
        spec: RunSpec,
        ids: np.ndarray,
        init: np.ndarray,
        threads: int = 0,
        requested: int | None = None,
    ) -> None:
        self.raw = raw
        self.requested = len(ids) if requested is None else requested
        """How many trajectories the call asked for (more than ``len`` if it was interrupted)."""
        self.threads = threads
        """Engine threads of the run, also used for its gait measures (0: all cores)."""
        self.params = params
        self.schedules = schedules
        self.spec = spec
        self.ids = ids
        self.init = init

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, j: int) -> Simulation:
        if not -len(self) <= j < len(self):
            raise IndexError(f"trajectory {j} out of range for {len(self)} trajectories")
        return Simulation(self, j % len(self))

    def params_of(self, j: int) -> Params:
        """Parameters of trajectory ``j``."""
        return self.params[0 if len(self.params) == 1 else j]

    def schedule_of(self, j: int) -> Schedule:
        """ω schedule of trajectory ``j``."""
        return self.schedules[0 if len(self.schedules) == 1 else j]

    @property
    def status_codes(self) -> np.ndarray:
        """The engine's status code per trajectory (names in :data:`STATUS`)."""
        return self.raw["status"]

    @property
    def statuses(self) -> np.ndarray:
        """Each trajectory's outcome, a name from :data:`gaitmodes.outcome.STATUSES`."""
        return np.array([STATUS[int(c)] for c in self.status_codes], dtype=object)

    @property
    def status(self) -> str:
        """The batch's outcome: ``ok``, or the worst of its trajectories' (``non-finite``)."""
        if len(self) < self.requested:
            return "interrupted"
        return worst(STATUS[int(c)] for c in np.unique(self.status_codes))

    @property
    def message(self) -> str:
        """One line: how many trajectories failed, and the first of them."""
        bad = np.flatnonzero(self.failed)
        if len(self) < self.requested:
            return f"interrupted after {len(self)} of {self.requested} trajectories"
        if not len(bad):
            return f"{len(self)} trajectories integrated to t = {self.spec.t_end:g}"
        j = int(bad[0])
        t = float(self.raw["fail_time"][j])
        return (
            f"trajectory {int(self.ids[j])} went non-finite at t = {t:g} "
            f"(step {round(t / self.spec.dt)}) with method {self.spec.method!r}, "
            f"dt = {self.spec.dt}; {len(bad)} of {len(self)} failed"
        )

    @property
    def failed(self) -> np.ndarray:
        """Mask of trajectories that went non-finite."""
        return self.status_codes != 0

    @property
    def mode_amplitude(self) -> np.ndarray:
        """Half the peak-to-peak range of each body mode over the window, (n, 3)."""
        return (self.raw["mode_max"] - self.raw["mode_min"]) / 2

    def raise_on_failure(self) -> None:
        """Raise :class:`IntegrationError` naming the first failed trajectory."""
        if self.failed.any():
            raise IntegrationError(f"{self.message}. Reduce dt or check the parameters.")

    def events(self, j: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Touchdown and lift-off times of trajectory ``j`` in the window, per leg."""
        td = self.raw["touchdown"][j]
        lo = self.raw["liftoff"][j]
        return [r[np.isfinite(r)] for r in td], [r[np.isfinite(r)] for r in lo]

    @cached_property
    def state(self) -> RunState:
        """Where each trajectory ended: pass it as ``state=`` to continue the run."""
        return RunState(
            step=self.spec.n_steps,
            dt=self.spec.dt,
            origin=self.spec.origin,
            method=self.spec.method,
            seed=self.spec.seed,
            ids=self.ids,
            capacity=self.spec.capacity,
            carry=self.raw["carry"],
            touchdown=self.raw["touchdown"],
            liftoff=self.raw["liftoff"],
            model=self.params[0] if all(p == self.params[0] for p in self.params) else None,
        )

    def analysis_windows(self, idx: Any = slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`analysis_window` of trajectories ``idx`` (all), as arrays ``t0``, ``t1``.

        Computed by the engine when the run ended (``engine::analysis_windows``
        in Rust): the statistics window, ended at a failed run's failure time,
        and started no earlier than the oldest event kept of any ring that
        overflowed.
        """
        return self.raw["window_t0"][idx], self.raw["window_t1"][idx]

    def analysis_window(self, j: int) -> tuple[float, float]:
        """The window analysed for ``j``: shortened if old events fell out of the buffer."""
        t0, t1 = self.analysis_windows(j)
        return (float(t0), float(t1))

    @cached_property
    def gaits(self) -> list[GaitSummary]:
        """Gait summary of every trajectory, from the engine's online events.

        One object each: for labels and counts use :attr:`labels`.

        The windows are measured in the engine (Rust, all cores), with the
        definitions of :func:`gaitmodes.gait.analyse_events`, which the tests
        compare it with.
        """
        return [self.gait_of(j) for j in range(len(self))]

    def gait_of(self, j: int) -> GaitSummary:
        """The :class:`~gaitmodes.gait.GaitSummary` of trajectory ``j`` alone.

        Built from the engine's measures of its window; an ensemble's labels,
        tallies and stored sweeps are classified on the arrays instead
        (:attr:`gait_codes`), without these per-trajectory objects.
        """
        t0, t1 = self.analysis_windows(j)
        m = {k: self.measure(k)[j] for k in ("stride_period", "duty_factor", "phase_lag", "lock")}
        return summarise(
            m["stride_period"],
            m["duty_factor"],
            m["phase_lag"],
            m["lock"],
            self.measure("n_touchdowns")[j].tolist(),
            (float(t0), float(t1)),
            self.measure("pair_lag")[j],
            self.measure("pair_lock")[j],
        )

    def measure(self, name: str) -> np.ndarray:
        """One of the engine's gait measures of every window, by name.

        ``"duty_factor"``, ``"phase_lag"``, ``"lock"``, ``"stride_period"``
        (per leg, (n, 4)), ``"pair_lag"``, ``"pair_lock"`` (per pair),
        ``"n_touchdowns"``.
        """
        return self.raw[f"gait_{name}"]

    @cached_property
    def gait_codes(self) -> np.ndarray:
        """The gait of every trajectory, (n,) int8 codes into :data:`~gaitmodes.gait.GAITS`.

        Classified on the measure arrays at once (a failed run gets its
        window's code; :attr:`labels` says ``failed``).
        """
        codes, _ = classify_batch(
            self.measure("phase_lag"),
            lock=self.measure("lock"),
            stride_periods=self.measure("stride_period"),
            pair_lock=self.measure("pair_lock"),
        )
        return codes

    @property
    def stride_period(self) -> np.ndarray:
        """Each window's stride period (n,): the mean over the legs that move."""
        return mean_stride_period(self.measure("stride_period"))

    @property
    def limb_phase(self) -> np.ndarray:
        """Each window's limb phase (n,) (:func:`~gaitmodes.gait.limb_phase`)."""
        return limb_phases(self.measure("phase_lag"))

    def run_fields(self) -> dict[str, np.ndarray]:
        """Each run's measures as :data:`gaitmodes.fields.FIELDS` names them, (n, ...).

        The one table that a sweep's chunk stores and :meth:`to_xarray`
        holds: gait code (−1 for a failed run, whose status says why),
        status, stride period, limb phase, mode amplitude, and the engine's
        per-leg and per-pair measures as it returned them.
        """
        gait = self.gait_codes.copy()
        gait[self.failed] = -1
        out = {
            "gait": gait,
            "status": self.status_codes.astype(np.int8),
            "stride_period": self.stride_period,
            "limb_phase": self.limb_phase,
            "mode_amplitude": self.mode_amplitude,
        }
        for name in ("duty_factor", "phase_lag", "lock", "pair_lag", "pair_lock"):
            out[name] = self.measure(name)
        return out

    @property
    def label_codes(self) -> np.ndarray:
        """Codes into :data:`LABELS` (n,) int8: the gait, or ``failed``."""
        return np.where(self.failed, np.int8(len(LABELS) - 1), self.gait_codes).astype(np.int8)

    @property
    def labels(self) -> np.ndarray:
        """Gait label per trajectory (``"failed"`` where the run went non-finite)."""
        return np.array(LABELS, dtype=object)[self.label_codes]

    def summary(self) -> dict[str, Any]:
        """Fraction of trajectories in each gait, with mean duty factor and stride period."""
        return tally(self).summary()

    def run_info(self) -> dict[str, Any]:
        """The settings of the call, JSON-ready."""
        return _run_info(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the gait summary, the call's settings and the outcome (as the tally's)."""
        return tally(self).to_dict()

    def to_xarray(self) -> xr.Dataset:
        """Per-trajectory results (and recorded states, if any) as an xarray Dataset.

        The measures are the variables of a sweep's store, with the same
        names, codes and attributes (:data:`gaitmodes.fields.FIELDS`): ``gait``
        is a code into :data:`~gaitmodes.gait.GAITS` with CF flag attributes
        (−1 for a failed run), and ``labels`` gives the names.
        """
        import xarray as xr

        n = len(self)
        data: dict[str, Any] = {
            name: (("trajectory", *FIELDS[name][0]), arr, field_attrs(name))
            for name, arr in self.run_fields().items()
        }
        ds = xr.Dataset(
            {
                **data,
                "stance_time": (("trajectory", "leg"), self.raw["stance_time"]),
                "mode_rms": (("trajectory", "mode"), self.raw["mode_rms"]),
                "final_state": (("trajectory", "state"), self.raw["state"]),
            },
            coords={
                "trajectory": self.ids.astype(np.int64),
                "leg": list(LEGS),
                "mode": list(MODES),
                "pair": list(PAIRS),
                "state": [f"theta_{x}" for x in LEGS]
                + [f"mu_{x}" for x in MODES]
                + [f"dmu_{x}" for x in MODES],
            },
            attrs={
                "title": "gaitmodes ensemble",
                "run": json.dumps(self.run_info()),
                "window": json.dumps(list(self.spec.window_span)),
            },
        )
        rec = self.raw["records"]
        if rec.shape[1]:
            ds = ds.assign_coords(time=("time", self.raw["record_time"], {"units": "model time"}))
            ds["theta"] = (
                ("trajectory", "time", "leg"),
                np.mod(rec[:, :, :4], 2 * np.pi),
                {"units": "rad", "description": "leg phase wrapped to [0, 2pi)"},
            )
            ds["mu"] = (("trajectory", "time", "mode"), rec[:, :, 4:7])
            ds["dmu"] = (("trajectory", "time", "mode"), rec[:, :, 7:10])
        if n and len(self.schedules) > 1:
            ds["omega"] = (("trajectory",), np.array([s.values[0] for s in self.schedules]))
        return ds


def _nanmean(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else None


def _nanmean_list(x: np.ndarray) -> list[float | None]:
    return [_nanmean(x[:, i]) for i in range(x.shape[1])] if len(x) else []


LABELS: tuple[str, ...] = (*GAITS, "failed")
"""A tally's label codes: the gaits in code order, then ``failed``."""


class Tally(Outcome):
    """What an ensemble's summary needs, per trajectory, and nothing else.

    The label code (index into :data:`LABELS`), the four duty factors and the
    stride period: 41 bytes a trajectory. ``ensemble(..., keep="summary")``
    streams its batch through the engine in chunks and keeps only this, so
    that its memory grows by these bytes per trajectory and not with the
    number of steps or the event rings.
    """

    def __init__(
        self,
        *,
        codes: np.ndarray,
        duty_factor: np.ndarray,
        stride_period: np.ndarray,
        params: list[Params],
        schedules: list[Schedule],
        spec: RunSpec,
        requested: int | None = None,
    ) -> None:
        self.codes = codes
        self.requested = len(codes) if requested is None else requested
        """How many trajectories the call asked for (more than ``len`` if it was interrupted)."""
        self.duty_factor = duty_factor
        self.stride_period = stride_period
        self.params = params
        self.schedules = schedules
        self.spec = spec

    def __len__(self) -> int:
        return len(self.codes)

    @property
    def labels(self) -> np.ndarray:
        """Gait label per trajectory (``"failed"`` where the run went non-finite)."""
        return np.array(LABELS, dtype=object)[self.codes]

    def summary(self) -> dict[str, Any]:
        """Fraction of trajectories in each gait, with mean duty factor and stride period."""
        total = len(self)
        counts = np.bincount(self.codes, minlength=len(LABELS))
        per_gait = {}
        for c, gait in enumerate(LABELS):
            if not counts[c]:
                continue
            sel = self.codes == c
            per_gait[gait] = {
                "count": int(counts[c]),
                "fraction": int(counts[c]) / total,
                "duty_factor": _nanmean_list(self.duty_factor[sel]),
                "stride_period": _nanmean(self.stride_period[sel]),
            }
        return {"n": total, "n_failed": int(counts[-1]), "gaits": per_gait}

    def run_info(self) -> dict[str, Any]:
        """The settings of the call, JSON-ready (as :meth:`Ensemble.run_info`)."""
        return _run_info(self)

    @property
    def n_failed(self) -> int:
        """How many trajectories went non-finite."""
        return int(np.count_nonzero(self.codes == len(LABELS) - 1))

    @property
    def status(self) -> str:
        """``ok``, ``non-finite`` if any trajectory went non-finite, or ``interrupted``."""
        if len(self) < self.requested:
            return "interrupted"
        return "non-finite" if self.n_failed else "ok"

    @property
    def message(self) -> str:
        """One line: how many trajectories finished and failed."""
        if len(self) < self.requested:
            return f"interrupted after {len(self)} of {self.requested} trajectories"
        if self.n_failed:
            return f"{self.n_failed} of {len(self)} trajectories went non-finite"
        return f"{len(self)} trajectories integrated to t = {self.spec.t_end:g}"

    def to_xarray(self) -> xr.Dataset:
        """Per trajectory: the gait code, the duty factors and the stride period.

        The gait is a code of :data:`~gaitmodes.gait.GAITS` (−1: failed), as a
        sweep stores it.
        """
        import xarray as xr

        failed = self.codes == len(LABELS) - 1
        gait = np.where(failed, -1, self.codes).astype(np.int8)
        return xr.Dataset(
            {
                "gait": (("trajectory",), gait, field_attrs("gait")),
                "duty_factor": (
                    ("trajectory", "leg"),
                    self.duty_factor,
                    field_attrs("duty_factor"),
                ),
                "stride_period": (
                    ("trajectory",),
                    self.stride_period,
                    field_attrs("stride_period"),
                ),
            },
            coords={"trajectory": np.arange(len(self)), "leg": list(LEGS)},
            attrs={
                "title": "gaitmodes ensemble (summary)",
                "status": self.status,
                "message": self.message,
                "run": json.dumps(json_ready(self.run_info())),
            },
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the summary, the call's settings and the outcome (``ensemble --json``)."""
        out = {
            **self.summary(),
            **self.run_info(),
            **self.outcome(),
            "complete": len(self) == self.requested,
        }
        if len(self) < self.requested:
            out["interrupted"] = {"done": len(self), "requested": self.requested}
        return out


def tally(ens: Ensemble) -> Tally:
    """The :class:`Tally` of an ensemble (its gaits measured and classified)."""
    code = {g: c for c, g in enumerate(LABELS)}
    return Tally(
        codes=np.array([code[x] for x in ens.labels], dtype=np.int8),
        duty_factor=np.array([g.duty_factor for g in ens.gaits], dtype=float).reshape(-1, 4),
        stride_period=np.array([g.stride_period for g in ens.gaits], dtype=float),
        params=ens.params,
        schedules=ens.schedules,
        spec=ens.spec,
        requested=ens.requested,
    )


def concat_tallies(parts: list[Tally]) -> Tally:
    """Tallies of consecutive chunks as one."""
    first = parts[0]
    return Tally(
        codes=np.concatenate([p.codes for p in parts]),
        duty_factor=np.concatenate([p.duty_factor for p in parts]),
        stride_period=np.concatenate([p.stride_period for p in parts]),
        params=first.params,
        schedules=first.schedules,
        spec=first.spec,
    )


class Simulation(Outcome):
    """One trajectory: recorded states, events and gait summary.

    Attributes
    ----------
    t : array (T,)
        Times of the recorded states.
    theta : array (T, 4)
        Phases wrapped to [0, 2π); ``theta_unwrapped`` keeps the cycles.
    mu, dmu : array (T, 3)
        Body modes and their velocities.
    gait : GaitSummary
        The gait over the analysis window, from the engine's online events.
    """

    def _repr_html_(self) -> str:
        """How it shows itself in Jupyter (:mod:`gaitmodes.notebook`)."""
        from .notebook import simulation_html

        return simulation_html(self)

    def __init__(self, ensemble: Ensemble, j: int) -> None:
        self._ens = ensemble
        self.index = j
        self.params = ensemble.params_of(j)
        self.schedule = ensemble.schedule_of(j)
        self.spec = ensemble.spec

    def params_label(self) -> str:
        """Short description of the parameters (preset and overrides)."""
        return self.params.label()

    @property
    def trajectory_id(self) -> int:
        """Id that keyed this run's noise."""
        return int(self._ens.ids[self.index])

    @property
    def status(self) -> str:
        """``"ok"`` or ``"non-finite"``."""
        return STATUS[int(self._ens.status_codes[self.index])]

    @property
    def message(self) -> str:
        """One line: integrated to the end, or where the state went non-finite."""
        s = self._ens.spec
        if self.status == "ok":
            return f"integrated to t = {s.t_end:g}"
        t = float(self._ens.raw["fail_time"][self.index])
        return (
            f"the state went non-finite at t = {t:g} (step {round(t / s.dt)}) with method "
            f"{s.method!r}, dt = {s.dt}: reduce dt or check the parameters"
        )

    @property
    def t(self) -> np.ndarray:
        """Record times."""
        return self._ens.raw["record_time"]

    @property
    def theta_unwrapped(self) -> np.ndarray:
        """Recorded phases, unwrapped."""
        return self._ens.raw["records"][self.index, :, :4]

    @property
    def theta(self) -> np.ndarray:
        """Recorded phases wrapped to [0, 2π)."""
        return np.mod(self.theta_unwrapped, 2 * np.pi)

    @property
    def mu(self) -> np.ndarray:
        """Recorded body modes (P, T, B)."""
        return self._ens.raw["records"][self.index, :, 4:7]

    @property
    def dmu(self) -> np.ndarray:
        """Recorded body-mode velocities."""
        return self._ens.raw["records"][self.index, :, 7:10]

    @property
    def omega(self) -> np.ndarray:
        """ω at the record times."""
        return self.schedule(self.t)

    @property
    def stance(self) -> np.ndarray:
        """Recorded stance indicator ``sin θ ≤ 0``, shape (T, 4)."""
        return np.sin(self.theta_unwrapped) <= 0

    @property
    def final_state(self) -> np.ndarray:
        """State at the end (phases unwrapped)."""
        return self._ens.raw["state"][self.index]

    @property
    def state(self) -> RunState:
        """Where the run ended: ``simulate(..., state=sim.state)`` continues it."""
        return self._ens.state[self.index]

    @property
    def touchdowns(self) -> list[np.ndarray]:
        """Touchdown times per leg in the analysis window (engine events)."""
        return self._ens.events(self.index)[0]

    @property
    def liftoffs(self) -> list[np.ndarray]:
        """Lift-off times per leg in the analysis window (engine events)."""
        return self._ens.events(self.index)[1]

    @property
    def gait(self) -> GaitSummary:
        """Gait summary from the engine's online events."""
        return self._gait

    @cached_property
    def _gait(self) -> GaitSummary:
        return self._ens.gait_of(self.index)

    @property
    def mode_amplitude(self) -> np.ndarray:
        """Half the peak-to-peak range of each body mode over the window."""
        return self._ens.mode_amplitude[self.index]

    @property
    def stance_fraction(self) -> np.ndarray:
        """Time in stance over the window divided by the window length."""
        t0, t1 = self._ens.analysis_window(self.index)
        return self._ens.raw["stance_time"][self.index] / (t1 - t0)

    def gait_from_states(self, window: tuple[float, float] | None = None) -> GaitSummary:
        """The same analysis from the recorded states instead of the online events."""
        if len(self.t) < 2:
            raise ValueError("no recorded states: run with record='window' or 'all'")
        td, lo = events_from_phases(self.t, self.theta_unwrapped)
        return analyse_events(td, lo, window or self._ens.analysis_window(self.index))

    def to_dict(self) -> dict[str, Any]:
        """The gait summary and settings, JSON-ready."""
        d = self.gait.to_dict()
        d.pop("details", None)
        amp = self.mode_amplitude
        return {
            **d,
            "legs": list(LEGS),
            **self.outcome(),
            "mode_amplitude": {
                m: (float(a) if np.isfinite(a) else None) for m, a in zip(MODES, amp, strict=True)
            },
            **self._ens.run_info(),
            "params": self.params.as_dict(),
            "omega": self.schedule.to_json(),
            "trajectory_id": self.trajectory_id,
        }

    def to_xarray(self) -> xr.Dataset:
        """Recorded states and the gait summary as an xarray Dataset."""
        ds = self._ens.to_xarray().isel(trajectory=self.index)
        if "time" in ds.coords:
            ds["omega_t"] = (("time",), self.omega)
        return ds


def _run_info(r: Ensemble | Tally) -> dict[str, Any]:
    """The settings of an ensemble's call, JSON-ready."""
    s = r.spec
    info: dict[str, Any] = {
        "method": s.method,
        "dt": s.dt,
        "t_end": s.t_end,
        "window_length": s.window,
        "seed": s.seed,
        "version": _version(),
    }
    if len(r.params) == 1:
        info["params"] = r.params[0].as_dict()
    if len(r.schedules) == 1:
        info["omega"] = r.schedules[0].to_json()
    return info
