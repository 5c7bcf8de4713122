"""``gaitmodes curves``: where the branches change stability in the plane of ω and a parameter."""

from __future__ import annotations

import click

from . import terminal
from .app import main
from .options import (
    COUNT,
    PRESET_CHOICE,
    REAL,
    Choice,
    echo_written,
    emit_json,
    plot_target,
    write_figure,
)


@main.command()
@click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True)
@click.option(
    "--param",
    type=Choice(["delta_gamma", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B"]),
    default="delta_gamma",
    show_default=True,
    help="the second parameter (delta_gamma: gamma_P - gamma_T at their sum)",
)
@click.option("--from", "omega_lo", type=REAL, default=0.5, show_default=True, help="omega from")
@click.option("--to", "omega_hi", type=REAL, default=4.5, show_default=True, help="omega to")
@click.option(
    "--from2", "param_lo", type=REAL, default=-0.4, show_default=True, help="--param from"
)
@click.option("--to2", "param_hi", type=REAL, default=0.4, show_default=True, help="--param to")
@click.option("--steps", type=COUNT, default=200, show_default=True, help="steps per period")
@click.option("--threads", type=COUNT, default=2, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="the curves (.png/.svg/.pdf)")
def curves(
    preset: str,
    param: str,
    omega_lo: float,
    omega_hi: float,
    param_lo: float,
    param_hi: float,
    steps: int,
    threads: int,
    as_json: bool,
    plot: str | None,
) -> None:
    """Follow each stability change of the gaits' branches in omega and --param."""
    from ..curves import bifurcation_curves

    plot = plot_target("--plot", plot)
    c = bifurcation_curves(
        preset,
        param=param,
        omega_range=(omega_lo, omega_hi),
        param_range=(param_lo, param_hi),
        steps=steps,
        threads=threads,
    )
    d = c.to_dict()
    if plot:
        from ..plot import plane_diagram, save_figure

        d["plot"] = plot
        write_figure(
            "--plot",
            plot,
            lambda p: save_figure(plane_diagram(c, rows=[(preset, c.base)], title=preset), p),
        )
    if as_json:
        emit_json(d)
        return

    console = terminal.console()
    for k in c.curves:
        console.print(
            f"[bold]{k.gait}[/bold] {k.kind}: {len(k.omega)} points, omega "
            f"{min(k.omega):.4g}–{max(k.omega):.4g}, {param} {min(k.second):.4g}–"
            f"{max(k.second):.4g} ({'; '.join(k.ends)})"
        )
    if plot:
        echo_written(console, "curves", plot)
