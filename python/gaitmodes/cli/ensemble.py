"""``gaitmodes ensemble``: N runs from random starts, the fraction in each gait."""

from __future__ import annotations

import sys

import click

from .app import main
from .options import (
    COUNT,
    common_options,
    emit_json,
    fmt,
    model_overrides,
    parse_init,
    parse_omega,
)


@main.command()
@common_options
@click.option("--n", "n", type=COUNT, default=4096, show_default=True, help="trajectories")
@click.option("--threads", type=COUNT, default=0, show_default=True, help="0: all cores")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
@click.option(
    "--partial",
    is_flag=True,
    help="on Ctrl-C, print the trajectories that finished (the exit code stays 130)",
)
def ensemble(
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
    n: int,
    threads: int,
    progress: bool | None,
    partial: bool,
) -> None:
    """Integrate N runs from random starts; report the fraction in each gait.

    Ctrl-C stops within one chunk of trajectories and exits 130, printing
    nothing unless --partial asks for what finished.
    """
    from ..errors import Interrupted
    from ..result import Tally
    from ..simulation import ensemble as run

    show = sys.stderr.isatty() if progress is None else progress
    try:
        ens = run(
            preset,
            parse_omega(omega),
            n=n,
            t_end=t_end,
            dt=dt,
            seed=seed,
            window=window,
            method=method,
            init=parse_init(init),
            threads=threads,
            progress=show,
            # Streamed: each trajectory's gait is kept, its events dropped
            # (memory bounded whatever n). With --partial, chunks of 256.
            keep="summary",
            chunk=min(n, 256) if partial or show else None,
            **model_overrides(sigma, sets),
        )
    except Interrupted as exc:
        done = len(exc.partial) if exc.partial is not None else 0
        click.echo(f"interrupted after {done} of {n} trajectories", err=True)
        if not isinstance(exc.partial, Tally) or not partial:
            sys.exit(130)
        ens = exc.partial
    interrupted = len(ens) < n
    summary = ens.summary()
    out = ens.to_dict()
    if as_json:
        emit_json(out)
        if interrupted:
            sys.exit(130)
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(
        f"{summary['n']} trajectories, {ens.params[0].label()}, ω = {out.get('omega')}, "
        f"{method}, dt = {dt}, failed {summary['n_failed']}"
    )
    table = Table("gait", "fraction", "count", "duty factor (LF RF LH RH)", "stride period")
    for gait, v in summary["gaits"].items():
        table.add_row(
            gait,
            f"{v['fraction']:.3f}",
            str(v["count"]),
            fmt(v["duty_factor"]),
            fmt([v["stride_period"]], 3),
        )
    console.print(table)
    if interrupted:
        console.print(f"partial: {len(ens)} of {n} trajectories (interrupted)")
        sys.exit(130)
