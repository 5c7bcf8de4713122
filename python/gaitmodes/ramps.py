r"""Up-and-down ω sweeps (the paper's Fig. 1i–j) and the gait transitions along them.

A ramp starts from all phases equal (``θ_i = 3π/2`` by default), raises ω
linearly across ``omega_range = (lo, hi)`` at ``rate`` and lowers it back.
From exactly equal phases at σ = 0 nothing breaks the left–right and
fore–hind symmetry (every mode's forcing :math:`\sum_i n_{iX}\sin\theta_i`
cancels), so the legs stay together; a small noise σ selects the gaits.

The gait is read in windows of ``width`` time units every ``step`` (see
:func:`gaitmodes.gait.gait_along`). A *transition* is a change between two
stable labels: runs of one label shorter than ``min_windows`` windows and
``irregular`` windows in between are skipped; its ω is the ω midway between
the last window of the old gait and the first window of the new one.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .checks import count, real, refuse, renamed_span, span
from .errors import warn_deprecated
from .gait import GaitSummary, check_windows, gait_along
from .model import Params, as_params
from .outcome import Outcome
from .result import Ensemble, Simulation
from .schedule import Schedule
from .simulation import MAX_CAPACITY, ensemble

__all__ = [
    "OMEGA_RANGE",
    "PAPER_INIT",
    "PAPER_RATE",
    "Ramp",
    "Transition",
    "find_transitions",
    "hysteresis",
    "loop_widths",
]


@dataclass(frozen=True)
class Transition:
    """A change of gait along a sweep."""

    direction: str
    omega: float
    from_gait: str
    to_gait: str
    t: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with keys ``direction, omega, from, to, t``."""
        return {
            "direction": self.direction,
            "omega": self.omega,
            "from": self.from_gait,
            "to": self.to_gait,
            "t": self.t,
        }


