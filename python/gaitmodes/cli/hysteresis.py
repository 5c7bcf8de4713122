"""``gaitmodes hysteresis``: the paper's up-and-down sweep of ω and its transitions."""

from __future__ import annotations

import sys

import click

from .app import main
from .options import (
    COUNT,
    METHOD_CHOICE,
    PRESET_CHOICE,
    REAL,
    echo_transitions,
    emit_json,
    parse_init,
    parse_sets,
    plot_target,
    write_figure,
)


@main.command()
@click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True)
@click.option("--sigma", type=REAL, default=None, help="noise intensity [default: 0.01]")
@click.option("--seed", type=COUNT, default=1, show_default=True)
@click.option("--rate", type=REAL, default=1e-4, show_default=True, help="dω/dt of the sweep")
@click.option(
    "--from",
    "--omega-min",
    "omega_lo",
    type=REAL,
    default=0.35,
    show_default=True,
    help="ω the ramp starts and ends at (--omega-min: its old name, deprecated)",
)
@click.option(
    "--to",
    "--omega-max",
    "omega_hi",
    type=REAL,
    default=3.0,
    show_default=True,
    help="ω the ramp turns at (--omega-max: its old name, deprecated)",
)
@click.option("--dt", type=REAL, default=0.01, show_default=True)
@click.option("--method", type=METHOD_CHOICE, default="euler", show_default=True)
@click.option("--width", type=REAL, default=200.0, show_default=True, help="analysis window")
@click.option("--step", type=REAL, default=100.0, show_default=True, help="window spacing")
@click.option("--init", "init", default="stance", show_default=True, help="as for simulate")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="sweep figure (.png/.svg/.pdf)")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def hysteresis(
    preset: str,
    sigma: float | None,
    seed: int,
    rate: float,
    omega_lo: float,
    omega_hi: float,
    dt: float,
    method: str,
    width: float,
    step: float,
    init: str,
    sets: tuple[str, ...],
    as_json: bool,
    plot: str | None,
    progress: bool | None,
) -> None:
    """One up-and-down ω ramp: the gait along it and where it changes."""
    from ..ramps import hysteresis as run

    plot = plot_target("--plot", plot)
    over = parse_sets(sets)
    # --sigma wins over --set sigma=, as for simulate; 0.01 if neither is given.
    set_sigma = over.pop("sigma", 0.01)
    sigma = set_sigma if sigma is None else sigma
    [sweep] = run(
        preset,
        sigma=sigma,
        seed=seed,
        rate=rate,
        omega_range=(omega_lo, omega_hi),
        dt=dt,
        method=method,
        width=width,
        step=step,
        init=parse_init(init),
        record_every=10 if plot else None,
        progress=sys.stderr.isatty() if progress is None else progress,
        **over,
    )
    d = {**sweep.to_dict(), "dt": dt, "method": method, "rate": rate}
    if plot:
        d["plot"] = plot
    if as_json:
        emit_json(d)
    if plot:
        from ..plot import save_figure, sweep_figure

        write_figure("--plot", plot, lambda p: save_figure(sweep_figure(sweep, sweep.result[0]), p))
    if as_json:
        return
    click.echo(
        f"{sweep.params.label()}: ω {omega_lo:g} → {omega_hi:g} → {omega_lo:g} at rate "
        f"{rate:g}, σ = {sigma:g}, {method}, dt = {dt:g}, seed {seed}"
    )
    echo_transitions(sweep.transitions, sweep.widths())
