"""Typed boundary of the compiled engine (Rust crate gaitmodes-core via PyO3).

Arrays are float64 unless stated; ``B`` is the number of trajectories, ``R``
the number of recorded states, ``K`` the event capacity per leg.
"""

from collections.abc import Callable
from typing import final

import numpy as np
import numpy.typing as npt

__all__ = [
    "CARRY_FIELDS",
    "JOINT_MAP_KEYS",
    "JOINT_MODES",
    "LEGS",
    "MAX_BODY",
    "MAX_OMEGA_DT",
    "METHODS",
    "MODES",
    "PAIRS",
    "PARAM_COLS",
    "STATUS",
    "ControllerOutput",
    "Stepper",
    "initial_phases",
    "measure_windows",
    "normals4",
    "orbit_flow",
    "orbit_section",
    "philox4x32_10",
    "run_batch",
    "simd_level",
    "simd_levels",
    "step_limit",
]

METHODS: list[str]
"""The integration methods, the default first."""
MAX_OMEGA_DT: float
"""The largest ω·dt of a step (a stride of at least about a dozen steps)."""
MAX_BODY: float
"""The largest body deflection or height a controller's step may be given (model units)."""
STATUS: list[tuple[int, str]]
"""Status codes of a run with their names."""
LEGS: list[str]
"""Leg names in state order."""
MODES: list[str]
"""Body mode names in state order."""
PAIRS: list[str]
"""Leg pairs of ``pair_lag``: fore (LF, RF), hind (LH, RH), left (LF, LH), right (RF, RH)."""
CARRY_FIELDS: list[tuple[str, int]]
"""The fields of a packed carried-state row (``carry``), in order, with their widths."""
PARAM_COLS: int
"""Columns of the parameter table: g, gamma_P, gamma_T, gamma_B, k_P, k_T, k_B, sigma."""
JOINT_MODES: list[str]
"""How a controller maps phases to joints: position, foot, torque."""
JOINT_MAP_KEYS: list[str]
"""The joint map's settings, ``mode`` first."""

