"""``gaitmodes robot run|sweep``: the model's legs on a MuJoCo quadruped."""

from __future__ import annotations

import contextlib
import copy
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click

from ..checks import MissingExtra
from .app import main
from .options import (
    COUNT,
    PRESET_CHOICE,
    REAL,
    Choice,
    Command,
    echo_transitions,
    emit_json,
    out_target,
    parse_sets,
)


def _vocab() -> tuple[list[str], list[str], list[str], list[str]]:
    # The vocabularies' one home, read without importing MuJoCo.
    from ..gait import GAIT_PATTERNS
    from ..robot.body import BODIES, FEEDBACKS, TRUNKS

    return list(BODIES), list(FEEDBACKS), list(TRUNKS), list(GAIT_PATTERNS)


_BODIES, _FEEDBACKS, _TRUNKS, _PATTERNS = _vocab()
BODY_CHOICE = Choice(_BODIES)
FEEDBACK_CHOICE = Choice(_FEEDBACKS)
TRUNK_CHOICE = Choice(_TRUNKS)
IMPOSE_CHOICE = Choice(_PATTERNS)


def _robot() -> Any:
    from .. import robot

    try:
        robot.mujoco_module()
    except MissingExtra:
        raise MissingExtra(f"the robot needs the 'robot' extra (MuJoCo): {robot.INSTALL}") from None
    return robot


def _progress(enabled: bool, total: float) -> Any:
    """The run's model time on the one progress bar (stopped by :func:`_stop`)."""
    if not enabled:
        return None
    from ..progress import progress_bar

    return progress_bar("model time", total)


@contextlib.contextmanager
def _bar_stopped(kw: dict[str, Any]) -> Iterator[None]:
    """Stop the run's progress bar (if any) when the run ends, however it ends."""
    try:
        yield
    finally:
        if kw.get("progress") is not None:
            kw["progress"](None)


def _common(f: Any) -> Any:
    for opt in reversed(
        [
            click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True),
            click.option("--body", type=BODY_CHOICE, default="physics", show_default=True),
            click.option(
                "--feedback",
                type=FEEDBACK_CHOICE,
                default=None,
                help="what the physical body feeds back as N_i [default: load]",
            ),
            click.option(
                "--load-gain",
                type=REAL,
                default=1.0,
                show_default=True,
                help="s in N_i = -g s F_i/(W/4) (0 to 10)",
            ),
            click.option(
                "--trunk",
                type=TRUNK_CHOICE,
                default="compliant",
                show_default=True,
                help="rigid locks the trunk's joints",
            ),
            click.option(
                "--impose",
                type=IMPOSE_CHOICE,
                default=None,
                help="hold this gait's phase offsets, no feedback (a CPG robot)",
            ),
            click.option("--seed", type=COUNT, default=0, show_default=True),
            click.option(
                "--time-scale",
                type=REAL,
                default=None,
                help="seconds of robot time per model time unit [default: 0.05]",
            ),
            click.option(
                "--stiffness-scale",
                type=REAL,
                default=1.0,
                show_default=True,
                help="times the trunk's stiffness rule (docs/robot.md)",
            ),
            click.option(
                "--damping-scale",
                type=REAL,
                default=1.0,
                show_default=True,
                help="times the trunk's damping rule",
            ),
            click.option(
                "--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter"
            ),
            click.option(
                "--reach/--no-reach",
                default=None,
                help="the legs' reach reflex [default: on with --body model, off with physics]",
            ),
            click.option("--json", "as_json", is_flag=True, help="print one JSON object"),
            click.option(
                "--progress/--no-progress", default=None, help="default: on for a terminal"
            ),
        ]
    ):
        f = opt(f)
    return f


def _settings(
    progress: bool | None,
    total: float,
    time_scale: float | None,
    stiffness_scale: float,
    damping_scale: float,
    sets: tuple[str, ...],
    reach: bool | None,
    body_kw: dict[str, Any],
) -> tuple[bool, dict[str, Any]]:
    """Whether progress shows, and the keyword arguments both commands pass."""
    show = sys.stderr.isatty() if progress is None else progress
    kw: dict[str, Any] = {
        **body_kw,
        "progress": _progress(show, total),
        "stiffness_scale": stiffness_scale,
        "damping_scale": damping_scale,
        "reach": reach,
        **parse_sets(sets),
    }
    if time_scale is not None:
        kw["time_scale"] = time_scale
    return show, kw


