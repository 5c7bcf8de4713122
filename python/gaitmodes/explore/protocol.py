"""The messages between the explorer's page and its server, validated by one schema.

Every message from the page is one JSON object whose ``type`` picks its
model below; anything else (bad JSON, an unknown type, a field out of its
range, an extra field) gets ``{"type": "error", "error": ...}`` back and
changes nothing.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter

from ..model import PRESETS
from ..simulation import METHODS

__all__ = [
    "DT_MIN",
    "FRAME_STEPS",
    "LIMITS",
    "SKIP_SPAN",
    "WORK",
    "WORK_RATE",
    "Limits",
    "Message",
    "parse",
]


WORK = 2.5e7
"""The most trajectory-steps a message may cause: an advance of the largest span at the
default dt with the largest ensemble (50 / 0.01 × 4097 ≈ 2·10⁷), about half a second of
the engine on two cores."""
WORK_RATE = 5e7
"""The most trajectory-steps a second a connection may cause."""
FRAME_STEPS = 20_000
"""The most steps one advance may show (5000 at the default span and dt)."""
DT_MIN = 1e-4
"""The smallest dt the page may set (a frame of the largest span is then 5·10⁵ steps)."""


class Limits(BaseModel):
    """The server's bounds (documented settings; ``gaitmodes explore --help``).

    The defaults are also the most each may be set to.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    connections: int = Field(default=16, ge=1, le=16)
    """Open WebSocket connections at once."""
    message_bytes: int = Field(default=65_536, ge=256, le=65_536)
    """The largest message from the page."""
    rate: float = Field(default=100.0, gt=0, le=100.0)
    """Messages a second per connection (a bucket of as many)."""
    n: int = Field(default=4096, ge=1, le=4096)
    """Trajectories of the ensemble view."""
    span: float = Field(default=50.0, gt=0, le=50.0)
    """Simulated time one advance may ask for: with one advance a frame, the speed's bound."""
    work: float = Field(default=WORK, gt=0, le=WORK)
    """Trajectory-steps one message may cause (an advance with its ensemble, a load's replay)."""
    work_rate: float = Field(default=WORK_RATE, gt=0, le=WORK_RATE)
    """Trajectory-steps a second a connection may cause (its messages wait beyond it)."""
    frame_steps: int = Field(default=FRAME_STEPS, ge=1, le=FRAME_STEPS)
    """Steps one advance may show (each is sent to the page)."""


LIMITS = Limits()
"""The default limits."""


class _Msg(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Advance(_Msg):
    """Run on by ``span`` simulated time units and send what happened."""

    type: Literal["advance"]
    span: float = Field(gt=0, le=LIMITS.span)


class Set(_Msg):
    """Change controls: closes the open segment and opens the next."""

    type: Literal["set"]
    omega: float | None = Field(None, gt=0, le=1e3)
    preset: Literal[tuple(PRESETS)] | None = None  # type: ignore[valid-type]
    params: dict[str, float] | None = None
    coupling: list[list[float]] | None = Field(None, min_length=4, max_length=4)
    """The coupling n, 4 legs × 3 modes (checked as the model checks it)."""
    method: Literal[METHODS] | None = None  # type: ignore[valid-type]
    dt: float | None = Field(None, ge=DT_MIN, le=0.1)
    sigma: float | None = Field(None, ge=0, le=10)


class Ramp(_Msg):
    """The paper's ramp: ω from ``lo`` up to ``hi`` and back, at ``rate``.

    With ``seed``, it starts again first (as :class:`Reset`: every leg at
    ``init``, the paper's 3π/2, or random phases); without, from the run shown.
    """

    type: Literal["ramp"]
    lo: float = Field(0.35, gt=0, le=1e3)
    hi: float = Field(3.0, gt=0, le=1e3)
    rate: float = Field(1e-3, gt=0, le=1.0)
    seed: int | None = Field(None, ge=0, lt=2**63)
    init: float | None = Field(None, ge=0, le=6.2832)


SKIP_SPAN = 1e4
"""The most time units one skip may run unseen (the paper's Fig. 1c–h read t = 9970)."""


class Skip(_Msg):
    """Run on by ``span`` time units without showing them (e.g. to the paper's t = 9970)."""

    type: Literal["skip"]
    span: float = Field(gt=0, le=SKIP_SPAN)


class Kick(_Msg):
    """Move the legs' phases by ``size`` times a fixed pattern."""

    type: Literal["kick"]
    size: float = Field(1.0, ge=-3.2, le=3.2)


class Reset(_Msg):
    """Start again from phases drawn from ``seed`` (or all at ``init``), the body at rest."""

    type: Literal["reset"]
    seed: int = Field(0, ge=0, lt=2**63)
    init: float | None = Field(None, ge=0, le=6.2832)
    """Every leg at this phase (e.g. the paper's 3π/2); None: random phases."""


class Ensemble(_Msg):
    """Run ``n`` trajectories from random starts beside the one shown (0: none)."""

    type: Literal["ensemble"]
    n: int = Field(ge=0, le=LIMITS.n)


class Load(_Msg):
    """Replay a run (an export, or the URL's) and go on from its end."""

    type: Literal["load"]
    run: dict[str, Any]


class Export(_Msg):
    """Send the run (its segment list) back."""

    type: Literal["export"]
    id: int | None = Field(None, ge=0, lt=2**53)
    """Echoed in the reply, so that each reply finds the request it answers."""


Message = Annotated[
    Advance | Set | Ramp | Skip | Kick | Reset | Ensemble | Load | Export,
    Field(discriminator="type"),
]
"""Any message from the page: one of the models above, picked by its ``type``."""
_ADAPTER: TypeAdapter[Any] = TypeAdapter(Message)


def parse(text: str | bytes) -> Any:
    """One message, validated; raises ``ValueError`` with one line saying what is wrong."""
    from pydantic import ValidationError

    try:
        return _ADAPTER.validate_json(text)
    except ValidationError as exc:
        e = exc.errors()[0]
        where = ".".join(_name(x) for x in e.get("loc", ())) or "message"
        raise ValueError(f"{where}: {e['msg']}") from None


def _name(part: Any) -> str:
    """A field's name as the error shows it: control characters escaped, at most 40."""
    text = str(part).encode("unicode_escape").decode("ascii")
    return text if len(text) <= 40 else text[:39] + "…"
