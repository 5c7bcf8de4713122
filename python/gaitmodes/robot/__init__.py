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

from ..checks import MissingExtra
from .body import (
    BODIES,
    DEFAULT_FEEDBACK,
    FALL_HEIGHT,
    FALL_TILT,
    FEEDBACKS,
    FOOT_HEIGHT,
    GRAVITY,
    INSTALL,
    JOINT_NAMES,
    REACH_HOLD,
    REACH_MAX,
    REACH_MIN,
    REACH_RATE,
    REACH_RELEASE,
    TIME_SCALES,
    TOUCH_ON,
    TRUNKS,
    Robot,
    imposed_phases,
    mjcf,
    model_path,
    modes_of,
    mujoco_module,
    relative_heights,
)
from .contacts import DEBOUNCE, OFF_SHARE, contact_events, contact_flags, debounced, edges, switch
from .ramps import RobotRamp, ramp, sweep
from .runs import MAX_STEPS, RobotRun, footfall_figure, run
from .trunk import TRUNK_JOINTS, TRUNK_STIFFENING, TrunkGains, trunk_gains
from .video import VideoWriter, slow_motion, write_video

__all__ = [
    "BODIES",
    "DEBOUNCE",
    "DEFAULT_FEEDBACK",
    "FALL_HEIGHT",
    "FALL_TILT",
    "FEEDBACKS",
    "FOOT_HEIGHT",
    "GRAVITY",
    "INSTALL",
    "JOINT_NAMES",
    "MAX_STEPS",
    "OFF_SHARE",
    "REACH_HOLD",
    "REACH_MAX",
    "REACH_MIN",
    "REACH_RATE",
    "REACH_RELEASE",
    "TIME_SCALES",
    "TOUCH_ON",
    "TRUNKS",
    "TRUNK_JOINTS",
    "TRUNK_STIFFENING",
    "MissingExtra",
    "Robot",
    "RobotRamp",
    "RobotRun",
    "TrunkGains",
    "VideoWriter",
    "contact_events",
    "contact_flags",
    "debounced",
    "edges",
    "footfall_figure",
    "imposed_phases",
    "mjcf",
    "model_path",
    "modes_of",
    "mujoco_module",
    "ramp",
    "relative_heights",
    "run",
    "slow_motion",
    "sweep",
    "switch",
    "trunk_gains",
    "write_video",
]


def __getattr__(name: str) -> object:
    if name == "RobotSweep":
        from ..errors import warn_deprecated

        warn_deprecated("gaitmodes.robot.RobotSweep", "gaitmodes.robot.RobotRamp")
        return RobotRamp
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
