"""A Gymnasium environment: the gait controller on the MuJoCo quadruped.

The agent sets ω (one number per step in [−1, 1], mapped linearly onto
:data:`OMEGA_RANGE` in model units; :meth:`GaitEnv.action_for` gives the
action of an ω); the controller's legs
do the rest, their feedback from the simulated body (``body="physics"``: each
foot's load by default, ``feedback="height"`` for the hips' heights, with
``load_gain=``, ``trunk=`` and ``impose=`` passed to :class:`Robot`) or from
the model's own modes (``body="model"``). Importing this module
registers it as ``gaitmodes/Quadruped-v0``::

    import gymnasium as gym
    import gaitmodes.robot.env  # registers the id
    env = gym.make("gaitmodes/Quadruped-v0", preset="horse")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.unwrapped.action_for(1.5))

Observation (18 numbers): sin θ and cos θ of each leg (8), the body modes
the controller sees (3, model units), the trunk's roll and pitch (2, rad),
its forward speed (1, m/s) and the four contact flags (4).
Reward: forward speed (m/s) minus ``energy_weight`` times the actuators'
positive power over m·g (m/s, the cost of transport's rate), per step.
An episode ends when the robot falls (terminated) or at
``max_episode_steps`` (truncated, by Gymnasium's TimeLimit).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..checks import real, refuse
from .body import GRAVITY, Robot, mujoco_module
from .contacts import switch

mujoco_module()  # before gymnasium or a renderer imports MuJoCo

OBSERVATION = (
    [f"sin_{leg}" for leg in ("LF", "RF", "LH", "RH")]
    + [f"cos_{leg}" for leg in ("LF", "RF", "LH", "RH")]
    + ["mu_P", "mu_T", "mu_B", "roll", "pitch", "speed"]
    + [f"contact_{leg}" for leg in ("LF", "RF", "LH", "RH")]
)
"""The observation's entries, in order."""

MODE_BOUND = 50.0
"""The observation's bound on a body mode (model units); beyond it the state has diverged."""

SPEED_BOUND = 20.0
"""The observation's bound on the forward speed (m/s)."""

OMEGA_RANGE = (0.0, 5.0)
"""The action's range: ω in model units."""


class GaitEnv(gym.Env[np.ndarray, np.ndarray]):
    """The quadruped as a Gymnasium environment (see the module docs)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}  # noqa: RUF012 (Gymnasium's)

    def __init__(
        self,
        preset: str = "horse",
        *,
        body: str = "physics",
        control_period: float = 0.01,
        energy_weight: float = 0.1,
        render_mode: str | None = None,
        **robot: Any,
    ) -> None:
        real("control_period", control_period, low=0.001, high=1.0, why="seconds")
        if render_mode not in (None, "rgb_array"):
            raise refuse("render_mode", render_mode, "None or 'rgb_array'")
        self.robot = Robot(preset, body=body, **robot)
        self.substeps = max(1, round(control_period / self.robot.timestep))
        self.energy_weight = real(
            "energy_weight", energy_weight, low=0, why="the reward's price of work"
        )
        self.render_mode = render_mode
        self._renderer: Any = None
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        high = np.array(
            [1.0] * 8 + [MODE_BOUND] * 3 + [math.pi, math.pi / 2, SPEED_BOUND] + [1.0] * 4
        )
        low = -high
        low[-4:] = 0.0
        self._low, self._high = low, high
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._contact = np.zeros(4, dtype=bool)
        self._last: Any = None

    def _observe(self) -> np.ndarray:
        r = self.robot
        out = self._last
        phase = r.controller.y[:4] if out is None else out.phase
        mu = np.zeros(3) if out is None else out.mu
        xm = r.data.xmat[r.pelvis].reshape(3, 3)
        roll = math.atan2(xm[2, 1], xm[2, 2])
        pitch = math.asin(max(-1.0, min(1.0, -xm[2, 0])))
        speed = float(r.data.qvel[0])
        obs = np.concatenate(
            [np.sin(phase), np.cos(phase), mu, [roll, pitch, speed], self._contact.astype(float)]
        )
        return np.clip(obs, self._low, self._high)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Stand the robot up with the controller settled; ``seed`` keys its start."""
        super().reset(seed=seed)
        self.robot.reset(seed=seed)
        self._contact[:] = False
        self._last = None
        return self._observe(), {"t": self.robot.t}

    @staticmethod
    def omega_of(action: Any) -> float:
        """The ω (model units) of an action: one finite number, clipped to [−1, 1].

        An action of another shape, or not a number, is refused
        (:class:`~gaitmodes.errors.ConfigError`), never read in part.
        """
        try:
            arr = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise refuse("action", action, "an array of shape (1,) (the action space's)") from None
        if arr.size != 1 or arr.ndim > 1:
            raise refuse("action", action, "an array of shape (1,) (the action space's)")
        a = float(arr.reshape(-1)[0])
        if not math.isfinite(a):
            raise refuse("action", action, "a finite number in [-1, 1]")
        a = min(1.0, max(-1.0, a))
        lo, hi = OMEGA_RANGE
        return lo + 0.5 * (a + 1.0) * (hi - lo)

    @staticmethod
    def action_for(omega: float) -> np.ndarray:
        """The action that sets ω = ``omega`` (model units, within :data:`OMEGA_RANGE`)."""
        lo, hi = OMEGA_RANGE
        w = real("omega", omega, low=lo, high=hi, why="the action space's ω")
        return np.array([2.0 * (w - lo) / (hi - lo) - 1.0])

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ω of ``action`` (:meth:`omega_of`) for one control period."""
        w = self.omega_of(action)
        r = self.robot
        x0 = float(r.data.qpos[0])
        work = 0.0
        on = r.touch_on
        for _ in range(self.substeps):
            self._last, touch, power = r.step(w)
            self._contact = switch(self._contact, touch, on)
            work += float(np.clip(power, 0.0, None).sum()) * r.timestep
        span = self.substeps * r.timestep
        speed = (float(r.data.qpos[0]) - x0) / span
        reward = speed - self.energy_weight * work / (r.mass * GRAVITY * span)
        fell = r.fallen()
        info = {"t": r.t, "omega": w, "speed": speed, "work": work, "fell": fell}
        return self._observe(), float(reward), fell, False, info

    def render(self) -> np.ndarray | None:
        """The side camera's view (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = self.robot.mj.Renderer(self.robot.model, 240, 320)
        self._renderer.update_scene(self.robot.data, camera="side")
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


if "gaitmodes/Quadruped-v0" not in gym.registry:
    gym.register(
        id="gaitmodes/Quadruped-v0",
        entry_point="gaitmodes.robot.env:GaitEnv",
        max_episode_steps=2000,
    )