def _describe(r: Any) -> str:
    """The body, feedback, trunk, reflex and imposed gait of a run, in words."""
    parts = [f"body {r.body}"]
    if r.feedback is not None and r.impose is None:
        gain = "" if r.load_gain == 1.0 else f" (gain {r.load_gain:g})"
        parts.append(f"{r.feedback} feedback{gain}")
    if r.trunk != "compliant":
        parts.append(f"{r.trunk} trunk")
    if r.impose is not None:
        parts.append(f"{r.impose} imposed")
    if r.reach:
        parts.append("reach reflex on")
    return ", ".join(parts)


class _Group(click.Group):
    command_class = Command


@main.group(cls=_Group)
def robot() -> None:
    """The model's legs on a MuJoCo quadruped (needs the 'robot' extra)."""


@robot.command("run")
@_common
@click.option("--omega", type=REAL, default=1.5, show_default=True)
@click.option("--t-end", type=REAL, default=200.0, show_default=True, help="model time units")
@click.option("--window", type=REAL, default=None, help="analysis window [default: t_end/2]")
@click.option("--video", type=click.Path(dir_okay=False), help="write a .gif or .mp4 of the end")
@click.option("--video-seconds", type=REAL, default=6.0, show_default=True)
@click.option("--fps", type=COUNT, default=25, show_default=True)
@click.option(
    "--slow-motion",
    type=COUNT,
    default=None,
    help="times slower than robot time (1-100) [default: a stride in 12 frames or more]",
)
def run_cmd(
    preset: str,
    body: str,
    feedback: str | None,
    load_gain: float,
    trunk: str,
    impose: str | None,
    seed: int,
    time_scale: float | None,
    stiffness_scale: float,
    damping_scale: float,
    sets: tuple[str, ...],
    reach: bool | None,
    as_json: bool,
    progress: bool | None,
    omega: float,
    t_end: float,
    window: float | None,
    video: str | None,
    video_seconds: float,
    fps: int,
    slow_motion: int | None,
) -> None:
    """Run the robot at one ω: gait from the feet's contacts, speed, cost of transport."""
    from ..checks import refuse

    rb = _robot()
    video = out_target("--video", video, (".gif", ".mp4"))  # before any work
    if not 1 <= fps <= 60:
        raise refuse("--fps", fps, "1 <= fps <= 60")
    if not 0 < video_seconds <= 60:
        raise refuse("--video-seconds", video_seconds, "0 < seconds <= 60")
    if slow_motion is not None and not 1 <= slow_motion <= 100:
        raise refuse("--slow-motion", slow_motion, "1 <= slow-motion <= 100")
    _, kw = _settings(
        progress,
        t_end,
        time_scale,
        stiffness_scale,
        damping_scale,
        sets,
        reach,
        {"feedback": feedback, "load_gain": load_gain, "trunk": trunk, "impose": impose},
    )
    with _bar_stopped(kw):
        r = rb.run(
            preset,
            omega,
            t_end=t_end,
            body=body,
            seed=seed,
            window=window,
            video=video,
            video_seconds=video_seconds,
            fps=fps,
            slow_motion=slow_motion,
            throw=True,
            **kw,
        )
    d = r.to_dict()
    if video is not None:
        d["video"] = video
    if as_json:
        emit_json(d)
        return
    click.echo(
        f"{r.params.label()} robot, {_describe(r)}, ω = {omega:g}, seed {seed}: "
        f"{r.gait.gait} from the contacts ({r.phase_gait.gait} from the phases)"
    )
    click.echo(
        "  duty factor "
        + ", ".join(f"{x:.2f}" for x in r.gait.duty_factor)
        + f"; stride {r.gait.stride_period:.2f}; speed {r.speed:.3f} m/s "
        f"(Froude {r.froude:.3f}); cost of transport {r.cost_of_transport:.2f}"
    )
    if r.fell:
        click.echo(f"  fell at t = {r.fell_at:.1f}")


