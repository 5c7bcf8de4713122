"""One run of the robot at a constant ω or a schedule: gait, speed, cost of transport."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..checks import real, refuse
from ..control import DEFAULT_TIME_SCALE
from ..errors import IntegrationError, warn_deprecated
from ..gait import GaitSummary, analyse_events, limb_phase
from ..jsonable import json_ready
from ..model import MODES, Params
from ..outcome import Outcome
from .body import GRAVITY, Robot, modes_of, relative_heights
from .contacts import debounced, edges, switch
from .trunk import TRUNK_JOINTS, TrunkGains
from .video import VideoWriter

MAX_STEPS = 20_000_000
"""The most physics steps one run may take (about 20 min here)."""


@dataclass
class RobotRun(Outcome):
    """One run of the robot: gait from the feet's contacts and from the phases, and the physics.

    ``status``: ``ok``, ``fell`` (a result: the run up to the fall), or
    ``non-finite`` (the controller's state blew up; the run stops there).
    """

    params: Params
    omega: Any
    body: str
    seed: int
    t_end: float
    window: tuple[float, float]
    gait: GaitSummary
    """From the touch sensors (MuJoCo's contacts)."""
    phase_gait: GaitSummary
    """From the controller's phases, in the same window."""
    fell: bool
    fell_at: float | None
    speed: float
    """Mean forward velocity of the trunk over the window (m/s)."""
    distance: float
    cost_of_transport: float
    """Positive actuator work over m·g·distance in the window."""
    mode_rms: dict[str, float]
    """RMS of the trunk's measured modes (model units, from the hip heights) in the window
    (an RMS, not the half range a Simulation's ``mode_amplitude`` is)."""
    joint_rms: dict[str, float]
    """RMS of the trunk joints' angles (rad) in the window."""
    gains: TrunkGains
    time_scale: float
    reach: bool
    """Whether the legs' reach reflex was on."""
    feedback: str | None
    """What the physical body fed back (:data:`FEEDBACKS`); None with the model's body."""
    load_gain: float
    trunk: str
    """``compliant`` or ``rigid`` (:data:`TRUNKS`)."""
    impose: str | None
    """The gait imposed on the legs (every N_i zero, fixed offsets), or None."""
    mass: float
    """The robot's mass (kg)."""
    hip_height: float
    """The hips' height standing (m): the leg length of the Froude number."""
    touchdowns: list[np.ndarray]
    liftoffs: list[np.ndarray]
    phase_touchdowns: list[np.ndarray]
    phase_liftoffs: list[np.ndarray]
    trace_t: np.ndarray = field(repr=False)
    trace_omega: np.ndarray = field(repr=False)
    trace_x: np.ndarray = field(repr=False)
    """The trunk's forward position (m) at each physics step."""
    trace_contact: np.ndarray = field(repr=False)
    """Each foot in contact (n, 4), bounces removed, at each physics step."""
    trace_stance: np.ndarray = field(repr=False)
    """Each leg in stance by its phase (sin θ ≤ 0), (n, 4), at each physics step."""
    trace_load: np.ndarray = field(repr=False)
    """The vertical force under each foot (n, 4; N) at each physics step."""
    trace_work: np.ndarray = field(repr=False)
    """The actuators' positive work (J) in each physics step."""
    status: str = "ok"
    """An outcome of :data:`gaitmodes.outcome.STATUSES`: ``ok``, ``fell`` or ``non-finite``."""
    message: str = ""

    @property
    def mode_amplitude(self) -> dict[str, float]:
        """Deprecated: ``mode_rms`` (an RMS; ``mode_amplitude`` elsewhere is half the range)."""
        warn_deprecated("RobotRun.mode_amplitude", "RobotRun.mode_rms")
        return self.mode_rms

    @property
    def joint_amplitude(self) -> dict[str, float]:
        """Deprecated: ``joint_rms``."""
        warn_deprecated("RobotRun.joint_amplitude", "RobotRun.joint_rms")
        return self.joint_rms

    def speed_between(self, t0: float, t1: float) -> float:
        """Mean forward speed (m/s) between two model times."""
        i0, i1 = np.searchsorted(self.trace_t, [t0, t1])
        i1 = min(i1, len(self.trace_t) - 1)
        if i1 <= i0:
            return math.nan
        dt = (self.trace_t[i1] - self.trace_t[i0]) * self.time_scale
        return float((self.trace_x[i1] - self.trace_x[i0]) / dt)

    @property
    def froude(self) -> float:
        """The Froude number v² / (g·L) of the window's mean speed, L the standing hip height."""
        return self.speed**2 / (GRAVITY * self.hip_height)

    def to_xarray(self) -> Any:
        """The physics steps' traces (dimension ``time``, model units) and the run's measures."""
        import json

        import xarray as xr

        from ..model import LEGS

        n = len(self.trace_t)
        return xr.Dataset(
            {
                "omega": (("time",), self.trace_omega[:n]),
                "x": (("time",), self.trace_x[:n], {"units": "m", "long_name": "trunk position"}),
                "contact": (("time", "leg"), self.trace_contact[:n]),
                "stance": (("time", "leg"), self.trace_stance[:n]),
                "load": (("time", "leg"), self.trace_load[:n], {"units": "N"}),
                "work": (("time",), self.trace_work[:n], {"units": "J"}),
            },
            coords={"time": ("time", self.trace_t[:n], {"units": "model time"}), "leg": list(LEGS)},
            attrs={
                "title": "gaitmodes robot run",
                "status": self.status,
                "gait": self.gait.gait,
                "phase_gait": self.phase_gait.gait,
                "summary": json.dumps(self.to_dict()),
            },
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``gaitmodes robot run --json``."""
        g = self.gait
        out: dict[str, Any] = json_ready(
            {
                **self.outcome(),
                "preset": self.params.label(),
                "omega": self.omega,
                "body": self.body,
                "seed": self.seed,
                "t_end": self.t_end,
                "window": list(self.window),
                "gait": g.gait,
                "sequence": g.sequence,
                "duty_factor": g.duty_factor,
                "phase_lag": g.phase_lag,
                "stride_period": g.stride_period,
                "phase_gait": self.phase_gait.gait,
                "fell": self.fell,
                "fell_at": self.fell_at,
                "speed": self.speed,
                "distance": self.distance,
                "cost_of_transport": self.cost_of_transport,
                "mode_rms": self.mode_rms,
                "joint_rms": self.joint_rms,
                "trunk_gains": self.gains.to_dict(),
                "time_scale": self.time_scale,
                "reach": self.reach,
                "feedback": self.feedback,
                "load_gain": self.load_gain,
                "trunk": self.trunk,
                "impose": self.impose,
                "duty": self.gait.duty_factor,
                "limb_phase": limb_phase(self.gait.phase_lag),
                "froude": self.froude,
                "hip_height": self.hip_height,
                "units": {
                    "time": "model units (seconds = time_scale x model time)",
                    "speed": "m/s",
                    "stride_period": "model units",
                },
            }
        )
        return out


def footfall_figure(r: RobotRun, span: float = 30.0) -> Any:
    """The last ``span`` model units of a run, as footfalls.

    The feet's contacts (MuJoCo) above, the controller's phases below.
    """
    from ..plot import footfall_axes, load_pyplot

    plt = load_pyplot()
    t = r.trace_t
    sel = t >= t[-1] - span
    step = max(1, int(sel.sum() // 2000))
    ts = t[sel][::step]
    fig, axes = plt.subplots(2, 1, figsize=(9, 3.6), sharex=True)
    footfall_axes(axes[0], ts, r.trace_contact[sel][::step])
    axes[0].set_title(
        f"{r.params.label()} robot, body {r.body}, ω = {r.omega}: contacts → {r.gait.gait}",
        fontsize=9,
    )
    footfall_axes(axes[1], ts, r.trace_stance[sel][::step])
    axes[1].set_title(f"the controller's phases → {r.phase_gait.gait}", fontsize=9)
    axes[1].set_xlabel("time (model units)")
    fig.tight_layout()
    return fig


def run(
    model: Params | str = "horse",
    omega: float | Callable[[float], float] = 1.5,
    *,
    t_end: float = 200.0,
    body: str = "physics",
    seed: int = 0,
    window: float | None = None,
    method: str = "euler",
    time_scale: float = DEFAULT_TIME_SCALE,
    stiffness_scale: float = 1.0,
    damping_scale: float = 1.0,
    joints: dict[str, Any] | None = None,
    video: str | os.PathLike[str] | None = None,
    video_seconds: float = 6.0,
    fps: int = 25,
    slow_motion: int | None = None,
    progress: Callable[[float], None] | None = None,
    stop_when_fallen: bool = True,
    settle: float = 200.0,
    kp: float | None = None,
    kv: float | None = None,
    init: Any = "random",
    reach: bool | None = None,
    feedback: str | None = None,
    load_gain: float = 1.0,
    trunk: str = "compliant",
    impose: str | None = None,
    throw: bool = False,
    **overrides: Any,
) -> RobotRun:
    """Run the robot for ``t_end`` model time units; analyse the last ``window``.

    ``omega`` is a constant or a function of model time (a sweep). The gait is
    classified from the feet's contacts in ``[t_end − window, t_end]``
    (default: the second half), with the controller's phases classified in
    the same window beside it. ``video`` writes the last ``video_seconds`` of
    video (``.gif`` or ``.mp4``, 640×480) from an offscreen three-quarter
    camera, ``slow_motion`` times slower than robot time (None: the least
    whole factor that gives a stride 12 frames or more; docs/robot.md). ``reach``
    switches the legs' reach reflex (:meth:`Robot._reach`); None, the
    default, has it with the model's body and not with the physical one.
    ``feedback`` (``load`` or ``height``, with ``body="physics"``; default
    :data:`DEFAULT_FEEDBACK`) and ``load_gain`` say what the physical body
    feeds back as N_i; ``trunk="rigid"`` locks the trunk's joints;
    ``impose`` names a gait of :data:`~gaitmodes.gait.GAIT_PATTERNS` whose
    offsets the legs then hold at ω with no feedback.

    A controller whose state goes non-finite stops the run there with
    ``status = "non-finite"`` (``throw=True``: an
    :class:`~gaitmodes.errors.IntegrationError`); a fall is ``status =
    "fell"``, a result.
    """
    if not isinstance(throw, bool):
        raise refuse("throw", throw, "True or False")
    # Its upper bound is the physics steps it takes (MAX_STEPS, below): one limit.
    t_end = real("t_end", t_end, low=0, low_open=True, why="model time units")
    win = (
        0.5 * t_end
        if window is None
        else real("window", window, low=0, low_open=True, high=t_end, why="at most t_end")
    )
    w_of: Callable[[float], float]
    if callable(omega):
        w_of = omega
        w0 = float(omega(0.0))
    else:
        w0 = real("omega", omega, low=0, high=20)
        w_of = lambda _t: w0  # noqa: E731
    robot = Robot(
        model,
        w0,
        body=body,
        seed=seed,
        method=method,
        time_scale=time_scale,
        stiffness_scale=stiffness_scale,
        damping_scale=damping_scale,
        joints=joints,
        settle=settle,
        kp=kp,
        kv=kv,
        init=init,
        reach=reach,
        feedback=feedback,
        load_gain=load_gain,
        trunk=trunk,
        impose=impose,
        **overrides,
    )
    n = round(t_end / robot.dt)
    if n > MAX_STEPS:
        raise refuse(
            "t_end",
            t_end,
            f"at most {MAX_STEPS * robot.dt:g} model units at this time scale "
            f"({MAX_STEPS} physics steps)",
        )
    writer = (
        VideoWriter(robot, video, fps, video_seconds, slow_motion) if video is not None else None
    )
    t0 = t_end - win
    # Everything the run reports is traced a row per physics step and
    # reduced once at the end.
    times, omegas, xs = np.empty(n), np.empty(n), np.empty(n)
    powers = np.empty((n, 8))
    flags = np.zeros((n, 4), dtype=bool)
    stance = np.zeros((n, 4), dtype=bool)
    ph_td, ph_lo = np.full((n, 4), np.nan), np.full((n, 4), np.nan)
    hip_z, trunk_q, loads = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 4))
    fell_at: float | None = None
    contact = np.zeros(4, dtype=bool)
    on = robot.touch_on
    d = robot.data
    nsteps = n
    failed_at: float | None = None
    for k in range(n):
        w = w_of((k + 1) * robot.dt)
        out, touch, power = robot.step(w)
        contact = switch(contact, touch, on)
        # The free joint's x is the pelvis's position at robot.t (xpos is
        # the step's forward pass, one step behind).
        times[k], omegas[k], xs[k] = robot.t, w, d.qpos[0]
        powers[k] = power
        flags[k], stance[k] = contact, out.stance
        ph_td[k], ph_lo[k] = out.touchdown, out.liftoff
        hip_z[k], trunk_q[k] = d.site_xpos[robot.hips, 2], d.qpos[robot.trunk_qpos]
        loads[k] = robot.loads
        if writer is not None:
            writer.frame(robot.t, t_end, contact)
        if progress is not None and k % 2000 == 0:
            progress(robot.t)
        if out.failed:
            failed_at, nsteps = robot.t, k + 1
            why = (
                f"the controller's state went non-finite at t = {robot.t:.3f}; "
                "a smaller time step (a larger --time-scale) may help"
            )
            if throw:
                raise IntegrationError(why)
            break
        if robot.fallen():
            fell_at = robot.t
            if stop_when_fallen:
                nsteps = k + 1
                break
    sl = slice(0, nsteps)
    work = np.clip(powers, 0.0, None).sum(axis=1)  # the actuators' positive power (W)
    times, flags, omegas, xs = times[sl], flags[sl], omegas[sl], xs[sl]
    contact = debounced(times, flags, omegas)
    td, lo = edges(times, contact)
    phase_td = [c[~np.isnan(c)] - robot.t_offset for c in ph_td[sl].T]
    phase_lo = [c[~np.isnan(c)] - robot.t_offset for c in ph_lo[sl].T]
    t_last = float(times[-1])
    wnd = (min(t0, t_last), t_last)
    gait = analyse_events(td, lo, wnd)
    phase_gait = analyse_events(phase_td, phase_lo, wnd)
    if writer is not None:
        writer.close(times, contact, xs, omegas, gait.gait)
    inside = times >= t0
    if inside.any():
        first = int(np.argmax(inside))
        distance = float(xs[-1] - xs[first])
        span_s = robot.seconds(t_last - float(times[first]))
        mu = relative_heights(hip_z[sl][inside], robot.clearance) @ modes_of(robot.params).T
        rms = np.sqrt(np.mean(mu * mu, axis=0))
        jrms = np.sqrt(np.mean(trunk_q[sl][inside] ** 2, axis=0))
        energy = float(work[sl][inside].sum() * robot.timestep)
    else:  # the robot fell before the window
        distance, span_s, energy = 0.0, 0.0, 0.0
        rms, jrms = np.zeros(3), np.zeros(3)
    speed = distance / span_s if span_s > 0 else 0.0
    cot = energy / (robot.mass * GRAVITY * distance) if distance > 1e-6 else math.inf
    return RobotRun(
        params=robot.params,
        omega=omega if not callable(omega) else "schedule",
        body=body,
        seed=seed,
        t_end=float(t_end),
        window=wnd,
        gait=gait,
        phase_gait=phase_gait,
        fell=fell_at is not None,
        fell_at=fell_at,
        speed=float(speed),
        distance=distance,
        cost_of_transport=float(cot),
        mode_rms={m: float(v) for m, v in zip(MODES, rms, strict=True)},
        joint_rms={j: float(v) for j, v in zip(TRUNK_JOINTS, jrms, strict=True)},
        gains=robot.gains,
        time_scale=robot.time_scale,
        reach=robot.reach,
        feedback=robot.feedback,
        load_gain=robot.load_gain,
        trunk=robot.trunk,
        impose=robot.impose,
        mass=robot.mass,
        hip_height=robot.z0,
        touchdowns=td,
        liftoffs=lo,
        phase_touchdowns=phase_td,
        phase_liftoffs=phase_lo,
        trace_t=times,
        trace_omega=omegas,
        trace_x=xs,
        trace_contact=contact,
        trace_stance=stance[:nsteps],
        trace_load=loads[:nsteps],
        trace_work=work[:nsteps] * robot.timestep,
        status="non-finite" if failed_at is not None else "fell" if fell_at is not None else "ok",
        message=why
        if failed_at is not None
        else f"fell at t = {fell_at:.1f}"
        if fell_at is not None
        else f"ran to t = {t_end:g}",
    )
