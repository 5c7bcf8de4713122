"""``gaitmodes ensemble``: N runs from random starts, the fraction in each gait."""

from __future__ import annotations

import sys
from typing import Any

import click

from . import terminal
from .app import main
from .options import (
    COUNT,
    REAL,
    common_options,
    emit_json,
    fail_with,
    fmt,
    model_overrides,
    parse_init,
    parse_omega,
)
from .terminal import interrupt_code, interrupted_line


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
@click.option(
    "--fail-at",
    type=REAL,
    default=1.0,
    show_default=True,
    help="exit 1 when at least this share of the runs went non-finite (1: every run)",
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
    fail_at: float,
) -> None:
    """Integrate N runs from random starts; report the fraction in each gait.

    Ctrl-C stops within one chunk of trajectories and exits 130, printing
    nothing unless --partial asks for what finished. When at least --fail-at
    of the runs went non-finite (by default all of them), the results are
    printed and the exit code is 1.
    """
    from ..checks import real

    fail_at = real("--fail-at", fail_at, low=0, low_open=True, high=1, why="a share of the runs")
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
        click.echo(f"{interrupted_line()} after {done} of {n} trajectories", err=True)
        if not isinstance(exc.partial, Tally) or not partial:
            sys.exit(interrupt_code())
        ens = exc.partial
    interrupted = len(ens) < n
    summary = ens.summary()
    out = ens.to_dict()
    if as_json:
        emit_json(out)
        if interrupted:
            sys.exit(interrupt_code())
        _fail_above(summary, fail_at)
        return
    from rich.table import Table

    console = terminal.console()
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
        sys.exit(interrupt_code())
    _fail_above(summary, fail_at)


def _fail_above(summary: dict[str, Any], fail_at: float) -> None:
    """Exit 1 (a numerical failure) when at least ``fail_at`` of the runs failed."""
    n, bad = summary["n"], summary["n_failed"]
    if n and bad / n >= fail_at:
        fail_with(
            1,
            f"error: {bad} of {n} runs went non-finite ({bad / n:.0%}; --fail-at = {fail_at:g}); "
            "lower --dt or check the parameters",
        )