@robot.command("ramp")
@_common
@click.option("--from", "omega_lo", type=REAL, default=0.4, show_default=True)
@click.option("--to", "omega_hi", type=REAL, default=3.0, show_default=True)
@click.option("--rate", type=REAL, default=0.005, show_default=True, help="dω/dt (model units)")
@click.option("--width", type=REAL, default=40.0, show_default=True, help="analysis window")
@click.option("--step", type=REAL, default=20.0, show_default=True, help="window spacing")
def ramp_cmd(
    preset: str,
    body: str,
    feedback: str | None,
    load_gain: float,
    trunk: str,
    impose: str | None,
    seed: int,
    time_scale: float | None,
    stiffness_scale: float,
    damping_scale: float,
    sets: tuple[str, ...],
    reach: bool | None,
    as_json: bool,
    progress: bool | None,
    omega_lo: float,
    omega_hi: float,
    rate: float,
    width: float,
    step: float,
) -> None:
    """Ramp ω up and back down on the robot; its transitions, as ``hysteresis`` gives them."""
    rb = _robot()
    omega_from, omega_to = omega_lo, omega_hi
    total = 2 * abs(omega_to - omega_from) / rate if rate > 0 else 0.0
    _, kw = _settings(
        progress,
        total,
        time_scale,
        stiffness_scale,
        damping_scale,
        sets,
        reach,
        {"feedback": feedback, "load_gain": load_gain, "trunk": trunk, "impose": impose},
    )
    with _bar_stopped(kw):
        sw = rb.ramp(
            preset,
            omega_range=(omega_from, omega_to),
            rate=rate,
            throw=True,
            body=body,
            seed=seed,
            width=width,
            step=step,
            **kw,
        )
    if as_json:
        emit_json({**sw.to_dict(), "rate": rate, "from": omega_from, "to": omega_to})
        return
    click.echo(
        f"{sw.run.params.label()} robot, {_describe(sw.run)}: ω {omega_from:g} → {omega_to:g} → "
        f"{omega_from:g} at rate {rate:g}, seed {seed}"
    )
    echo_transitions(sw.transitions, sw.widths())
    if sw.run.fell:
        click.echo(f"  fell at t = {sw.run.fell_at:.1f}")


# The old name of `robot ramp`, kept for one release (hidden; click says it is deprecated).
_sweep_alias = copy.copy(ramp_cmd)
_sweep_alias.hidden = True
_sweep_alias.deprecated = True
robot.add_command(_sweep_alias, "sweep")


@robot.command("grid")
@click.argument("spec_file", metavar="SPEC.toml", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default="robot-grid", show_default=True)
@click.option(
    "--processes",
    type=COUNT,
    default=0,
    show_default=True,
    help="local worker processes (0: one per core)",
)
@click.option("--workers", type=COUNT, help="start a local dask.distributed cluster of N workers")
@click.option("--scheduler", help="address of a dask.distributed scheduler (tcp://host:8786)")
@click.option("--resume", is_flag=True, help="finish a stopped grid; recompute nothing stored")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def grid_cmd(
    spec_file: str,
    out: str,
    processes: int,
    workers: int | None,
    scheduler: str | None,
    resume: bool,
    as_json: bool,
    progress: bool | None,
) -> None:
    """Run the robot at every point of SPEC.toml's grid into OUT/robot.zarr (resumable).

    Every core by default, or on Dask. Ctrl-C keeps every finished run;
    --resume finishes the grid.
    """
    from ..robot.grid import grid, load_grid_spec, summary

    spec = load_grid_spec(spec_file)  # refused before MuJoCo is looked for
    _robot()
    show = sys.stderr.isatty() if progress is None else progress
    ds = grid(
        spec,
        out,
        resume=resume,
        processes=processes,
        workers=workers,
        scheduler=scheduler,
        progress=show,
    )
    rows = summary(ds)
    if as_json:
        emit_json(
            {
                "out": out,
                "store": str(Path(out) / "robot.zarr"),
                "runs": spec.n_runs,
                "digest": spec.digest(),
                "points": rows,
            }
        )
        return
    click.echo(f"{spec.n_runs} robot runs in {Path(out) / 'robot.zarr'}")
    axes = list(spec.axes())
    for row in rows:
        where = ", ".join(f"{a} = {row[a]}" for a in axes)
        gaits = ", ".join(f"{g} {n}" for g, n in sorted(row["gaits"].items(), key=lambda x: -x[1]))
        speed = "-" if row["speed"] is None else f"{row['speed']:.3f} m/s"
        cot = "-" if row["cost_of_transport"] is None else f"{row['cost_of_transport']:.2f}"
        fell = f", fell {row['fell']}" if row["fell"] else ""
        click.echo(f"  {where}: {gaits}; speed {speed}, CoT {cot}{fell}")
