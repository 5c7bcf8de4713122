"""``gaitmodes continue``: branches of periodic orbits against a parameter, with bifurcations."""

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
    parse_sets,
    plot_target,
    write_figure,
)


@main.command(name="continue")
@click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True)
@click.option(
    "--param",
    type=Choice(["omega", "g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B"]),
    default="omega",
    show_default=True,
)
@click.option("--from", "param_lo", type=REAL, default=0.3, show_default=True)
@click.option("--to", "param_hi", type=REAL, default=5.0, show_default=True)
@click.option("--step", type=REAL, default=0.1, show_default=True, help="first arclength step")
@click.option(
    "--omega", type=REAL, default=1.5, show_default=True, help="when --param is not omega"
)
@click.option("--method", type=Choice(["rk4", "heun", "euler"]), default="rk4", show_default=True)
@click.option("--steps", type=COUNT, default=200, show_default=True, help="steps per period")
@click.option("--threads", type=COUNT, default=2, show_default=True)
@click.option(
    "--switch/--no-switch",
    default=True,
    show_default=True,
    help="follow the branch crossing each branch point too",
)
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option(
    "--plot", type=click.Path(dir_okay=False), help="bifurcation diagram (.png/.svg/.pdf)"
)
def continue_(
    preset: str,
    param: str,
    param_lo: float,
    param_hi: float,
    step: float,
    omega: float,
    method: str,
    steps: int,
    threads: int,
    switch: bool,
    sets: tuple[str, ...],
    as_json: bool,
    plot: str | None,
) -> None:
    """Follow each gait's branch of orbits in --param from --from to --to."""
    from ..branches import continuation

    plot = plot_target("--plot", plot)
    over = parse_sets(sets)
    if "n" in over:
        over["coupling"] = over.pop("n")
    c = continuation(
        preset,
        param=param,
        param_range=(param_lo, param_hi),
        step=step,
        omega=omega,
        method=method,
        steps=steps,
        threads=threads,
        switch=switch,
        **over,
    )
    d = c.to_dict()
    if plot:
        from ..plot import bifurcation_diagram, save_figure

        d["plot"] = plot
        if as_json:
            emit_json(d)
        write_figure("--plot", plot, lambda p: save_figure(bifurcation_diagram(c, title=preset), p))
        if as_json:
            return
    if as_json:
        emit_json(d)
        return

    console = terminal.console()
    for k, b in enumerate(c.branches):
        stable = [p.value for p in b.points if p.stable]
        span = (
            f"stable for {param} in [{min(stable):.4g}, {max(stable):.4g}]"
            if stable
            else "never stable"
        )
        origin = (
            f" (off the {c.branches[b.parent].gait} branch at {param} = {b.switched_at:.5g})"
            if b.parent is not None and b.switched_at is not None
            else ""
        )
        console.print(f"[bold]{b.gait}[/bold]{origin}: {len(b.points)} points, {span}")
        for x in c.bifurcations:
            if x.branch == k:
                extra = f" ({x.reason})" if x.reason is not None else ""
                if x.type != "end" and not x.located:
                    extra += f" (not located: bracket {x.width:.1e} wide)"
                console.print(f"  {x.type} at {param} = {x.value:.5g}{extra}")
    if plot:
        echo_written(console, "bifurcation diagram", plot)
