"""The model's legs on a physical body: a MuJoCo quadruped driven by :class:`GaitController`.

The quadruped (``quadruped.xml``, package data) is free-floating, with a trunk
of two halves joined by compliant ``pitch`` and ``twist`` joints and a slung
mass on a compliant ``roll`` joint; four legs of a hip and a knee each end in
a foot with a touch sensor. The trunk joints' stiffness and damping follow
the preset's k and γ (:func:`trunk_gains`).

Two bodies drive the controller's feedback (:data:`BODIES`):

- ``model``: the model's own body modes (open loop); the robot only carries
  out the joint targets;
- ``physics``: the feedback comes from the simulated trunk: each step the
  heights of the four hips (from their mean, in units of the foot's lift)
  are the controller's ``body``.

With the model's body the legs have a reach reflex by default
(:meth:`Robot._reach`, ``reach=``): a stance foot that finds no load reaches
for the ground, each leg on its own phase and its own touch sensor.

Stance and swing for the gait analysis come from the feet's touch sensors
(MuJoCo's contacts), never from the controller's phases; the same classifier
labels them. Needs the ``robot`` extra (``pip install 'gaitmodes[robot]'``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from ..checks import MissingExtra, real, refuse, show
from ..control import DEFAULT_TIME_SCALE, GaitController
from ..gait import GaitSummary, analyse_events, gait_along
from ..hysteresis import Transition, find_transitions, loop_widths
from ..model import LEGS, MODES, ConfigError, Params, as_params
from ..result import IntegrationError

BODIES = ("physics", "model")
"""Where the controller's body feedback comes from."""

TRUNK_JOINTS = ("roll", "twist", "pitch")
"""The trunk's compliant joints, one per body mode P, T, B."""

JOINT_NAMES = tuple(f"{j}_{leg}" for leg in LEGS for j in ("hip", "knee"))
"""The leg joints in the controller's order: hip, knee of LF, RF, LH, RH."""

INSTALL = "pip install 'gaitmodes[robot]'  (in this repo: make install)"
"""The command that installs MuJoCo and Gymnasium."""

TRUNK_STIFFENING = 4.0
"""How many times stiffer the trunk joints are than one leg's load deflecting
them by the model's 1/k_X would make them (:func:`trunk_gains`)."""

GRAVITY = 9.81
"""m/s², as quadruped.xml has it."""

FOOT_HEIGHT = 0.016
"""The sole's depth below the ankle (m), as quadruped.xml has it."""

TOUCH_ON = 0.25
"""A foot touches down when its sensed normal force exceeds this share of its
quarter of the weight, and lifts off when it falls below half of that."""

REACH_RATE = 0.5
"""The reach reflex (``reach=True``): a leg whose phase says stance but whose
foot carries less than :data:`TOUCH_ON` of its share of the weight lowers
its foot target at this speed (m/s)..."""
REACH_MAX = 0.04
"""... by at most this much (m) ..."""
REACH_HOLD = 0.1
"""... and, once the foot is loaded again, lets the extension go with this
time constant (s) ..."""
REACH_RELEASE = 0.02
"""... or with this one (s) in swing ..."""
REACH_MIN = 1e-6
"""... and is zero below this (m)."""

TIME_SCALES = (0.005, 1.0)
"""The robot's time scale range (s per model unit): its 1 ms physics step is
one controller step of 0.001/τ model units, which the model's step limit and
the run's length bound."""

MAX_STEPS = 20_000_000
"""The most physics steps one run may take (about 20 min here)."""

FALL_HEIGHT = 0.5
"""The robot fell when the trunk's height is below this share of its
standing height, or it tilts more than :data:`FALL_TILT` rad."""
FALL_TILT = 1.0


