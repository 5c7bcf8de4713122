"""The paper reproduced, claim by claim: ``gaitmodes reproduce`` / ``make reproduce``.

Every number comes from the batch engine; every run is keyed by a seed and a
trajectory id, so the report is reproducible bit for bit. The output folder
holds ``index.html`` (self-contained), ``report.md``, ``report.json`` (every
number in the report) and ``figures/*.png|svg``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..files import write_text
from ..jsonable import json_ready
from ..model import PRESETS, Params
from .claims import CLAIMS, stage_claims
from .render import render_html, render_markdown
from .robot import RobotPlan, stage_robot
from .stages import (
    CONFIGS,
    Plan,
    stage_figure1,
    stage_gaits,
    stage_sensitivity,
    stage_stability,
    stage_sweeps,
)

__all__ = ["CLAIMS", "CONFIGS", "Plan", "render_html", "render_markdown", "reproduce"]


def reproduce(
    out: str | Path = "report",
    *,
    quick: bool = False,
    progress: bool | Callable[[str, int, int], None] = False,
) -> dict[str, Any]:
    """Build the reproduction report in ``out``; returns every number in it.

    Parameters
    ----------
    out : path
        Output folder (created).
    quick : bool
        A reduced report (fewer seeds, shorter runs): under a minute on two idle cores (README).
    progress : bool or callable
        A progress bar, or ``progress(stage, done, total)`` after each stage.
    """
    from .. import __version__

    plan = Plan.quick_plan() if quick else Plan.full()
    out = Path(out)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    stages = ["Fig. 1c–h", "Fig. 1i–j", "stability", "claims", "sensitivity", "robot", "report"]
    tick = _stage_bar(progress, stages)
    t0 = time.perf_counter()
    tick(0)
    drawn: dict[str, Any] = {}
    gaits = stage_gaits(plan, figdir, drawn)
    tick(1)
    sweeps = stage_sweeps(plan, figdir, drawn)
    gaits["composite"] = stage_figure1(figdir, drawn)
    del drawn
    tick(2)
    stability = stage_stability(plan, figdir, sweeps)
    tick(3)
    claims = stage_claims(plan, gaits, sweeps, stability)
    tick(4)
    sens = stage_sensitivity(plan)
    tick(5)
    robot = stage_robot(RobotPlan.quick() if quick else RobotPlan.full(), out, figdir)
    tick(6)
    data = {
        "title": "gaitmodes: the paper reproduced",
        "version": __version__,
        "quick": plan.quick,
        "plan": asdict(plan),
        "presets": {k: Params.preset(k).as_dict() for k in PRESETS},
        "fig1_gaits": gaits,
        "fig1_sweeps": sweeps,
        "stability": stability,
        "claims": claims,
        "sensitivity": sens,
        "robot": robot,
        "elapsed_s": None,
    }
    data["elapsed_s"] = round(time.perf_counter() - t0, 1)
    md = render_markdown(data)
    write_text(out / "report.md", md)
    write_text(out / "index.html", render_html(md, out))
    write_text(out / "report.json", json.dumps(json_ready(data), indent=1, allow_nan=False))
    tick(7)
    return data


def _stage_bar(progress: Any, stages: list[str]) -> Callable[[int], None]:
    if callable(progress):
        return lambda k: progress(stages[min(k, len(stages) - 1)], k, len(stages))
    if not progress:
        return lambda k: None
    from ..progress import progress_bar

    bar = progress_bar(stages[0], len(stages), remaining=False, transient=False, width=14)

    def tick(k: int) -> None:
        bar(k, describe=stages[min(k, len(stages) - 1)])
        if k >= len(stages):
            bar(None)

    return tick
