"""``gaitmodes sweep``: a grid of runs into a store, a gait map, resumable."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import click

from ..checks import refuse
from .app import main
from .options import (
    COUNT,
    Choice,
    emit_json,
    format_duration,
    format_size,
    plot_target,
    write_figure,
)
from .terminal import interrupt_code, interrupted_line


@main.command()
@click.argument("spec_file", metavar="SPEC.toml", required=False, type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default="sweep", show_default=True)
@click.option("--scheduler", help="address of a dask.distributed scheduler (tcp://host:8786)")
@click.option("--workers", type=COUNT, help="start a local dask.distributed cluster of N workers")
@click.option("--resume", is_flag=True, help="finish a stopped sweep; recompute nothing stored")
@click.option(
    "--verify",
    "verify_dir",
    metavar="DIR",
    type=click.Path(file_okay=False),
    help="check every stored chunk of DIR against its checksum (no SPEC needed)",
)
@click.option("--yes", is_flag=True, help="run a sweep above 10^7 runs or a 10 GB store")
@click.option("--threads", type=COUNT, default=0, show_default=True, help="engine threads (local)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="gait map (.png/.svg/.pdf)")
@click.option(
    "--hildebrand", type=click.Path(dir_okay=False), help="duty factor against limb phase"
)
@click.option(
    "--format",
    "fmt",
    type=Choice(["zarr", "netcdf"]),
    default="zarr",
    show_default=True,
    help="netcdf: also write OUT/sweep.nc when done",
)
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def sweep(
    spec_file: str | None,
    out: str,
    scheduler: str | None,
    workers: int | None,
    resume: bool,
    verify_dir: str | None,
    yes: bool,
    threads: int,
    as_json: bool,
    plot: str | None,
    hildebrand: str | None,
    fmt: str,
    progress: bool | None,
) -> None:
    """Run the sweep of SPEC.toml into OUT/sweep.zarr (resumable; local or on Dask).

    Ctrl-C keeps every finished chunk; --resume finishes the sweep. --verify
    DIR checks a stored sweep and exits 1 if a chunk is damaged.
    """
    from collections import Counter

    from ..files import check_folder
    from ..gait import GAITS
    from ..result import STATUS
    from ..sweeps import load_spec, plan, verify
    from ..sweeps import sweep as run

    if verify_dir is not None:
        report = verify(verify_dir)
        if as_json:
            emit_json(report)
        else:
            click.echo(
                f"{report['out']}: {report['ok']} of {report['done']} stored chunks intact, "
                f"{len(report['damaged'])} damaged, {len(report['missing'])} not run "
                f"(of {report['chunks']})"
            )
        if report["damaged"]:
            click.echo(
                f"error: {len(report['damaged'])} damaged chunks; "
                "'gaitmodes sweep SPEC.toml --out DIR --resume' recomputes them",
                err=True,
            )
            sys.exit(1)
        return
    if spec_file is None:
        raise refuse("SPEC.toml", None, "a sweep spec file (or --verify DIR)")
    if scheduler and workers:
        raise refuse("--workers", workers, "no --workers with --scheduler (give one or the other)")
    plot = plot_target("--plot", plot)
    hildebrand = plot_target("--hildebrand", hildebrand)
    check_folder("--out", out, create=True)  # before the plan: a refusal is its one line
    spec = load_spec(spec_file)
    cost = plan(spec, threads)
    show = sys.stderr.isatty() if progress is None else progress
    if show or not as_json:
        click.echo(
            f"{cost['n_runs']} runs in {cost['n_chunks']} chunks, a store of about "
            f"{format_size(cost['store_bytes'])}, about {format_duration(cost['estimated_s'])} on "
            f"{threads or os.cpu_count()} cores",
            err=True,
        )
    try:
        ds = run(
            spec,
            out,
            resume=resume,
            scheduler=scheduler,
            workers=workers,
            threads=threads,
            progress=show,
            format="netcdf" if fmt == "netcdf" else "zarr",
            yes=yes,
        )
    except KeyboardInterrupt:
        click.echo(
            f"{interrupted_line()}: the finished chunks are stored in {out}; "
            f"'gaitmodes sweep {spec_file} --out {out} --resume' finishes the sweep",
            err=True,
        )
        sys.exit(interrupt_code())
    status = ds["status"].values.ravel()
    codes = Counter(int(c) for c in ds["gait"].values.ravel()[status == 0])
    summary: dict[str, Any] = {
        "out": str(Path(out) / ("sweep.nc" if fmt == "netcdf" else "sweep.zarr")),
        "dims": {k: len(v) for k, v in spec.axes().items()} | {"seed": spec.run.seeds},
        "n_runs": spec.n_runs,
        "gaits": {GAITS[c]: n for c, n in sorted(codes.items())},
        "failed": int((status == 1).sum()),
        "spec_digest": spec.digest(),
    }
    for code, name in ((1, STATUS[1]), (-1, "not run")):
        if (status == code).any():
            summary["gaits"][name] = int((status == code).sum())
    if plot:
        summary["plot"] = plot
    if hildebrand:
        summary["hildebrand"] = hildebrand
    if as_json:
        emit_json(summary)
    if plot:
        from ..plot import gait_map_1d, gait_map_2d, save_figure

        axes = [k for k in spec.axes() if len(spec.axes()[k]) > 1]
        axes.sort(key=lambda k: k != "omega")  # ω across when it is swept

        def draw_map(path: str) -> None:
            fig = gait_map_2d(ds, axes[0], axes[1]) if len(axes) >= 2 else gait_map_1d(ds, axes[0])
            save_figure(fig, path)

        write_figure("--plot", plot, draw_map)
    if hildebrand:
        from ..plot import hildebrand as hildebrand_plot
        from ..plot import save_figure

        write_figure("--hildebrand", hildebrand, lambda p: save_figure(hildebrand_plot(ds), p))
    if as_json:
        return
    click.echo(f"{summary['n_runs']} runs -> {summary['out']}")
    for g, n in summary["gaits"].items():
        click.echo(f"  {g:>18}: {n / summary['n_runs']:.3f}")