def _mujoco() -> Any:
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        # Offscreen rendering without a display: EGL (Debian's libegl1,
        # libegl-mesa0). Set before MuJoCo is first imported.
        os.environ["MUJOCO_GL"] = "egl"
    try:
        import mujoco  # type: ignore[import-untyped]
    except ImportError:
        raise MissingExtra(f"MuJoCo is not installed: {INSTALL}") from None
    return mujoco


def model_path() -> str:
    """Path of the shipped MJCF file."""
    return str(resources.files(__package__).joinpath("quadruped.xml"))


@dataclass(frozen=True)
class TrunkGains:
    """The trunk joints' stiffness and damping, and what the rule took.

    Stiffness in N·m/rad and damping in N·m·s/rad for roll, twist and pitch;
    each joint's lever (m) and effective inertia (kg·m²); and the time scale
    (s per model unit) at which the joint alone rings at its mode's frequency.
    """

    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float]
    lever: tuple[float, float, float]
    inertia: tuple[float, float, float]
    matched_time_scale: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """Per joint name, its numbers."""
        return {
            j: {
                "stiffness": self.stiffness[x],
                "damping": self.damping[x],
                "lever": self.lever[x],
                "inertia": self.inertia[x],
                "matched_time_scale": self.matched_time_scale[x],
            }
            for x, j in enumerate(TRUNK_JOINTS)
        }


def trunk_gains(
    params: Params,
    *,
    weight: float,
    clearance: float,
    lever: Sequence[float],
    inertia: Sequence[float],
    stiffness_scale: float = 1.0,
    damping_scale: float = 1.0,
) -> TrunkGains:
    """The trunk joints' gains from the preset's k and γ (docs/robot.md).

    In the model, one leg lifted (sin θ = 1) pushes mode X with a unit force
    and deflects it by 1/k_X. On the robot a leg lifted takes its share W/4
    of the weight off its corner, a torque (W/4)·r_X about joint X, and one
    model unit of height is the foot's lift C, an angle C/r_X at the corner.
    So ``k_X · (W/4) · r_X² / C`` would deflect the joint by the model's
    1/k_X units for that load; the rule takes :data:`TRUNK_STIFFENING` times
    that,

        K_X = s_K · S · k_X · (W/4) · r_X² / C,   S = 4,

    because the model's body has no ground to strike: in a trot two lifted
    legs deflect the twist by 2/k_T = half a unit, and a robot's lifted
    corners sagging by half the foot's lift put its feet down mid-swing
    (docs/robot.md shows the runs at S = 1). The damping
    keeps the model's damping ratio γ_X / (2√k_X) at the joint's effective
    inertia I_X:

        D_X = s_D · γ_X · √(K_X · I_X / k_X).

    The joint then rings at √(K_X / I_X) rad/s, the model mode's frequency
    √k_X at a time scale of √(k_X I_X / K_X) s per model unit
    (``matched_time_scale``). ``s_K``, ``s_D`` (``stiffness_scale``,
    ``damping_scale``) are 1 unless a study varies them.
    """
    k = (params.k_P, params.k_T, params.k_B)
    g = (params.gamma_P, params.gamma_T, params.gamma_B)
    stiff = tuple(
        stiffness_scale * TRUNK_STIFFENING * kx * (weight / 4) * r * r / clearance
        for kx, r in zip(k, lever, strict=True)
    )
    damp = tuple(
        damping_scale * gx * math.sqrt(kk * i / kx)
        for gx, kk, i, kx in zip(g, stiff, inertia, k, strict=True)
    )
    matched = tuple(math.sqrt(kx * i / kk) for kx, i, kk in zip(k, inertia, stiff, strict=True))
    return TrunkGains(
        stiff,  # type: ignore[arg-type]
        damp,  # type: ignore[arg-type]
        tuple(float(r) for r in lever),  # type: ignore[arg-type]
        tuple(float(i) for i in inertia),  # type: ignore[arg-type]
        matched,  # type: ignore[arg-type]
    )


