"""The quadruped's body in MuJoCo, with a :class:`~gaitmodes.GaitController` on its legs."""

from __future__ import annotations

import math
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import MissingExtra, real, refuse
from ..control import DEFAULT_TIME_SCALE, LOAD_GAIN_MAX, GaitController
from ..gait import GAIT_PATTERNS
from ..model import LEGS, Params, as_params
from .trunk import TRUNK_JOINTS, trunk_gains

BODIES = ("physics", "model")
"""Where the controller's body feedback comes from."""
FEEDBACKS = ("load", "height")
"""What the physical body feeds back as N_i (``body="physics"``): each foot's
vertical load, or the hips' heights."""
DEFAULT_FEEDBACK = "load"
"""The physical body's feedback unless one is named (docs/robot.md says why)."""
TRUNKS = ("compliant", "rigid")
"""The trunk's joints: compliant (stiffness and damping from k and γ) or
locked (each held at zero by an equality constraint)."""
JOINT_NAMES = tuple(f"{j}_{leg}" for leg in LEGS for j in ("hip", "knee"))
"""The leg joints in the controller's order: hip, knee of LF, RF, LH, RH."""

INSTALL = "pip install 'gaitmodes[robot]'  (in this repo: make install)"
"""The command that installs MuJoCo and Gymnasium."""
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
FALL_HEIGHT = 0.5
"""The robot fell when the trunk's height is below this share of its
standing height, or it tilts more than :data:`FALL_TILT` rad."""
FALL_TILT = 1.0
"""The tilt (rad) of the trunk past which the robot fell (see :data:`FALL_HEIGHT`)."""


def mujoco_module() -> Any:
    """MuJoCo, imported (EGL for offscreen rendering where there is no display)."""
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


RIGID_SOLREF = "0.002 1"
"""The locking constraints' time constant (s, twice the physics step, MuJoCo's
stiffest) and damping ratio."""


def mjcf(trunk: str = "compliant") -> str:
    """The quadruped's MJCF text; ``trunk="rigid"`` locks the trunk's joints.

    Each of :data:`TRUNK_JOINTS` is then held at zero by a joint equality
    constraint, so that the legs and masses are the same and only the
    trunk's compliance is gone.
    """
    import xml.etree.ElementTree as ET

    text = Path(model_path()).read_text()
    if trunk == "compliant":
        return text
    if trunk != "rigid":
        raise refuse("trunk", trunk, " or ".join(TRUNKS))
    root = ET.fromstring(text)
    eq = root.find("equality")
    if eq is None:
        eq = ET.SubElement(root, "equality")
    for j in TRUNK_JOINTS:
        ET.SubElement(
            eq, "joint", name=f"lock_{j}", joint1=j, polycoef="0 0 0 0 0", solref=RIGID_SOLREF
        )
    return ET.tostring(root, encoding="unicode")