@final
class ControllerOutput:
    """What one controller step gives."""

    @property
    def t(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def phase(self) -> npt.NDArray[np.float64]: ...
    @property
    def phase_unwrapped(self) -> npt.NDArray[np.float64]: ...
    @property
    def stance(self) -> npt.NDArray[np.bool_]: ...
    @property
    def touchdown(self) -> npt.NDArray[np.float64]: ...
    @property
    def liftoff(self) -> npt.NDArray[np.float64]: ...
    @property
    def mu(self) -> npt.NDArray[np.float64]: ...
    @property
    def dmu(self) -> npt.NDArray[np.float64]: ...
    @property
    def joints(self) -> npt.NDArray[np.float64]: ...
    @property
    def feet(self) -> npt.NDArray[np.float64]: ...
    @property
    def torques(self) -> npt.NDArray[np.float64] | None: ...
    @property
    def failed(self) -> bool: ...

@final
class Stepper:
    """The model stepped once a call, with its joint map."""

    def __new__(
        cls,
        params: npt.NDArray[np.float64],
        n: npt.NDArray[np.float64],
        y0: npt.NDArray[np.float64],
        *,
        method: str,
        seed: int,
        id: int,
        omega: float,
        joints: dict[str, object] | None = None,
    ) -> Stepper: ...
    def step(
        self,
        dt: float,
        omega: float | None = None,
        body: object | None = None,
        q: object | None = None,
        qd: object | None = None,
    ) -> ControllerOutput: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    @property
    def carry(self) -> npt.NDArray[np.float64]: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def origin(self) -> tuple[int, float]: ...
    @property
    def omega(self) -> float: ...
    @property
    def takes_heights(self) -> bool: ...
    @property
    def joints(self) -> dict[str, object]: ...
    def targets(self, leg: int, phase: float) -> tuple[float, float]: ...
    def inverse_kinematics(self, leg: int, x: float, z: float) -> tuple[float, float]: ...
    def forward_kinematics(self, hip: float, knee: float) -> tuple[float, float]: ...

def run_batch(
    params: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    knot_t: npt.NDArray[np.float64],
    knot_w: npt.NDArray[np.float64],
    knot_count: npt.NDArray[np.int64],
    init: npt.NDArray[np.float64],
    ids: npt.NDArray[np.uint64],
    *,
    method: str,
    dt: float,
    n_steps: int,
    seed: int,
    record_start: int | None = None,
    record_every: int = 1,
    stats_start: int | None = None,
    capacity: int = 0,
    threads: int = 0,
    on_steps: Callable[[int], object] | None = None,
    step0: int = 0,
    origin_step: int = 0,
    origin_time: float = 0.0,
    carry: npt.NDArray[np.float64] | None = None,
    carry_touchdown: npt.NDArray[np.float64] | None = None,
    carry_liftoff: npt.NDArray[np.float64] | None = None,
) -> dict[str, np.ndarray]:
    """Integrate a batch with the GIL released.

    A long batch is watched: every 50 ms the caller's thread takes the GIL,
    runs pending signal handlers (Ctrl-C stops the run and raises
    KeyboardInterrupt) and calls ``on_steps(steps)`` with the
    trajectory-steps integrated so far.

    ``params`` is ``(B or 1, 8)``, ``n`` ``(B or 1, 4, 3)``; ``knot_t``/``knot_w``
    ``(B or 1, K)`` with ``knot_count`` valid knots per row; ``init`` ``(B, 10)``;
    ``ids`` ``(B,)`` key the noise. Returns ``status (B,) int32``,
    ``fail_time (B,)``, ``state (B, 10)``, ``record_time (R,)``,
    ``records (B, R, 10)``, ``touchdown``/``liftoff (B, 4, K)`` (oldest first,
    NaN-padded), ``n_touchdown``/``n_liftoff (B, 4) uint64``,
    ``stance_time (B, 4)``, ``mode_min``/``mode_max``/``mode_rms (B, 3)``,
    the analysed windows ``window_t0``/``window_t1 (B,)`` (empty without
    statistics) and, with statistics, the gait measures of those windows as
    :func:`measure_windows` gives them, each key prefixed ``gait_``, and
    ``carry (B, C)``: each trajectory's state to continue from, packed as
    :data:`CARRY_FIELDS` lists.

    The run integrates steps ``step0 .. n_steps``; step ``n`` is at time
    ``origin_time + (n - origin_step) * dt``. ``carry`` with the rings
    ``carry_touchdown``/``carry_liftoff`` (an earlier run's ``carry``,
    ``touchdown`` and ``liftoff``) continues that run: the result has the
    bits of one run over both spans. Without it, each trajectory starts
    from ``init`` at ``step0``.
    Raises ValueError naming the parameter and its allowed range.
    """

def initial_phases(seed: int, ids: npt.NDArray[np.uint64]) -> npt.NDArray[np.float64]:
    """Random initial phases in [0, 2pi), shape ``(len(ids), 4)``, from ``(seed, id)``."""

def step_limit(method: str, gamma: float, k: float) -> float:
    """Largest stable step of ``method`` on the linear mode ``mu'' = -gamma mu' - k mu``."""

def philox4x32_10(ctr: tuple[int, int, int, int], key: tuple[int, int]) -> list[int]:
    """One Philox4x32-10 block."""

def normals4(seed: int, traj: int, step: int) -> list[float]:
    """The four standard normals used at ``step`` of trajectory ``traj``."""

def simd_level() -> str:
    """The instruction set the kernel runs on here: ``generic``, ``avx2`` or ``avx512``.

    The best the CPU has, or a lower one asked for by ``GAITMODES_SIMD``; a
    request for a level the CPU lacks runs the best it has.
    """

def simd_levels() -> list[str]:
    """The instruction sets this CPU can run, lowest first."""

def measure_windows(
    touchdown: npt.NDArray[np.float64],
    liftoff: npt.NDArray[np.float64],
    t0: npt.NDArray[np.float64],
    t1: npt.NDArray[np.float64],
    *,
    threads: int = 0,
) -> dict[str, np.ndarray]:
    """Gait measures of each trajectory's window ``[t0, t1]`` from its events.

    On ``threads`` threads (0: all cores), as for :func:`run_batch`.

    ``touchdown``/``liftoff`` are ``(B, 4, K)`` (NaN where none), ``t0``/``t1``
    ``(B,)``. Returns ``stride_period``, ``duty_factor``, ``phase_lag``,
    ``lock`` ``(B, 4)``, ``n_touchdowns`` ``(B, 4) uint64`` and per leg pair of
    ``PAIRS`` ``pair_lag``/``pair_lock`` ``(B, 4)``, with the definitions of
    :func:`gaitmodes.gait.analyse_events`.
    """

def orbit_flow(
    params: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    omega: float,
    y0: npt.NDArray[np.float64],
    period: float,
    steps: int,
    *,
    method: str,
    variations: bool = True,
    sample: bool = False,
) -> dict[str, np.ndarray]:
    """One deterministic trajectory over ``[0, period]`` in ``steps`` equal steps.

    ``params`` is ``(1, 8)`` and ``n`` ``(1, 4, 3)``. Returns ``end (10,)``,
    ``monodromy (10, 10)`` (``∂y(T)/∂y(0)``, exact for the discrete map),
    ``d_period (10,)`` (``∂y(T)/∂T``) and, with ``sample``, ``samples
    (steps + 1, 10)``. Raises ArithmeticError if the state goes non-finite.
    """

def orbit_section(
    params: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    omega: float,
    y0: npt.NDArray[np.float64],
    dt: float,
    max_time: float,
    *,
    method: str,
) -> tuple[npt.NDArray[np.float64], float] | None:
    """The first state with ``θ_LF`` on the next multiple of 2π, and the time to it."""