@dataclass
class Ramp(Outcome):
    """One up-and-down ω ramp of one trajectory: windows, labels, transitions.

    (Called ``Sweep`` before; a *sweep* is now only a grid of runs,
    :func:`gaitmodes.sweep`.) ``status`` is its trajectory's (``ok`` or
    ``non-finite``).
    """

    params: Params
    schedule: Schedule
    sigma: float
    seed: int
    trajectory_id: int
    t_turn: float
    windows: list[GaitSummary]
    t_mid: np.ndarray
    omega_mid: np.ndarray
    mode_amplitude: np.ndarray
    transitions: list[Transition]
    result: Ensemble
    index: int

    @property
    def status(self) -> str:
        """Its trajectory's outcome."""
        return self.result[self.index].status

    @property
    def message(self) -> str:
        """Its trajectory's message."""
        return self.result[self.index].message

    @property
    def labels(self) -> list[str]:
        """Gait label of each window."""
        return [w.gait for w in self.windows]

    @property
    def direction(self) -> np.ndarray:
        """``"up"`` or ``"down"`` for each window."""
        return np.where(self.t_mid <= self.t_turn, "up", "down")

    def widths(self) -> list[dict[str, Any]]:
        """Hysteresis loops: an up transition A→B paired with a down transition B→A."""
        return loop_widths(self.transitions)

    def to_xarray(self) -> Any:
        """The windows along the ramp (``window``) and its transitions (``transition``)."""
        import xarray as xr

        from .model import MODES

        tr = self.transitions
        return xr.Dataset(
            {
                "omega": (("window",), self.omega_mid, {"long_name": "ω at the window's middle"}),
                "direction": (("window",), np.asarray(self.direction, dtype=str)),
                "gait": (("window",), np.asarray(self.labels, dtype=str)),
                "mode_amplitude": (
                    ("window", "mode"),
                    self.mode_amplitude,
                    {"long_name": "half the range of each body mode in the window"},
                ),
                "transition_direction": (("transition",), np.array([x.direction for x in tr], str)),
                "transition_omega": (("transition",), np.array([x.omega for x in tr], float)),
                "transition_from": (("transition",), np.array([x.from_gait for x in tr], str)),
                "transition_to": (("transition",), np.array([x.to_gait for x in tr], str)),
            },
            coords={
                "t": (("window",), self.t_mid, {"units": "model time"}),
                "mode": list(MODES),
            },
            attrs={
                "title": "gaitmodes hysteresis ramp",
                "status": self.status,
                "preset": self.params.label(),
                "sigma": self.sigma,
                "seed": self.seed,
                "trajectory_id": self.trajectory_id,
                "t_turn": self.t_turn,
            },
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: transitions, windowed labels, loop widths."""
        return {
            **self.outcome(),
            "preset": self.params.label(),
            "params": self.params.as_dict(),
            "omega": self.schedule.to_json(),
            "sigma": self.sigma,
            "seed": self.seed,
            "trajectory_id": self.trajectory_id,
            "transitions": [x.to_dict() for x in self.transitions],
            "hysteresis": self.widths(),
            "windows": [
                {"t": float(t), "omega": float(w), "direction": str(d), "gait": g}
                for t, w, d, g in zip(
                    self.t_mid, self.omega_mid, self.direction, self.labels, strict=True
                )
            ],
        }


def loop_widths(transitions: list[Transition]) -> list[dict[str, Any]]:
    """Hysteresis loops: each up transition A→B paired with the first down transition B→A."""
    out = []
    downs = [x for x in transitions if x.direction == "down"]
    for up in (x for x in transitions if x.direction == "up"):
        back = [d for d in downs if d.from_gait == up.to_gait and d.to_gait == up.from_gait]
        if back:
            d = back[0]
            out.append(
                {
                    "gaits": f"{up.from_gait}/{up.to_gait}",
                    "omega_up": up.omega,
                    "omega_down": d.omega,
                    "width": up.omega - d.omega,
                }
            )
    return out


def legs(first: str) -> tuple[str, str]:
    """The directions of a ramp's two legs, ``first`` first (``"up"`` or ``"down"``)."""
    if first not in ("up", "down"):
        raise refuse("first", first, "'up', 'down'")
    return ("up", "down") if first == "up" else ("down", "up")


def find_transitions(
    t_mid: np.ndarray,
    omega_mid: np.ndarray,
    labels: list[str],
    t_turn: float,
    *,
    min_windows: int = 3,
    first: str = "up",
) -> list[Transition]:
    """Transitions between stable gaits, separately on the up and the down leg.

    ``first`` is the direction of the leg before ``t_turn`` (``"down"``: a
    ramp that goes down first and back up).
    """
    out: list[Transition] = []
    for direction, sel in zip(legs(first), (t_mid <= t_turn, t_mid > t_turn), strict=True):
        idx = np.flatnonzero(sel)
        runs: list[tuple[str, int, int]] = []  # label, first, last window index
        for j in idx.tolist():
            lab = labels[j]
            if runs and runs[-1][0] == lab and runs[-1][2] == j - 1:
                runs[-1] = (lab, runs[-1][1], j)
            else:
                runs.append((lab, j, j))
        stable = [r for r in runs if r[0] != "irregular" and (r[2] - r[1] + 1) >= min_windows]
        for a, b in itertools.pairwise(stable):
            if a[0] == b[0]:
                continue
            out.append(
                Transition(
                    direction=direction,
                    omega=float(0.5 * (omega_mid[a[2]] + omega_mid[b[1]])),
                    from_gait=a[0],
                    to_gait=b[0],
                    t=float(0.5 * (t_mid[a[2]] + t_mid[b[1]])),
                )
            )
    return out


OMEGA_RANGE = (0.35, 3.0)
"""The default ω range of a ramp (the paper's Fig. 1i–j)."""
PAPER_RATE = 1e-4
"""The paper's dω/dt (Fig. 1i–j: ω = 0.35 + 10⁻⁴ t up to 3.0, then down)."""
PAPER_INIT = 1.5 * math.pi
"""Every leg's phase at the start of the paper's ramps (θ_i = 3π/2)."""


def __getattr__(name: str) -> Any:
    if name == "Sweep":
        warn_deprecated("gaitmodes.ramps.Ramp", "gaitmodes.hysteresis.Ramp")
        return Ramp
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def hysteresis(
    model: Params | str = "horse",
    *,
    sigma: float = 0.01,
    seeds: int = 1,
    seed: int = 1,
    first_id: int = 0,
    rate: float = PAPER_RATE,
    omega_range: tuple[float, float] | None = None,
    init: Any = PAPER_INIT,
    dt: float = 0.01,
    method: str = "euler",
    width: float = 200.0,
    step: float = 100.0,
    min_windows: int = 3,
    record_every: int | None = None,
    threads: int = 0,
    progress: Any = False,
    omega_min: float | None = None,
    omega_max: float | None = None,
    **overrides: Any,
) -> list[Ramp]:
    """Run up-and-down ω ramps, one per trajectory, all in one batch.

    Parameters
    ----------
    model : str or Params
        Preset name or parameters.
    sigma : float
        Noise intensity (needed to leave the symmetric state; see module docs).
    seeds : int
        How many sweeps, with trajectory ids ``first_id .. first_id + seeds - 1``.
    seed : int
        Seed of the noise (each trajectory id draws its own noise from it).
    first_id : int
        Id of the first sweep.
    rate : float
        dω/dt of the ramp (the paper's 10⁻⁴).
    omega_range : (float, float)
        Up at ``rate`` from the first to the second, then down (default
        (0.35, 3.0)). ``omega_min``/``omega_max`` are its deprecated spelling.
    init : float or array
        Initial phases (default all 3π/2, as the paper).
    dt, method : float, str
        Step and integrator.
    width, step : float
        Analysis windows along the sweep.
    min_windows : int
        Windows a gait must hold to count as reached.
    record_every : int, optional
        Also record states every this many steps (for drawing the sweep).
    threads, progress
        As for :func:`gaitmodes.ensemble`.
    **overrides
        Model parameter overrides.

    Returns
    -------
    list of Ramp

    Examples
    --------
    >>> [s] = hysteresis("horse", rate=1e-3, seed=1)
    >>> [(x.direction, x.from_gait, x.to_gait) for x in s.transitions][:2]
    [('up', 'walk', 'trot'), ('up', 'trot', 'bound')]
    """
    sigma = real("sigma", sigma, low=0.0)
    params = as_params(model, {**overrides, "sigma": sigma})
    omega_min, omega_max = span(
        "omega_range",
        renamed_span(
            "omega_range",
            omega_range,
            {"omega_min": omega_min, "omega_max": omega_max},
            OMEGA_RANGE,
            "hysteresis",
        ),
        low=0.0,
        high=1e3,
    )
    dt = real("dt", dt, low=0.0, low_open=True)
    # Every footfall of the sweep is kept: at most MAX_CAPACITY per leg.
    footfalls = 2 * (omega_max - omega_min) * (omega_max + 2.0) / (2 * math.pi) * 1.2
    slowest = footfalls / (MAX_CAPACITY - 64)
    rate = real(
        "rate",
        rate,
        low=slowest,
        why=f"a slower sweep has more than {MAX_CAPACITY} footfalls per leg to keep",
    )
    sched = Schedule.up_down(omega_min, omega_max, rate)
    t_turn = float(sched.times[1])
    t_end = float(sched.times[-1])
    # A whole number of steps: round the end of the sweep to the step.
    if not t_end / dt <= 2**53:
        raise refuse("dt", dt, f"dt >= {t_end / 2**53:.3g} (the ramp is at most 2**53 steps)")
    t_end = round(t_end / dt) * dt
    seeds = count("seeds", seeds, low=1)
    width = real("width", width, low=0.0, low_open=True, high=t_turn, high_open=True)
    step = real("step", step, low=0.0, low_open=True)
    check_windows(t_end, width, step)
    capacity = math.ceil(t_end * (omega_max + 2.0) / (2 * math.pi) * 1.2) + 64
    ens = ensemble(
        params,
        sched,
        n=seeds,
        t_end=t_end,
        dt=dt,
        method=method,
        seed=seed,
        init=init,
        window=t_end,
        record="all" if record_every else "none",
        record_every=record_every or 1,
        capacity=capacity,
        first_id=first_id,
        threads=threads,
        progress=progress,
        chunk=1 if progress else None,
    )
    sweeps = []
    for j in range(seeds):
        td, lo = ens.events(j)
        windows = gait_along(td, lo, 0.0, t_end, width, step)
        t_mid = np.array([0.5 * (w.window[0] + w.window[1]) for w in windows])
        omega_mid = sched(t_mid)
        amp = (
            _mode_amplitude_along(ens[j], t_mid, width)
            if record_every
            else np.full((len(t_mid), 3), np.nan)
        )
        sweeps.append(
            Ramp(
                params=params,
                schedule=sched,
                sigma=sigma,
                seed=seed,
                trajectory_id=first_id + j,
                t_turn=t_turn,
                windows=windows,
                t_mid=t_mid,
                omega_mid=omega_mid,
                mode_amplitude=amp,
                transitions=find_transitions(
                    t_mid, omega_mid, [w.gait for w in windows], t_turn, min_windows=min_windows
                ),
                result=ens,
                index=j,
            )
        )
    return sweeps


def _mode_amplitude_along(sim: Simulation, t_mid: np.ndarray, width: float) -> np.ndarray:
    t, mu = sim.t, sim.mu
    out = np.full((len(t_mid), 3), np.nan)
    for j, tm in enumerate(t_mid):
        sel = (t >= tm - width / 2) & (t <= tm + width / 2)
        if sel.sum() > 1:
            out[j] = np.ptp(mu[sel], axis=0) / 2
    return out
