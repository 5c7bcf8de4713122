"""``gaitmodes orbit``: a periodic orbit at one ω, its Floquet multipliers and symmetry."""

from __future__ import annotations

import click

from . import terminal
from .app import main
from .options import COUNT, PRESET_CHOICE, REAL, Choice, emit_json, fmt, parse_sets


@main.command()
@click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True)
@click.option("--omega", type=REAL, default=1.5, show_default=True)
@click.option(
    "--gait",
    type=Choice(
        [
            "walk",
            "trot",
            "pace",
            "bound",
            "pronk",
            "half-bound",
            "transverse-gallop",
            "rotary-gallop",
        ]
    ),
    default=None,
    help="start from this gait's symmetric guess [default: a settled random start]",
)
@click.option("--method", type=Choice(["rk4", "heun", "euler"]), default="rk4", show_default=True)
@click.option("--steps", type=COUNT, default=1000, show_default=True, help="steps per period")
@click.option(
    "--segments",
    type=COUNT,
    default=1,
    show_default=True,
    help="multiple shooting: the period in this many segments (--steps a multiple of it)",
)
@click.option("--seed", type=COUNT, default=0, show_default=True, help="of the random start")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def orbit(
    preset: str,
    omega: float,
    gait: str | None,
    method: str,
    steps: int,
    segments: int,
    seed: int,
    sets: tuple[str, ...],
    as_json: bool,
) -> None:
    """Find the periodic orbit of a gait at constant ω and its Floquet stability.

    Exit 0 with the orbit, stable or not; exit 1 when Newton's iteration
    finds none (e.g. the legs stop).
    """
    from ..orbits import orbit as run

    over = parse_sets(sets)
    if "n" in over:
        over["coupling"] = over.pop("n")
    o = run(
        preset,
        omega,
        gait=gait,
        method=method,
        steps=steps,
        segments=segments,
        seed=seed,
        throw=True,
        **over,
    )
    if as_json:
        emit_json(o.to_dict())
        return

    console = terminal.console()
    seq = f" ({o.sequence} sequence)" if o.sequence else ""
    console.print(
        f"[bold]{o.gait}{seq}[/bold]   {o.params.label()}, ω = {o.omega:g}, period "
        f"{o.period:.6g}, {'stable' if o.stable else 'unstable'}"
    )
    lead = o.floquet.leading
    console.print(
        f"leading multiplier {lead.real:.6g}{lead.imag:+.6g}i (|λ| = {abs(lead):.6g}), "
        f"trivial multiplier error {o.trivial_multiplier_error:.2e}, "
        f"decay rate {o.decay_rate:.4g}"
    )
    console.print(f"phase lag {fmt(o.phase_lag)}   duty factor {fmt(o.duty_factor)}")
    console.print(f"amplitude P T B {fmt(o.mode_amplitude, 3)}   load {o.load:.6g}")
    for s in o.symmetries:
        console.print(
            f"symmetry {s.name}: keeps {len(s.keeps)} multipliers, breaks {len(s.breaks)} "
            f"(largest broken |λ| = {max((abs(z) for z in s.breaks), default=0):.4g})"
        )
