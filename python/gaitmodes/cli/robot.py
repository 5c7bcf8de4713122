"""``gaitmodes robot run|sweep``: the model's legs on a MuJoCo quadruped."""

from __future__ import annotations

import sys
from typing import Any

import click

from ..checks import MissingExtra
from .app import main
from .options import (
    COUNT,
    PRESET_CHOICE,
    REAL,
    _Choice,
    _Command,
    _emit_json,
    echo_transitions,
    parse_sets,
)

BODY_CHOICE = _Choice(["physics", "model"])


def _robot() -> Any:
    from .. import robot

    try:
        robot._mujoco()
    except MissingExtra:
        raise MissingExtra(f"the robot needs the 'robot' extra (MuJoCo): {robot.INSTALL}") from None
    return robot


def _progress(enabled: bool, total: float) -> Any:
    if not enabled:
        return None

    def show(t: float) -> None:
        click.echo(f"\r  t = {t:8.1f} / {total:g}", nl=False, err=True)

    return show


def _common(f: Any) -> Any:
    for opt in reversed(
        [
            click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True),
            click.option("--body", type=BODY_CHOICE, default="physics", show_default=True),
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
) -> tuple[bool, dict[str, Any]]:
    """Whether progress shows, and the keyword arguments both commands pass."""
    show = sys.stderr.isatty() if progress is None else progress
    kw: dict[str, Any] = {
        "progress": _progress(show, total),
        "stiffness_scale": stiffness_scale,
        "damping_scale": damping_scale,
        "reach": reach,
        **parse_sets(sets),
    }
    if time_scale is not None:
        kw["time_scale"] = time_scale
    return show, kw


class _Group(click.Group):
    command_class = _Command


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
def run_cmd(
    preset: str,
    body: str,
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
) -> None:
    """Run the robot at one ω: gait from the feet's contacts, speed, cost of transport."""
    from ..checks import refuse

    rb = _robot()
    if video is not None and not video.endswith((".gif", ".mp4")):
        raise refuse("--video", video, "a path ending in .gif or .mp4")
    if not 1 <= fps <= 60:
        raise refuse("--fps", fps, "1 <= fps <= 60")
    if not 0 < video_seconds <= 60:
        raise refuse("--video-seconds", video_seconds, "0 < seconds <= 60")
    show, kw = _settings(progress, t_end, time_scale, stiffness_scale, damping_scale, sets, reach)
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
        **kw,
    )
    if show:
        click.echo("", err=True)
    d = r.to_dict()
    if video is not None:
        d["video"] = video
    if as_json:
        _emit_json(d)
        return
    click.echo(
        f"{r.params.label()} robot, body {body}, ω = {omega:g}, seed {seed}: "
        f"{r.gait.gait} from the contacts ({r.phase_gait.gait} from the phases)"
        + (", reach reflex on" if r.reach else "")
    )
    click.echo(
        "  duty factor "
        + ", ".join(f"{x:.2f}" for x in r.gait.duty_factor)
        + f"; stride {r.gait.stride_period:.2f}; speed {r.speed:.3f} m/s; "
        f"cost of transport {r.cost_of_transport:.2f}"
    )
    if r.fell:
        click.echo(f"  fell at t = {r.fell_at:.1f}")


@robot.command("sweep")
@_common
@click.option("--from", "omega_from", type=REAL, default=0.4, show_default=True)
@click.option("--to", "omega_to", type=REAL, default=3.0, show_default=True)
@click.option("--rate", type=REAL, default=0.005, show_default=True, help="dω/dt (model units)")
@click.option("--width", type=REAL, default=40.0, show_default=True, help="analysis window")
@click.option("--step", type=REAL, default=20.0, show_default=True, help="window spacing")
def sweep_cmd(
    preset: str,
    body: str,
    seed: int,
    time_scale: float | None,
    stiffness_scale: float,
    damping_scale: float,
    sets: tuple[str, ...],
    reach: bool | None,
    as_json: bool,
    progress: bool | None,
    omega_from: float,
    omega_to: float,
    rate: float,
    width: float,
    step: float,
) -> None:
    """Ramp ω up and back down on the robot; its transitions, as ``hysteresis`` gives them."""
    rb = _robot()
    total = 2 * abs(omega_to - omega_from) / rate if rate > 0 else 0.0
    show, kw = _settings(progress, total, time_scale, stiffness_scale, damping_scale, sets, reach)
    sw = rb.sweep(
        preset,
        omega_from=omega_from,
        omega_to=omega_to,
        rate=rate,
        body=body,
        seed=seed,
        width=width,
        step=step,
        **kw,
    )
    if show:
        click.echo("", err=True)
    if as_json:
        _emit_json({**sw.to_dict(), "rate": rate, "from": omega_from, "to": omega_to})
        return
    click.echo(
        f"{sw.run.params.label()} robot, body {body}: ω {omega_from:g} → {omega_to:g} → "
        f"{omega_from:g} at rate {rate:g}, seed {seed}"
    )
    echo_transitions(sw.transitions, sw.widths())
    if sw.run.fell:
        click.echo(f"  fell at t = {sw.run.fell_at:.1f}")
