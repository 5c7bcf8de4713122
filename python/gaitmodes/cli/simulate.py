"""``gaitmodes simulate``: one run, its gait, a footfall diagram, a saved state."""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

import click
from click.core import ParameterSource

from ..checks import refuse
from ..model import LEGS, as_params
from . import terminal
from .app import main
from .options import (
    REAL,
    common_options,
    echo_written,
    emit_json,
    fmt,
    model_overrides,
    out_target,
    parse_init,
    parse_omega,
    plot_target,
    write_figure,
)


@main.command()
@common_options
@click.option("--plot", type=click.Path(dir_okay=False), help="footfall diagram (.png/.svg/.pdf)")
@click.option(
    "--plot-span", type=REAL, default=30.0, show_default=True, help="time span drawn, at the end"
)
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
@click.option(
    "--from-state",
    type=click.Path(dir_okay=False),
    help="continue the run a --save-state file holds (to --t-end; its seed unless --seed)",
)
@click.option(
    "--save-state", type=click.Path(dir_okay=False), help="write where the run ended (.npz)"
)
def simulate(
    preset: str,
    omega: str,
    t_end: float,
    dt: float,
    sigma: float | None,
    seed: int,
    window: float | None,
    method: str,
    init: str,
    sets: tuple[str, ...],
    as_json: bool,
    plot: str | None,
    plot_span: float,
    progress: bool | None,
    from_state: str | None,
    save_state: str | None,
) -> None:
    """Integrate one run and report its gait over the last WINDOW time units.

    --save-state writes where the run ended; --from-state goes on from such a
    file to --t-end, with the bits one longer run would have given.
    """
    from ..simulation import simulate as run
    from ..state import RunState

    plot = plot_target("--plot", plot)
    save_state = out_target("--save-state", save_state, (".npz",))
    state = None if from_state is None else RunState.load(from_state, "--from-state")
    if state is not None and len(state) != 1:
        raise refuse("--from-state", from_state, "the state of one run (simulate --save-state)")
    over = model_overrides(sigma, sets)
    model: Any = preset
    if state is not None and state.model is not None:
        ctx = click.get_current_context()
        asked = ctx.get_parameter_source("preset") != ParameterSource.DEFAULT or over
        if not asked:
            model = state.model  # the state's own model, as it was saved
        elif as_params(preset, over) != state.model:
            click.echo(
                f"note: --from-state was saved from a run of {state.model.label()}; "
                f"continuing with {as_params(preset, over).label()}, as asked",
                err=True,
            )
        # Said here (or continued as saved): no warning of the API's as well.
        state = dataclasses.replace(state, model=as_params(model, over))
    sim = run(
        model,
        parse_omega(omega),
        t_end=t_end,
        dt=dt,
        seed=seed,
        window=window,
        method=method,
        init=parse_init(init),
        record="window" if plot else "none",
        progress=sys.stderr.isatty() if progress is None else progress,
        state=state,
        throw=True,
        **over,
    )
    d = sim.to_dict()
    if save_state:
        sim.state.save(save_state)  # a fault of the write: exit 74, nothing partial left
        d["state_file"] = save_state
    if plot:
        from ..plot import save_footfall

        t1 = sim.spec.t_end
        span = (t1 - min(plot_span, sim.spec.window), t1)
        if as_json:  # the results first: a figure that fails never loses them
            emit_json({**d, "plot": plot})
        write_figure("--plot", plot, lambda p: save_footfall(sim, p, window=span))
    if as_json:
        if not plot:
            emit_json(d)
        return
    g = sim.gait
    from rich.table import Table

    console = terminal.console()
    seq = f" ({g.sequence} sequence)" if g.sequence else ""
    console.print(
        f"[bold]{g.gait}{seq}[/bold]   {sim.params_label()}, ω = {d['omega']}, "
        f"{method}, dt = {dt}, t = [{g.window[0]:g}, {g.window[1]:g}]"
    )
    table = Table("", *LEGS)
    table.add_row("duty factor", *fmt(g.duty_factor).split("  "))
    table.add_row("lag behind LF", *fmt(g.phase_lag).split("  "))
    table.add_row("lock", *fmt(g.lock, 3).split("  "))
    table.add_row("stride period", *fmt(g.stride_periods, 3).split("  "))
    console.print(table)
    amp = d["mode_amplitude"]
    console.print(
        f"stride period {fmt([g.stride_period], 3)}   limb phase {fmt([g.limb_phase], 3)}   "
        f"mode amplitude P {fmt([amp['P']], 3)}  T {fmt([amp['T']], 3)}  B {fmt([amp['B']], 3)}"
    )
    if plot:
        echo_written(console, "footfall diagram", plot)