@dataclass
class RobotRun:
    """One run of the robot: gait from the feet's contacts and from the phases, and the physics."""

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
    mode_amplitude: dict[str, float]
    """RMS of the trunk's measured modes (model units, from the hip heights) in the window."""
    joint_amplitude: dict[str, float]
    """RMS of the trunk joints' angles (rad) in the window."""
    gains: TrunkGains
    time_scale: float
    reach: bool
    """Whether the legs' reach reflex was on."""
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

    def speed_between(self, t0: float, t1: float) -> float:
        """Mean forward speed (m/s) between two model times."""
        i0, i1 = np.searchsorted(self.trace_t, [t0, t1])
        i1 = min(i1, len(self.trace_t) - 1)
        if i1 <= i0:
            return math.nan
        dt = (self.trace_t[i1] - self.trace_t[i0]) * self.time_scale
        return float((self.trace_x[i1] - self.trace_x[i0]) / dt)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``gaitmodes robot run --json``."""
        g = self.gait
        return {
            "preset": self.params.label(),
            "omega": self.omega,
            "body": self.body,
            "seed": self.seed,
            "t_end": self.t_end,
            "window": list(self.window),
            "gait": g.gait,
            "sequence": g.sequence,
            "duty_factor": _clean(g.duty_factor),
            "phase_lag": _clean(g.phase_lag),
            "stride_period": _clean1(g.stride_period),
            "phase_gait": self.phase_gait.gait,
            "fell": self.fell,
            "fell_at": self.fell_at,
            "speed": self.speed,
            "distance": self.distance,
            "cost_of_transport": _clean1(self.cost_of_transport),
            "mode_amplitude": self.mode_amplitude,
            "joint_amplitude": self.joint_amplitude,
            "trunk": self.gains.to_dict(),
            "time_scale": self.time_scale,
            "reach": self.reach,
            "units": {
                "time": "model units (seconds = time_scale x model time)",
                "speed": "m/s",
                "stride_period": "model units",
            },
        }


def _clean1(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _clean(xs: Sequence[float]) -> list[float | None]:
    return [_clean1(float(x)) for x in xs]


class Robot:
    """The quadruped in MuJoCo with a :class:`GaitController` on its legs.

    ``step()`` advances one physics step (1 ms) and one controller step of
    ``timestep / time_scale`` model units.
    """

    def __init__(
        self,
        model: Params | str = "horse",
        omega: float = 1.5,
        *,
        body: str = "physics",
        seed: int = 0,
        method: str = "euler",
        time_scale: float = DEFAULT_TIME_SCALE,
        stiffness_scale: float = 1.0,
        damping_scale: float = 1.0,
        joints: dict[str, Any] | None = None,
        settle: float = 200.0,
        kp: float | None = None,
        kv: float | None = None,
        init: Any = "random",
        reach: bool | None = None,
        **overrides: Any,
    ) -> None:
        mj = _mujoco()
        self.settle = real("settle", settle, low=0, high=1e5, why="model time units")
        if body not in BODIES:
            raise refuse("body", body, " or ".join(BODIES))
        for name, v in (("stiffness_scale", stiffness_scale), ("damping_scale", damping_scale)):
            real(name, v, low=0, low_open=True, high=1e3)
        lo, hi = TIME_SCALES
        real("time_scale", time_scale, low=lo, high=hi, why="seconds per model unit")
        self.params = as_params(model, overrides)
        self.body = body
        if reach is not None and not isinstance(reach, bool):
            raise refuse("reach", reach, "True, False or None (None: on with the model's body)")
        self.reach = body == "model" if reach is None else reach
        self.mj = mj
        self.model = mj.MjModel.from_xml_path(model_path())
        self.data = mj.MjData(self.model)
        self.timestep = float(self.model.opt.timestep)
        joint_map = {"mode": "foot", **(joints or {})}
        if joint_map["mode"] == "torque":
            raise refuse(
                "joints mode", "torque", "position or foot (the robot's drives hold angles)"
            )
        self.controller = GaitController(
            self.params,
            omega,
            method=method,
            seed=seed,
            init=init,
            joints=joint_map,
            time_scale=time_scale,
        )
        if body == "physics" and not self.controller.takes_heights:
            raise refuse(
                "n",
                np.asarray(self.params.coupling).tolist(),
                "a coupling whose columns and the heave span the four legs "
                "(the physical body feeds back the four hips' heights)",
            )
        self.dt = self.controller.model_time(self.timestep)
        self.time_scale = float(time_scale)
        jm = self.controller.joint_map
        self.clearance = float(jm["clearance"])
        self.stance_height = float(jm["stance_height"])
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in JOINT_NAMES])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in JOINT_NAMES])
        self._trunk_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in TRUNK_JOINTS])
        self._trunk_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in TRUNK_JOINTS])
        self._hips = np.array([m.site(f"hip_{leg}").id for leg in LEGS])
        self._ankles = np.array([m.jnt_qposadr[m.joint(f"ankle_{leg}").id] for leg in LEGS])
        # Each passive ankle's spring rests where its foot is flat at
        # mid-stance: the shin's angle there, negated.
        mid = self.controller.targets(np.full(4, 1.5 * np.pi))
        m.qpos_spring[self._ankles] = -(mid[:, 0] - mid[:, 1])
        self._pelvis = m.body("pelvis").id
        self.mass = float(mj.mj_getTotalmass(m))
        self._pose()
        inertia = self._joint_inertia()
        self.gains = trunk_gains(
            self.params,
            weight=self.mass * GRAVITY,
            clearance=self.clearance,
            lever=self._levers(),
            inertia=inertia,
            stiffness_scale=stiffness_scale,
            damping_scale=damping_scale,
        )
        for j, dof in enumerate(self._trunk_v):
            jid = m.dof_jntid[dof]
            m.jnt_stiffness[jid] = self.gains.stiffness[j]
            m.dof_damping[dof] = self.gains.damping[j]
        for name, gain, unit in (("kp", kp, "N·m/rad"), ("kv", kv, "N·m·s/rad")):
            if gain is not None:
                real(name, gain, low=0, high=1e4, why=unit)
        if kp is not None:
            m.actuator_gainprm[:, 0] = kp
            m.actuator_biasprm[:, 1] = -kp
        if kv is not None:
            m.actuator_biasprm[:, 2] = -kv
        self.kp = float(m.actuator_gainprm[0, 0])
        self.kv = float(-m.actuator_biasprm[0, 2])
        self._touch_on = TOUCH_ON * self.mass * GRAVITY / 4
        self.reset()

    def _levers(self) -> list[float]:
        """Each trunk joint's lever to the hips.

        The hips' distance from the roll and twist axes (sideways) and from
        the pitch axis (lengthways).
        """
        m = self.model
        hips = np.array([m.site_pos[h] for h in self._hips])
        pitch_x = float(m.body("chest").pos[0])
        side = float(np.mean(np.abs(hips[:, 1])))
        along = float(np.mean(np.abs(hips[:, 0] - pitch_x)))
        return [side, side, along]

    def _joint_inertia(self) -> list[float]:
        mj, m, d = self.mj, self.model, self.data
        mj.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, full)
        # The inertia a torque on the joint meets when every other degree of
        # freedom is free: 1 / (M⁻¹)_jj.
        inv = np.linalg.inv(full)
        return [float(1.0 / inv[v, v]) for v in self._trunk_v]

    def _pose(self) -> None:
        """Stand the robot on its feet at the controller's first targets."""
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qvel[:] = 0.0
        d.qpos[2] = self.stance_height + FOOT_HEIGHT
        targets = self.controller.targets().reshape(-1)
        d.qpos[self._qadr] = targets
        d.ctrl[:] = targets
        d.qpos[self._ankles] = self.model.qpos_spring[self._ankles]

    def reset(self, seed: int | None = None) -> None:
        """Back to t = 0, standing, with the controller reset.

        ``seed`` sets its start and noise. The controller then runs open loop
        for :attr:`settle` model time units, so that the legs start in the
        model's gait rather than from random phases.
        """
        self.mj.mj_resetData(self.model, self.data)
        self.controller.reset(seed=seed)
        for _ in range(round(self.settle / self.dt)):
            self.controller.step(self.dt)
        self._pose()
        self.mj.mj_forward(self.model, self.data)
        self.t = 0.0
        # The controller's time when the robot starts (its events are shifted by it).
        self.t_offset = self.controller.t
        self.in_contact = np.zeros(4, dtype=bool)
        self.extension = np.zeros(4)
        """Each foot's reach (m, :data:`REACH_RATE`)."""
        self.z0 = float(self.data.xpos[self._pelvis][2])

    def heights(self) -> np.ndarray:
        """The hips' heights from their mean, in model units (the foot's lift = 1)."""
        return relative_heights(self.data.site_xpos[self._hips, 2], self.clearance)

    def step(self, omega: float | None = None) -> tuple[Any, np.ndarray, np.ndarray]:
        """One physics step: the controller's output, the touch forces, the actuators' power (W)."""
        body = self.heights() if self.body == "physics" else None
        out = self.controller.step(self.dt, omega, body)
        d = self.data
        joints = self._reach(out.stance, out.joints) if self.reach else out.joints
        d.ctrl[:] = joints.reshape(-1)
        self.mj.mj_step(self.model, d)
        self.t += self.dt
        power = d.actuator_force * d.qvel[self._vadr]
        return out, d.sensordata[:4].copy(), power

    def _reach(self, stance: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """The joint targets with each foot lowered by its reach.

        A local reflex, each leg on its own phase and its own touch sensor
        (no signal passes between legs): a stance foot that is not loaded
        reaches down (:data:`REACH_RATE`, up to :data:`REACH_MAX`), a loaded
        one lets the extension go in :data:`REACH_HOLD`, a swinging one in
        :data:`REACH_RELEASE`.
        """
        h, on = self.timestep, self._touch_on
        touch, ext, c = self.data.sensordata, self.extension, self.controller
        out = joints
        for i in range(4):  # four legs: plain floats are faster than arrays here
            e = float(ext[i])
            if not stance[i]:
                e -= h * e / REACH_RELEASE
            elif touch[i] < on:
                e = min(e + h * REACH_RATE, REACH_MAX)
            else:
                e -= h * e / REACH_HOLD
            if e < REACH_MIN:
                e = 0.0
            ext[i] = e
            if e > 0.0:
                if out is joints:
                    out = joints.copy()
                x, z = c.forward_kinematics(joints[i, 0], joints[i, 1])
                out[i] = c.inverse_kinematics(i, x, z - e)
        return out

    def seconds(self, t: float) -> float:
        """Robot seconds of a model time."""
        return self.controller.seconds(t)

    def tilt(self) -> float:
        """The pelvis's tilt from upright (rad)."""
        zz = float(self.data.xmat[self._pelvis][8])
        return math.acos(max(-1.0, min(1.0, zz)))

    def fallen(self) -> bool:
        """Whether the trunk is too low or tilted (:data:`FALL_HEIGHT`, :data:`FALL_TILT`)."""
        z = float(self.data.xpos[self._pelvis][2])
        return z < FALL_HEIGHT * self.z0 or self.tilt() > FALL_TILT


DEBOUNCE = 0.1
"""Contact changes shorter than this share of the stride 2π/ω are bounces:
a gap in a contact that short is filled, then a contact that short is dropped."""


def _runs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, end (exclusive) and value of each run of equal flags."""
    edges = np.flatnonzero(np.diff(x.astype(np.int8))) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(x)]))
    return starts, ends, x[starts]


def _debounce(x: np.ndarray, t: np.ndarray, span: np.ndarray) -> np.ndarray:
    """``x`` with gaps, then contacts, shorter than ``span`` (per sample) removed."""
    y = x.copy()
    for value in (False, True):
        starts, ends, vals = _runs(y)
        for a, b, v in zip(starts, ends, vals, strict=True):
            inner = a > 0 and b < len(y)
            if v == value and inner and t[b - 1] - t[a] < span[a]:
                y[a:b] = not value
    return y


def debounced(times: np.ndarray, flags: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Contact flags (n, 4), one row per physics step, with bounces removed.

    A gap in a contact shorter than :data:`DEBOUNCE` of the stride 2π/ω is
    filled, then a contact that short is dropped.
    """
    t = np.asarray(times)
    span = DEBOUNCE * 2 * np.pi / np.maximum(np.abs(np.asarray(omega)), 0.2)
    f = np.asarray(flags, dtype=bool)
    out = np.empty(f.shape, dtype=bool)
    for i in range(f.shape[1]):
        out[:, i] = _debounce(f[:, i], t, span)
    return out


def _edges(times: np.ndarray, contact: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    t = np.asarray(times)
    td, lo = [], []
    for i in range(contact.shape[1]):
        dx = np.diff(contact[:, i].astype(np.int8))
        td.append(t[1:][dx == 1])
        lo.append(t[1:][dx == -1])
    return td, lo


def contact_events(
    times: np.ndarray, flags: np.ndarray, omega: np.ndarray
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Touchdown and lift-off times of each leg from its contact flags (:func:`debounced`)."""
    return _edges(times, debounced(times, flags, omega))


def footfall_figure(r: RobotRun, span: float = 30.0) -> Any:
    """The last ``span`` model units of a run, as footfalls.

    The feet's contacts (MuJoCo) above, the controller's phases below.
    """
    from ..plot import _pyplot, footfall_axes

    plt = _pyplot()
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
    progress: Callable[[float], None] | None = None,
    stop_when_fallen: bool = True,
    settle: float = 200.0,
    kp: float | None = None,
    kv: float | None = None,
    init: Any = "random",
    reach: bool | None = None,
    **overrides: Any,
) -> RobotRun:
    """Run the robot for ``t_end`` model time units; analyse the last ``window``.

    ``omega`` is a constant or a function of model time (a sweep). The gait is
    classified from the feet's contacts in ``[t_end − window, t_end]``
    (default: the second half), with the controller's phases classified in
    the same window beside it. ``video`` writes the last ``video_seconds`` of
    robot time (``.gif`` or ``.mp4``) from an offscreen camera. ``reach``
    switches the legs' reach reflex (:meth:`Robot._reach`); None, the
    default, has it with the model's body and not with the physical one.
    """
    t_end = real("t_end", t_end, low=0, low_open=True, high=1e6, why="model time units")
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
    writer = _VideoWriter(robot, video, fps, video_seconds) if video is not None else None
    t0 = t_end - win
    # Everything the run reports is traced a row per physics step and
    # reduced once at the end.
    times, omegas, xs, work = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    flags = np.zeros((n, 4), dtype=bool)
    stance = np.zeros((n, 4), dtype=bool)
    ph_td, ph_lo = np.full((n, 4), np.nan), np.full((n, 4), np.nan)
    hip_z, trunk_q = np.empty((n, 4)), np.empty((n, 3))
    fell_at: float | None = None
    contact = np.zeros(4, dtype=bool)
    on, off = robot._touch_on, 0.5 * robot._touch_on
    d, pel = robot.data, robot._pelvis
    nsteps = n
    for k in range(n):
        w = w_of((k + 1) * robot.dt)
        out, touch, power = robot.step(w)
        contact = np.where(contact, touch > off, touch > on)
        times[k], omegas[k], xs[k] = robot.t, w, d.xpos[pel][0]
        work[k] = np.clip(power, 0.0, None).sum()
        flags[k], stance[k] = contact, out.stance
        ph_td[k], ph_lo[k] = out.touchdown, out.liftoff
        hip_z[k], trunk_q[k] = d.site_xpos[robot._hips, 2], d.qpos[robot._trunk_q]
        if writer is not None:
            writer.frame(robot.t, t_end)
        if progress is not None and k % 2000 == 0:
            progress(robot.t)
        if out.failed:
            raise IntegrationError(
                f"the controller's state went non-finite at t = {robot.t:.3f}; "
                "a smaller time step (a larger --time-scale) may help"
            )
        if robot.fallen():
            fell_at = robot.t
            if stop_when_fallen:
                nsteps = k + 1
                break
    if writer is not None:
        writer.close()
    sl = slice(0, nsteps)
    times, flags, omegas, xs = times[sl], flags[sl], omegas[sl], xs[sl]
    contact = debounced(times, flags, omegas)
    td, lo = _edges(times, contact)
    phase_td = [c[~np.isnan(c)] - robot.t_offset for c in ph_td[sl].T]
    phase_lo = [c[~np.isnan(c)] - robot.t_offset for c in ph_lo[sl].T]
    t_last = float(times[-1])
    wnd = (min(t0, t_last), t_last)
    gait = analyse_events(td, lo, wnd)
    phase_gait = analyse_events(phase_td, phase_lo, wnd)
    inside = times >= t0
    if inside.any():
        first = int(np.argmax(inside))
        distance = float(xs[-1] - xs[first])
        span_s = robot.seconds(t_last - float(times[first]))
        mu = relative_heights(hip_z[sl][inside], robot.clearance) @ _modes_of(robot.params).T
        rms = np.sqrt(np.mean(mu * mu, axis=0))
        jrms = np.sqrt(np.mean(trunk_q[sl][inside] ** 2, axis=0))
        energy = float(work[sl][inside].sum()) * robot.timestep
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
        mode_amplitude={m: float(v) for m, v in zip(MODES, rms, strict=True)},
        joint_amplitude={j: float(v) for j, v in zip(TRUNK_JOINTS, jrms, strict=True)},
        gains=robot.gains,
        time_scale=robot.time_scale,
        reach=robot.reach,
        touchdowns=td,
        liftoffs=lo,
        phase_touchdowns=phase_td,
        phase_liftoffs=phase_lo,
        trace_t=times,
        trace_omega=omegas,
        trace_x=xs,
        trace_contact=contact,
        trace_stance=stance[:nsteps],
    )


def relative_heights(z: np.ndarray, clearance: float) -> np.ndarray:
    """Hip heights (…, 4) in m as the controller's body: from their mean, over the clearance."""
    return (z - z.mean(axis=-1, keepdims=True)) / clearance


def _modes_of(params: Params) -> np.ndarray:
    """The (3, 4) map from four heights to the modes: the least-squares fit of ``n μ``."""
    return np.linalg.pinv(np.asarray(params.coupling, dtype=float))


class _VideoWriter:
    """Frames of the last ``seconds`` of robot time from the side camera."""

    def __init__(self, robot: Robot, path: Any, fps: int, seconds: float) -> None:
        self.robot, self.path, self.fps, self.seconds = robot, str(path), fps, seconds
        if not self.path.endswith((".gif", ".mp4")):
            raise refuse("video", self.path, "a path ending in .gif or .mp4")
        self.frames: list[np.ndarray] = []
        self.renderer: Any = None
        self.next_t = 0.0

    def frame(self, t: float, t_end: float) -> None:
        r = self.robot
        start = t_end - r.controller.model_time(self.seconds)
        if t < start or t < self.next_t:
            return
        if self.renderer is None:
            try:
                self.renderer = r.mj.Renderer(r.model, 240, 320)
            except Exception as exc:
                raise MissingExtra(
                    f"offscreen rendering is not available ({show(str(exc))}): apt-get install "
                    "libegl1 libegl-mesa0 and set MUJOCO_GL=egl (or osmesa), or leave out --video"
                ) from None
        self.next_t = max(t, start) + r.controller.model_time(1.0 / self.fps)
        self.renderer.update_scene(r.data, camera="side")
        self.frames.append(self.renderer.render().copy())

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
        write_video(self.frames, self.path, self.fps)


def write_video(frames: list[np.ndarray], path: str, fps: int) -> None:
    """Write frames as a GIF (Pillow) or an MP4 (imageio with ffmpeg)."""
    if path.endswith(".gif"):
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        if not imgs:
            raise ConfigError("video: no frames (the run was shorter than one frame)")
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return
    try:
        import imageio.v3 as iio  # type: ignore[import-not-found]
    except ImportError:
        raise MissingExtra(
            "writing .mp4 needs imageio with ffmpeg: pip install imageio imageio-ffmpeg "
            "(or write a .gif)"
        ) from None
    iio.imwrite(path, np.stack(frames), fps=fps)


@dataclass
class RobotSweep:
    """ω ramped up and back down on the robot: windowed gaits from the contacts."""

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

    def widths(self) -> list[dict[str, Any]]:
        """Hysteresis loops: an up transition A→B paired with a down transition B→A."""
        return loop_widths(self.transitions)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``gaitmodes robot sweep --json`` (keys as ``gaitmodes hysteresis``)."""
        r = self.run
        return {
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
                    "direction": "up" if t <= self.t_turn else "down",
                    "gait": g,
                    "phase_gait": pg,
                    "speed": float(v),
                }
                for t, w, g, pg, v in zip(
                    self.t_mid,
                    self.omega_mid,
                    self.labels,
                    self.phase_labels,
                    self.speed,
                    strict=True,
                )
            ],
            "trunk": r.gains.to_dict(),
            "time_scale": r.time_scale,
            "reach": r.reach,
        }


def sweep(
    model: Params | str = "horse",
    *,
    omega_from: float = 0.4,
    omega_to: float = 3.0,
    rate: float = 0.005,
    body: str = "physics",
    seed: int = 0,
    width: float = 40.0,
    step: float = 20.0,
    progress: Callable[[float], None] | None = None,
    **kwargs: Any,
) -> RobotSweep:
    """Ramp ω up and back down on the robot and find its transitions.

    ω goes from ``omega_from`` to ``omega_to`` and back at ``rate`` (per model
    time unit). Windows of ``width`` every ``step`` are labelled from the
    feet's contacts, and the transitions found as :func:`gaitmodes.hysteresis`
    finds them (:func:`~gaitmodes.hysteresis.find_transitions`).
    """
    for name, v, lo, hi in (
        ("omega_from", omega_from, 0.0, 20.0),
        ("omega_to", omega_to, 0.0, 20.0),
        ("rate", rate, 1e-5, 1.0),
        ("width", width, 1.0, 1e4),
        ("step", step, 0.1, 1e4),
    ):
        real(name, v, low=lo, high=hi)
    if omega_to == omega_from:
        raise refuse("omega_to", omega_to, f"a value other than omega_from = {omega_from}")
    half = abs(omega_to - omega_from) / rate
    t_end = 2 * half
    if t_end > 1e6:
        raise refuse(
            "rate",
            rate,
            f"at least {2 * abs(omega_to - omega_from) / 1e6:g} "
            "(the run would be longer than 1e6 model units)",
        )
    slope = (omega_to - omega_from) / half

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
    return RobotSweep(
        run=r,
        t_turn=half,
        t_mid=t_mid,
        omega_mid=omega_mid,
        labels=labels,
        phase_labels=phase_labels,
        speed=speed,
        transitions=find_transitions(t_mid, omega_mid, labels, half),
        phase_transitions=find_transitions(t_mid, omega_mid, phase_labels, half),
    )