def imposed_phases(gait: str) -> np.ndarray:
    """The legs' starting phases for an imposed gait.

    LF at 3π/2 (mid-stance), each other leg behind it by its lag of
    :data:`~gaitmodes.gait.GAIT_PATTERNS`.
    """
    lags = np.asarray(GAIT_PATTERNS[gait], dtype=float)
    return 1.5 * np.pi - 2 * np.pi * lags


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
        feedback: str | None = None,
        load_gain: float = 1.0,
        trunk: str = "compliant",
        impose: str | None = None,
        **overrides: Any,
    ) -> None:
        mj = mujoco_module()
        if feedback is not None and feedback not in FEEDBACKS:
            raise refuse("feedback", feedback, " or ".join(FEEDBACKS))
        if feedback is not None and body != "physics":
            raise refuse(
                "feedback", feedback, "None with the model's body (it feeds its own modes)"
            )
        if trunk not in TRUNKS:
            raise refuse("trunk", trunk, " or ".join(TRUNKS))
        if impose is not None and impose not in GAIT_PATTERNS:
            raise refuse("impose", impose, "None or one of " + ", ".join(GAIT_PATTERNS))
        self.load_gain = real("load_gain", load_gain, low=0, high=LOAD_GAIN_MAX)
        self.feedback = (feedback or DEFAULT_FEEDBACK) if body == "physics" else None
        self.trunk = trunk
        self.impose = impose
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
        self.model = mj.MjModel.from_xml_string(mjcf(trunk))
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
            init=init if impose is None else imposed_phases(impose),
            joints=joint_map,
            time_scale=time_scale,
            load_gain=load_gain,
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
        self.leg_dofs = np.array([m.jnt_dofadr[m.joint(n).id] for n in JOINT_NAMES])
        """The leg joints' velocity addresses (``qvel``), in :data:`JOINT_NAMES`' order."""
        self.trunk_qpos = np.array([m.jnt_qposadr[m.joint(n).id] for n in TRUNK_JOINTS])
        """The trunk joints' position addresses (``qpos``), in :data:`TRUNK_JOINTS`' order."""
        self._trunk_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in TRUNK_JOINTS])
        self.hips = np.array([m.site(f"hip_{leg}").id for leg in LEGS])
        """The hips' site ids, legs LF, RF, LH, RH."""
        self._ankles = np.array([m.jnt_qposadr[m.joint(f"ankle_{leg}").id] for leg in LEGS])
        # Each passive ankle's spring rests where its foot is flat at
        # mid-stance: the shin's angle there, negated.
        mid = self.controller.targets(np.full(4, 1.5 * np.pi))
        m.qpos_spring[self._ankles] = -(mid[:, 0] - mid[:, 1])
        self.pelvis = m.body("pelvis").id
        """The trunk's hind half (it carries the free joint)."""
        self._foot_of = np.full(m.ngeom, -1, dtype=int)
        """Each geom's leg (−1: not a foot)."""
        for i, leg in enumerate(LEGS):
            self._foot_of[m.geom(f"foot_{leg}").id] = i
        self._foot_list: list[int] = self._foot_of.tolist()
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
        self._f6 = np.zeros(6)
        self._free = np.full(4, self.params.g)
        """Heights that make every N_i zero: each leg runs at ω (an imposed gait)."""
        self.share = self.mass * GRAVITY / 4
        """Each leg's static share of the weight W/4 (N)."""
        self.touch_on = TOUCH_ON * self.share
        """The touch force (N) at which a foot touches down (half of it: lifts off)."""
        self.reset()

    def _levers(self) -> list[float]:
        """Each trunk joint's lever to the hips.

        The hips' distance from the roll and twist axes (sideways) and from
        the pitch axis (lengthways).
        """
        m = self.model
        hips = np.array([m.site_pos[h] for h in self.hips])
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
        free = self._free if self.impose is not None else None
        for _ in range(round(self.settle / self.dt)):
            self.controller.step(self.dt, None, free)
        self._pose()
        self.mj.mj_forward(self.model, self.data)
        self.loads = self.foot_loads()
        """The vertical force under each foot (N) now (:meth:`foot_loads`, once a step)."""
        self.t = 0.0
        # The controller's time when the robot starts (its events are shifted by it).
        self.t_offset = self.controller.t
        self.in_contact = np.zeros(4, dtype=bool)
        self.extension = np.zeros(4)
        """Each foot's reach (m, :data:`REACH_RATE`)."""
        self.z0 = float(self.data.xpos[self.pelvis][2])

    def heights(self) -> np.ndarray:
        """The hips' heights from their mean, in model units (the foot's lift = 1)."""
        return relative_heights(self.data.site_xpos[self.hips, 2], self.clearance)

    def foot_loads(self) -> np.ndarray:
        """The vertical contact force under each foot (N; LF, RF, LH, RH), upward positive.

        For each of MuJoCo's contacts that involves a foot's geom,
        ``mj_contactForce`` gives the force in the contact's frame (normal,
        then the two tangential directions); the frame's rows turn it into
        the world's, and its vertical part, with the sign of the force the
        floor exerts on the foot, is summed over the foot's contacts. No
        filtering: the value of the last physics step.
        """
        mj, m, d = self.mj, self.model, self.data
        out = [0.0, 0.0, 0.0, 0.0]
        if d.ncon:
            con = d.contact
            # Each contact's geoms, and the vertical components of its frame's
            # rows (normal, then the two tangents): plain floats, a few a step.
            vertical = con.frame[:, 2::3].tolist()
            foot, f6 = self._foot_list, self._f6
            for c, (g1, g2) in enumerate(con.geom.tolist()):
                # The force is what geom1 exerts on geom2: on a foot that is geom1, its opposite.
                leg, sign = foot[g2], 1.0
                if leg < 0:
                    leg, sign = foot[g1], -1.0
                    if leg < 0:
                        continue
                mj.mj_contactForce(m, d, c, f6)
                fn, t1, t2 = f6[:3].tolist()
                nz, t1z, t2z = vertical[c]
                out[leg] += sign * (fn * nz + t1 * t1z + t2 * t2z)
        return np.array(out)

    def feedback_body(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """What the controller is fed this step: ``(body, loads)`` (one of them or neither)."""
        if self.impose is not None:
            return self._free, None
        if self.body == "model":
            return None, None
        if self.feedback == "load":
            return None, self.loads / self.share
        return self.heights(), None

    def step(self, omega: float | None = None) -> tuple[Any, np.ndarray, np.ndarray]:
        """One physics step: the controller's output, the touch forces, the actuators' power (W)."""
        body, loads = self.feedback_body()
        out = self.controller.step(self.dt, omega, body, loads=loads)
        d = self.data
        joints = self._reach(out.stance, out.joints) if self.reach else out.joints
        d.ctrl[:] = joints.reshape(-1)
        self.mj.mj_step(self.model, d)
        self.loads = self.foot_loads()
        self.t += self.dt
        # Force and velocity of the same instant: both from the step's
        # forward pass (qvel is already the next step's).
        power = d.actuator_force * d.actuator_velocity
        return out, d.sensordata[:4].copy(), power

    def _reach(self, stance: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """The joint targets with each foot lowered by its reach.

        A local reflex, each leg on its own phase and its own touch sensor
        (no signal passes between legs): a stance foot that is not loaded
        reaches down (:data:`REACH_RATE`, up to :data:`REACH_MAX`), a loaded
        one lets the extension go in :data:`REACH_HOLD`, a swinging one in
        :data:`REACH_RELEASE`.
        """
        h, on = self.timestep, self.touch_on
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
        zz = float(self.data.xmat[self.pelvis][8])
        return math.acos(max(-1.0, min(1.0, zz)))

    def fallen(self) -> bool:
        """Whether the trunk is too low or tilted (:data:`FALL_HEIGHT`, :data:`FALL_TILT`)."""
        z = float(self.data.xpos[self.pelvis][2])
        return z < FALL_HEIGHT * self.z0 or self.tilt() > FALL_TILT


def relative_heights(z: np.ndarray, clearance: float) -> np.ndarray:
    """Hip heights (…, 4) in m as the controller's body: from their mean, over the clearance."""
    return (z - z.mean(axis=-1, keepdims=True)) / clearance


def modes_of(params: Params) -> np.ndarray:
    """The (3, 4) map from four heights to the modes: the least-squares fit of ``n μ``."""
    return np.linalg.pinv(np.asarray(params.coupling, dtype=float))
