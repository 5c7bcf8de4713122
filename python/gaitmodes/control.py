"""A gait controller for a legged robot: the model stepped once a control tick.

:class:`GaitController` advances the model one step per call on the engine's
own kernel (a Rust stepper behind the binding), so that open loop at a
constant ω it gives the bits of :func:`gaitmodes.simulate` for every method.
Closed loop, the body feedback comes from the robot: pass ``body=`` the three
measured mode deflections (μ_P roll, μ_T twist, μ_B pitch) or the height
offset at each shoulder and hip, in model units; the model's own μ equations
are then not integrated (the measured values are held over the step, for
every method). Each step maps the leg phases to joint commands
(:data:`JOINT_MODES`): angle targets, foot targets through inverse
kinematics, or PD torques from measured joints.

Units: time and ω are the model's. A robot converts with one time scale
(:attr:`GaitController.time_scale`, seconds per model time unit): a control
tick of ``h`` seconds is ``dt = h / time_scale``, and ω rad per model unit is
``ω / time_scale`` rad/s. Heights are in model units of leg height: one unit
is the foot's lift at mid-swing (the joint map's ``clearance``, in metres),
since the model's leg height is ``sin θ``. See docs/control.md.

>>> import gaitmodes
>>> c = gaitmodes.GaitController("horse", omega=1.5, seed=1)
>>> out = c.step(0.01)
>>> out.joints.shape, round(out.t, 2)
((4, 2), 0.01)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _engine
from .checks import count, real, refuse
from .model import ConfigError, Params, as_params
from .simulation import initial_state
from .state import RunState

ControllerOutput = _engine.ControllerOutput
"""What a step gives: ``t``, ``omega``, ``phase`` (4, wrapped), ``phase_unwrapped``,
``stance`` (4 bools), ``touchdown`` / ``liftoff`` (4 times within the step, NaN
for none), ``mu`` / ``dmu`` (3), ``joints`` (4, 2: hip and knee targets, rad),
``feet`` (4, 2: foot target forward and up below the hip, m), ``torques``
(4, 2 N·m in torque mode with measured joints, else None) and ``failed``."""

JOINT_MODES: tuple[str, ...] = tuple(_engine.JOINT_MODES)
"""How phases become joint commands: ``position``, ``foot``, ``torque``."""

JOINT_MAP_KEYS: tuple[str, ...] = tuple(_engine.JOINT_MAP_KEYS)
"""The joint map's settings (``mode`` and the numbers of docs/control.md)."""

DEFAULT_TIME_SCALE = 0.05
"""Seconds of robot time per model time unit (ω = 1.5 rad per unit is then
30 rad/s, a 4.8 Hz stride); the shipped quadruped's trunk rings at the
model's mode frequencies near this scale (docs/robot.md)."""

LOAD_GAIN_MAX = 10.0
"""The largest load gain ``s`` (:func:`load_feedback`)."""


def load_feedback(g: float, loads: Sequence[float] | np.ndarray, gain: float = 1.0) -> np.ndarray:
    """The four heights that make the model feel each foot's load.

    ``loads`` are the vertical forces under the feet as shares of each
    leg's static quarter of the weight (``F_i / (W/4)``). The engine feeds
    heights back as ``N_i = −g + h_i``, so ``h_i = g · (1 − s · load_i)``
    gives ``N_i = −g · s · F_i / (W/4)``: a leg carrying its static share
    feels the model's standing ``−g`` (at ``s = 1``), a foot in the air
    ``N_i = 0``, and a leg taking more than its share a lower ``N_i``.

    >>> load_feedback(0.5, [1.0, 0.0, 2.0, 1.0]).tolist()
    [0.0, 0.5, -0.5, 0.0]
    """
    return np.array(_load_heights(g, loads, gain))


