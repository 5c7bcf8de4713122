"""``gaitmodes demo``: three footfall diagrams of the horse."""

from __future__ import annotations

import json

import click

from ..jsonable import json_ready
from .app import main
from .options import REAL, fmt


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="demo", show_default=True)
@click.option("--t-end", type=REAL, default=10_000.0, show_default=True)
def demo(out: str, t_end: float) -> None:
    """The horse at ω = 0.7, 1.5, 3.0: footfall diagrams and a summary."""
    from ..files import check_folder, write_text
    from ..plot import save_footfall
    from ..simulation import simulate as run

    path = check_folder("--out", out, create=True)
    path.mkdir(parents=True, exist_ok=True)
    summary = []
    for omega in (0.7, 1.5, 3.0):
        sim = run("horse", omega, t_end=t_end, seed=1, throw=True)
        stem = path / f"horse_omega{omega:g}"
        for ext in (".png", ".svg"):
            save_footfall(sim, str(stem) + ext, window=(sim.spec.t_end - 30.0, sim.spec.t_end))
        d = sim.to_dict()
        summary.append(d)
        click.echo(
            f"horse ω = {omega}: {d['gait']}  duty factor {fmt(sim.gait.duty_factor)}  "
            f"lag {fmt(sim.gait.phase_lag)}  -> {stem}.png"
        )
    write_text(path / "summary.json", json.dumps(json_ready(summary), indent=2))
    click.echo(f"wrote {path / 'summary.json'}")
