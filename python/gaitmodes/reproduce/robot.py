"""The report's robot section: the physical quadruped with load feedback, from a quick study.

The fixed-ω table for both presets (gaits from the feet's contacts and from
the controller's phases), one footfall pair (the robot beside the model at
the same ω), and cost of transport against speed for the emergent gait and
each imposed one. The runs go through :func:`gaitmodes.robot.grid.grid` on
every core; their stores stay in ``out/robot/``. ``make robot-study`` is the
full study (tools/robot_load_study.py, docs/robot.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import MissingExtra

IMPOSED = ("walk", "trot", "pace", "bound", "transverse-gallop")


@dataclass(frozen=True)
class RobotPlan:
    """How much of the robot the report runs."""

    omegas: tuple[float, ...]
    cot_omegas: tuple[float, ...]
    seeds: int
    t_end: float
    settle: float
    footfall_omega: float = 1.5
    processes: int = 0
    """Worker processes for the grids (0: one per core); the quick plan's few
    short runs stay in this process (a worker's start costs more than they do)."""

    @classmethod
    def full(cls) -> RobotPlan:
        """About a minute on 2 cores."""
        return cls(
            omegas=(0.3, 0.4, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.8, 2.2, 3.0, 4.0),
            cot_omegas=(0.7, 1.5, 2.2, 3.0),
            seeds=1,
            t_end=120.0,
            settle=100.0,
        )

    @classmethod
    def quick(cls) -> RobotPlan:
        """A few seconds: the section's machinery, not its numbers."""
        return cls(omegas=(0.7, 1.5, 3.0), cot_omegas=(1.5,), seeds=1, t_end=24.0, settle=10.0)


def stage_robot(plan: RobotPlan, out: Path, figdir: Path) -> dict[str, Any]:
    """Run the section's robot grids and draw its figures; the numbers as plain data."""
    try:
        from ..robot import mujoco_module

        mujoco_module()
    except MissingExtra as e:
        return {"skipped": str(e)}
    from ..robot.grid import grid, summary

    run = {"seeds": plan.seeds, "t_end": plan.t_end, "settle": plan.settle, "feedback": "load"}
    fixed = grid(
        {"grid": {"preset": ["horse", "camel"], "omega": list(plan.omegas)}, "run": run},
        _fresh(out / "robot" / "fixed"),
        processes=plan.processes,
    )
    imposed = grid(
        {
            "grid": {"impose": list(IMPOSED), "omega": list(plan.cot_omegas)},
            "run": {k: v for k, v in run.items() if k != "feedback"},
        },
        _fresh(out / "robot" / "imposed"),
        processes=plan.processes,
    )
    rows = summary(fixed)
    table: dict[str, list[dict[str, Any]]] = {"horse": [], "camel": []}
    for r in rows:
        at = fixed.sel(preset=r["preset"], omega=r["omega"])
        table[r["preset"]].append(
            {
                "omega": r["omega"],
                "gaits": r["gaits"],
                "phase_gaits": _counts(at["phase_gait_label"].values),
                "duty_factor": _mean(at["duty_factor"].values),
                "speed": r["speed"],
                "cost_of_transport": r["cost_of_transport"],
                "froude": _mean(at["froude"].values),
                "fell": r["fell"],
            }
        )
    cot = _cot_figure(fixed, imposed, figdir)
    foot = _footfall_pair(plan, figdir)
    return {
        "plan": {
            "omegas": list(plan.omegas),
            "cot_omegas": list(plan.cot_omegas),
            "seeds": plan.seeds,
            "t_end": plan.t_end,
            "settle": plan.settle,
        },
        "table": table,
        "cot": cot,
        "footfall": foot,
    }


def _fresh(path: Path) -> Path:
    """A report's grid is rebuilt each time: an old store of another plan is removed."""
    import shutil

    if path.exists():
        shutil.rmtree(path)
    return path


def _counts(labels: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in np.asarray(labels).ravel().tolist():
        out[str(x)] = out.get(str(x), 0) + 1
    return out


def _mean(x: Any) -> float | None:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else None


def _cot_figure(fixed: Any, imposed: Any, figdir: Path) -> dict[str, Any]:
    """Cost of transport against speed: the horse's emergent runs and each imposed gait."""
    from ..plot import GAIT_COLORS, load_pyplot

    plt = load_pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    points: dict[str, list[list[float]]] = {}
    for g in IMPOSED:
        sub = imposed.sel(impose=g)
        pts = _moving(sub)
        points[g] = pts
        if pts:
            xs, ys = zip(*pts, strict=True)
            ax.plot(xs, ys, "o-", ms=4, lw=1, color=GAIT_COLORS[g], label=f"{g}, imposed")
    em = _moving(fixed.sel(preset="horse"))
    points["emergent"] = em
    if em:
        xs, ys = zip(*em, strict=True)
        ax.scatter(xs, ys, marker="x", s=40, color="black", label="emergent (load feedback)")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("cost of transport (positive work / m g d)")
    ax.set_title("The horse robot: cost of transport against speed", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    from ..plot import save

    files = save(fig, str(figdir / "robot-cot"))
    plt.close(fig)
    return {"points": points, "figure": [Path(f).name for f in files]}


def _moving(ds: Any) -> list[list[float]]:
    """(speed, cost of transport) of the runs that moved forward and did not fall."""
    pts = []
    speed = np.asarray(ds["speed"].values, dtype=float).ravel()
    cot = np.asarray(ds["cost_of_transport"].values, dtype=float).ravel()
    fell = np.asarray(ds["fell"].values).ravel()
    for v, c, f in zip(speed, cot, fell, strict=True):
        if not f and v > 0.005 and math.isfinite(c):
            pts.append([float(v), float(c)])
    return sorted(pts)


def _footfall_pair(plan: RobotPlan, figdir: Path) -> dict[str, Any]:
    """The horse robot's contacts beside the model's footfalls at the same ω."""
    from .. import simulate
    from ..plot import footfall_axes, load_pyplot, save
    from ..robot import run

    w = plan.footfall_omega
    r = run("horse", w, t_end=plan.t_end, settle=plan.settle, feedback="load")
    sim = simulate("horse", omega=w, t_end=2000.0, window=60.0, seed=1, throw=True)
    plt = load_pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 3.8), sharex=False)
    t = r.trace_t
    sel = t >= t[-1] - 30.0
    step = max(1, int(sel.sum() // 2000))
    footfall_axes(axes[0], t[sel][::step], r.trace_contact[sel][::step])
    axes[0].set_title(
        f"horse robot, load feedback, ω = {w:g}: feet's contacts → {r.gait.gait}", fontsize=9
    )
    ts = sim.t
    ms = ts >= ts[-1] - 30.0
    footfall_axes(axes[1], ts[ms], sim.stance[ms])
    axes[1].set_title(f"the model, ω = {w:g} → {sim.gait.gait}", fontsize=9)
    axes[1].set_xlabel("time (model units)")
    fig.tight_layout()
    files = save(fig, str(figdir / "robot-footfall"))
    plt.close(fig)
    return {
        "omega": w,
        "robot_gait": r.gait.gait,
        "robot_duty_factor": [float(x) for x in r.gait.duty_factor],
        "model_gait": sim.gait.gait,
        "model_duty_factor": [float(x) for x in sim.gait.duty_factor],
        "figure": [Path(f).name for f in files],
    }


def render_robot(d: dict[str, Any]) -> list[str]:
    """The section's markdown."""
    parts = ["## The robot through its body: load feedback in physics", ""]
    if "skipped" in d:
        return [*parts, f"Not run: {d['skipped']}", ""]
    p = d["plan"]
    parts += [
        "The MuJoCo quadruped (docs/robot.md) with each foot's measured load fed back as "
        "N_i = −g · F_i / (W/4) (load gain 1), as Owaki & Ishiguro's robot did. "
        f"{p['seeds']} seed(s) per ω, t_end = {p['t_end']:g} model units after "
        f"{p['settle']:g} open loop; gaits read from the feet's contacts and, beside them, "
        "from the controller's phases. This is a quick study; `make robot-study` is the "
        "full one (5 seeds, sweeps, gait maps, both feedbacks, the trunk locked).",
        "",
        "| ω | horse (contacts) | horse (phases) | camel (contacts) | camel (phases) | "
        "horse duty | horse speed (m/s) | horse Froude | horse CoT |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for h, c in zip(d["table"]["horse"], d["table"]["camel"], strict=True):
        parts.append(
            f"| {h['omega']:g} | {_g(h['gaits'])} | {_g(h['phase_gaits'])} | "
            f"{_g(c['gaits'])} | {_g(c['phase_gaits'])} | {_n(h['duty_factor'], 2)} | "
            f"{_n(h['speed'], 3)} | {_n(h['froude'], 4)} | {_n(h['cost_of_transport'], 2)} |"
        )
    f = d["footfall"]
    parts += [
        "",
        f"At ω = {f['omega']:g} the robot's contacts give **{f['robot_gait']}** "
        f"(duty factor {', '.join(f'{x:.2f}' for x in f['robot_duty_factor'])}); the model "
        f"gives **{f['model_gait']}** (duty factor "
        f"{', '.join(f'{x:.2f}' for x in f['model_duty_factor'])}).",
        "",
        f"![robot and model footfalls](figures/{f['figure'][0]})",
        "",
        "Cost of transport against speed, the emergent gait beside each gait imposed on the "
        "legs at fixed offsets (no feedback):",
        "",
        f"![cost of transport](figures/{d['cot']['figure'][0]})",
        "",
    ]
    return parts


def _g(c: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(c.items(), key=lambda kv: -kv[1]))


def _n(x: float | None, nd: int) -> str:
    return "–" if x is None else f"{x:.{nd}f}"
