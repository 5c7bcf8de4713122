"""``gaitmodes reproduce``: the paper, claim by claim, as a report."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .app import main


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="report", show_default=True)
@click.option("--quick", is_flag=True, help="reduced report (about 20 s on two idle cores; README)")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def reproduce(out: str, quick: bool, progress: bool | None) -> None:
    """Reproduce the paper claim by claim: HTML, Markdown, JSON and figures in OUT."""
    from ..files import check_folder
    from ..reproduce import reproduce as run

    check_folder("--out", out, create=True)
    show = sys.stderr.isatty() if progress is None else progress
    data = run(out, quick=quick, progress=show)
    for c in data["claims"]:
        click.echo(f"{c['verdict']:>14}  {c['claim']}")
    click.echo(f"report: {Path(out) / 'index.html'}  ({data['elapsed_s']} s)")