def _load_heights(g: float, loads: Sequence[float] | np.ndarray, gain: float) -> list[float]:
    """:func:`load_feedback` as plain floats (a control tick's path: no small-array NumPy)."""
    if isinstance(loads, np.ndarray):
        if loads.shape != (4,):
            raise ConfigError(
                f"loads: shape {loads.shape} not allowed; give 4 numbers (LF, RF, LH, RH)"
            )
        xs = loads.tolist()
    else:
        try:
            xs = [float(v) for v in loads]
        except (TypeError, ValueError):
            raise refuse("loads", loads, "4 finite numbers (LF, RF, LH, RH)") from None
        if len(xs) != 4:
            raise ConfigError(f"loads: {len(xs)} numbers not allowed; give 4 (LF, RF, LH, RH)")
    for v in xs:
        if not math.isfinite(v):
            raise refuse("loads", v, "finite numbers")
    return [g * (1.0 - gain * v) for v in xs]


class GaitController:
    """The model as a robot's gait controller, stepped once a tick.

    Parameters
    ----------
    model, **overrides
        A preset name or :class:`~gaitmodes.Params`, with parameter overrides.
    omega
        ω until a step changes it.
    method
        ``euler``, ``heun`` or ``rk4``.
    seed, init, trajectory_id
        As :func:`gaitmodes.simulate`: the same seed, init and id give the
        same start and the same noise.
    joints
        Joint map settings (:data:`JOINT_MAP_KEYS`), e.g.
        ``{"mode": "torque", "kp": 40}``.
    time_scale
        Seconds per model time unit (only for :meth:`seconds` and
        :meth:`model_time`; the controller itself runs in model time).
    load_gain
        The gain ``s`` of load feedback (``step(loads=...)``): a leg carrying
        its static share of the weight feels ``N_i = −g · s``.
    """

    def __init__(
        self,
        model: Params | str = "horse",
        omega: float = 1.5,
        *,
        method: str = "euler",
        seed: int | None = None,
        init: Any = "random",
        trajectory_id: int = 0,
        joints: dict[str, Any] | None = None,
        time_scale: float = DEFAULT_TIME_SCALE,
        load_gain: float = 1.0,
        **overrides: Any,
    ) -> None:
        self.params = as_params(model, overrides)
        if method not in _engine.METHODS:
            raise refuse("method", method, ", ".join(_engine.METHODS))
        self.method = method
        self._omega0 = real("omega", omega, low=0, why="a leg frequency")
        self.trajectory_id = count("trajectory_id", trajectory_id, low=0, high=2**32 - 1)
        self.time_scale = real(
            "time_scale", time_scale, low=0, low_open=True, why="seconds per model unit"
        )
        self.load_gain = real("load_gain", load_gain, low=0, high=LOAD_GAIN_MAX)
        self._g = float(self.params.g)
        if joints is not None and not isinstance(joints, dict):
            raise refuse("joints", joints, f"a dict of {', '.join(JOINT_MAP_KEYS)}")
        self._joints = dict(joints or {})
        self._table = self.params.row().reshape(1, -1)
        self._coupling = np.asarray(self.params.coupling, dtype=float).reshape(1, 4, 3)
        self.reset(seed=seed, init=init)

    def reset(self, seed: int | None = None, init: Any = None) -> None:
        """Start again at t = 0 from ``init`` (default: the last one) with noise ``seed``."""
        if seed is not None or not hasattr(self, "seed"):
            self.seed = count("seed", 0 if seed is None else seed, low=0, high=2**64 - 1)
        if init is not None or not hasattr(self, "_init"):
            self._init = "random" if init is None else init
        ids = np.array([self.trajectory_id], dtype=np.uint64)
        y0 = initial_state(self._init, 1, self.seed, ids)[0]
        try:
            self._s = _engine.Stepper(
                self._table,
                self._coupling,
                y0,
                method=self.method,
                seed=self.seed,
                id=self.trajectory_id,
                omega=self._omega0,
                joints=self._joints,
            )
        except ValueError as e:
            raise ConfigError(str(e)) from None

    def step(
        self,
        dt: float,
        omega: float | None = None,
        body: Sequence[float] | np.ndarray | None = None,
        q: Sequence[float] | np.ndarray | None = None,
        qd: Sequence[float] | np.ndarray | None = None,
        loads: Sequence[float] | np.ndarray | None = None,
    ) -> Any:
        """Advance one step of ``dt`` model time units; returns a :data:`ControllerOutput`.

        ``omega``: ω reached at the step's end, moved to linearly over the
        step (``None`` holds the last ω). ``body``: 3 mode deflections or 4
        heights (model units), held over the step in place of the model's
        own μ. ``loads``: instead of ``body``, each foot's vertical load as a
        share of its static quarter of the weight (1 standing, 0 in the air),
        fed back as ``N_i = −g · load_gain · loads_i`` (:func:`load_feedback`).
        ``q``, ``qd``: measured joint angles and rates (8 each: hip, knee per
        leg), for torque mode.
        """
        if loads is not None:
            if body is not None:
                raise ConfigError("loads: give body or loads, not both")
            body = _load_heights(self._g, loads, self.load_gain)
        try:
            return self._s.step(dt, omega, body, q, qd)
        except TypeError:
            # Only on a refusal: name the argument that is not a number.
            real("dt", dt, low=0, low_open=True)
            if omega is not None:
                real("omega", omega)
            raise
        except ValueError as e:
            raise ConfigError(str(e)) from None

    @property
    def t(self) -> float:
        """Model time now."""
        return float(self._s.time)

    @property
    def omega(self) -> float:
        """ω now."""
        return float(self._s.omega)

    @property
    def steps(self) -> int:
        """Steps taken since the last reset."""
        return int(self._s.steps)

    @property
    def y(self) -> np.ndarray:
        """The state (10,), phases unwrapped."""
        return np.asarray(self._s.state)

    @property
    def takes_heights(self) -> bool:
        """Whether ``body`` may be four heights (the coupling and the heave span the legs)."""
        return bool(self._s.takes_heights)

    @property
    def joint_map(self) -> dict[str, Any]:
        """The joint map's settings, defaults filled in."""
        return dict(self._s.joints)

    @property
    def state(self) -> RunState:
        """The state as a :class:`~gaitmodes.RunState`.

        ``gaitmodes.simulate(state=c.state)`` goes on from here, with the
        stepper's last dt.
        """
        if self.steps == 0:
            raise ConfigError("state: allowed after at least one step (the state has no dt yet)")
        dt = float(self._s.dt)
        row = np.asarray(self._s.carry).reshape(1, -1)
        return RunState(
            step=self.steps,
            dt=dt,
            origin=tuple(self._s.origin),  # type: ignore[arg-type]
            method=self.method,
            seed=self.seed,
            ids=np.array([self.trajectory_id], dtype=np.uint64),
            capacity=0,
            carry=row,
            touchdown=np.zeros((1, 4, 0)),
            liftoff=np.zeros((1, 4, 0)),
            model=self.params,
        )

    def seconds(self, t: float) -> float:
        """Robot seconds of a model time."""
        return float(t) * self.time_scale

    def model_time(self, seconds: float) -> float:
        """Model time of robot seconds (a tick's ``dt`` from its length in seconds)."""
        return float(seconds) / self.time_scale

    def targets(self, phases: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """The joint map's targets (4, 2) at ``phases`` (default: the phases now)."""
        ph = self.y[:4] if phases is None else np.asarray(phases, dtype=float)
        return np.array([self._s.targets(i, float(p)) for i, p in enumerate(ph)])

    def inverse_kinematics(self, leg: int, x: float, z: float) -> tuple[float, float]:
        """Hip and knee angles that put leg ``leg``'s foot at ``(x, z)`` m below its hip."""
        return tuple(self._s.inverse_kinematics(int(leg), float(x), float(z)))  # type: ignore[return-value]

    def forward_kinematics(self, hip: float, knee: float) -> tuple[float, float]:
        """Where joint angles put a foot below its hip: ``(x forward, z up)`` m."""
        return tuple(self._s.forward_kinematics(float(hip), float(knee)))  # type: ignore[return-value]
