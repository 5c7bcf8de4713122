"""ω ramped up and back down on the robot: its transitions and hysteresis loops."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..checks import real, refuse, renamed_span, span
from ..errors import warn_deprecated
from ..gait import check_windows, gait_along
from ..model import Params
from ..outcome import Outcome
from ..ramps import Transition, find_transitions, legs, loop_widths
from .runs import RobotRun, run


@dataclass
class RobotRamp(Outcome):
    """ω ramped up and back down on the robot: windowed gaits from the contacts.

    (Called ``RobotSweep`` before.) ``status``: its run's (``ok``, ``fell``,
    ``non-finite``).
    """

    run: RobotRun
    t_turn: float
    t_mid: np.ndarray
    omega_mid: np.ndarray
    labels: list[str]
    """Gait of each window from the feet's contacts."""
    phase_labels: list[str]
    """Gait of each window from the controller's phases."""
    speed: np.ndarray
    """Mean forward speed in each window (m/s)."""
    transitions: list[Transition]
    phase_transitions: list[Transition]
    first: str = "up"
    """The direction before ``t_turn``: ``"down"`` for a ramp from a higher ω down and back."""

    @property
    def direction(self) -> np.ndarray:
        """``"up"`` or ``"down"`` for each window (the sign of ω's change there)."""
        a, b = legs(self.first)
        return np.where(self.t_mid <= self.t_turn, a, b)

    @property
    def status(self) -> str:
        """Its run's outcome."""
        return self.run.status

    @property
    def message(self) -> str:
        """Its run's message."""
        return self.run.message

    def widths(self) -> list[dict[str, Any]]:
        """Hysteresis loops: an up transition A→B paired with a down transition B→A."""
        return loop_widths(self.transitions)

    def to_xarray(self) -> Any:
        """The windows along the ramp (dimension ``window``): ω, direction, the gaits, speed."""
        import xarray as xr

        return xr.Dataset(
            {
                "omega": (("window",), self.omega_mid),
                "direction": (("window",), self.direction),
                "gait": (("window",), np.asarray(self.labels, dtype=str)),
                "phase_gait": (("window",), np.asarray(self.phase_labels, dtype=str)),
                "speed": (("window",), self.speed, {"units": "m/s"}),
            },
            coords={"t": (("window",), self.t_mid, {"units": "model time"})},
            attrs={
                "title": "gaitmodes robot ramp",
                "status": self.status,
                "preset": self.run.params.label(),
                "body": self.run.body,
                "t_turn": self.t_turn,
            },
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``gaitmodes robot ramp --json`` (keys as ``gaitmodes hysteresis``)."""
        r = self.run
        return {
            **self.outcome(),
            "preset": r.params.label(),
            "body": r.body,
            "seed": r.seed,
            "t_end": r.t_end,
            "t_turn": self.t_turn,
            "fell": r.fell,
            "fell_at": r.fell_at,
            "transitions": [x.to_dict() for x in self.transitions],
            "hysteresis": self.widths(),
            "phase_transitions": [x.to_dict() for x in self.phase_transitions],
            "windows": [
                {
                    "t": float(t),
                    "omega": float(w),
                    "direction": str(d),
                    "gait": g,
                    "phase_gait": pg,
                    "speed": float(v),
                }
                for t, w, d, g, pg, v in zip(
                    self.t_mid,
                    self.omega_mid,
                    self.direction,
                    self.labels,
                    self.phase_labels,
                    self.speed,
                    strict=True,
                )
            ],
            "trunk_gains": r.gains.to_dict(),
            "trunk": r.trunk,
            "feedback": r.feedback,
            "load_gain": r.load_gain,
            "impose": r.impose,
            "time_scale": r.time_scale,
            "reach": r.reach,
        }


OMEGA_RANGE = (0.4, 3.0)
"""The robot ramp's default ω range: from the first, to the second, and back."""


def ramp(
    model: Params | str = "horse",
    *,
    omega_range: tuple[float, float] | None = None,
    rate: float = 0.005,
    body: str = "physics",
    seed: int = 0,
    width: float = 40.0,
    step: float = 20.0,
    progress: Callable[[float], None] | None = None,
    omega_from: float | None = None,
    omega_to: float | None = None,
    **kwargs: Any,
) -> RobotRamp:
    """Ramp ω up and back down on the robot and find its transitions.

    ω goes from ``omega_range[0]`` to ``omega_range[1]`` and back at
    ``rate`` (per model time unit; default (0.4, 3.0); the first may be the
    larger, a ramp down and back up). ``omega_from``/``omega_to`` are the
    deprecated spelling. Windows of ``width`` every ``step`` are labelled from the
    feet's contacts, and the transitions found as :func:`gaitmodes.hysteresis`
    finds them (:func:`~gaitmodes.ramps.find_transitions`).
    """
    omega_from, omega_to = span(
        "omega_range",
        renamed_span(
            "omega_range",
            omega_range,
            {"omega_from": omega_from, "omega_to": omega_to},
            OMEGA_RANGE,
            "robot.ramp",
        ),
        low=0.0,
        high=20.0,
        ordered=False,
    )
    for name, v, lo, hi in (
        ("rate", rate, 1e-5, 1.0),
        ("width", width, 1.0, 1e4),
        ("step", step, 0.1, 1e4),
    ):
        real(name, v, low=lo, high=hi)
    half = abs(omega_to - omega_from) / rate
    t_end = 2 * half
    if t_end > 1e6:
        raise refuse(
            "rate",
            rate,
            f"at least {2 * abs(omega_to - omega_from) / 1e6:g} "
            "(the run would be longer than 1e6 model units)",
        )
    check_windows(t_end, width, step)
    slope = (omega_to - omega_from) / half
    first = "up" if omega_to >= omega_from else "down"

    def omega(t: float) -> float:
        return omega_from + slope * (t if t <= half else t_end - t)

    r = run(
        model,
        omega,
        t_end=t_end,
        body=body,
        seed=seed,
        window=t_end,
        progress=progress,
        **kwargs,
    )
    t_last = r.window[1]
    windows = gait_along(r.touchdowns, r.liftoffs, 0.0, t_last, width, step)
    phase_windows = gait_along(r.phase_touchdowns, r.phase_liftoffs, 0.0, t_last, width, step)
    t_mid = np.array([0.5 * (w.window[0] + w.window[1]) for w in windows])
    omega_mid = np.array([omega(t) for t in t_mid])
    speed = np.array([r.speed_between(*w.window) for w in windows])
    labels = [w.gait for w in windows]
    phase_labels = [w.gait for w in phase_windows]
    return RobotRamp(
        run=r,
        t_turn=half,
        t_mid=t_mid,
        omega_mid=omega_mid,
        labels=labels,
        phase_labels=phase_labels,
        speed=speed,
        transitions=find_transitions(t_mid, omega_mid, labels, half, first=first),
        phase_transitions=find_transitions(t_mid, omega_mid, phase_labels, half, first=first),
        first=first,
    )


def sweep(*args: Any, **kwargs: Any) -> RobotRamp:
    """Deprecated: :func:`ramp` (a *sweep* is a grid of runs, :func:`gaitmodes.sweep`)."""
    warn_deprecated("gaitmodes.robot.sweep", "gaitmodes.robot.ramp")
    return ramp(*args, **kwargs)


def __getattr__(name: str) -> Any:
    if name == "RobotSweep":
        warn_deprecated("RobotSweep", "RobotRamp")
        return RobotRamp
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
