"""The ``gaitmodes`` command line.

Every model parameter is settable with ``--set NAME=VALUE`` (repeatable;
names as in :class:`gaitmodes.Params`: ``g, gamma_P, gamma_T, gamma_B, k_P,
k_T, k_B, sigma``, and ``n`` as a JSON 4x3 list). ``--sigma`` is a shorthand.
``--omega`` takes a number or piecewise-linear knots ``t:omega,t:omega,...``.
Values are parsed as numbers or JSON, never evaluated.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import click

from .model import LEGS, PRESETS, ConfigError, Params
from .result import IntegrationError
from .schedule import Schedule

METHOD_CHOICE = click.Choice(["euler", "heun", "rk4"])
PRESET_CHOICE = click.Choice(sorted(PRESETS))


def parse_omega(text: str) -> float | Schedule:
    """``"1.5"`` or knots ``"0:0.35,26500:3.0,53000:0.35"``."""
    text = text.strip()
    if ":" not in text:
        try:
            return float(text)
        except ValueError:
            raise ConfigError(
                f"--omega {text!r}: expected a number or knots 't:omega,t:omega,...'"
            ) from None
    knots = []
    for part in text.split(","):
        try:
            t, w = part.split(":")
            knots.append((float(t), float(w)))
        except ValueError:
            raise ConfigError(f"--omega: knot {part!r} is not 't:omega'") from None
    return Schedule(knots)


def parse_sets(items: tuple[str, ...]) -> dict[str, Any]:
    """``("gamma_P=1.9", "n=[[...]]")`` → overrides, checked against the parameter names."""
    out: dict[str, Any] = {}
    names = Params.field_names()
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected NAME=VALUE")
        key, value = (s.strip() for s in item.split("=", 1))
        if key not in names:
            raise ConfigError(f"--set {key}: unknown parameter (allowed: {', '.join(names)})")
        try:
            out[key] = json.loads(value) if key == "n" else float(value)
        except ValueError:
            raise ConfigError(f"--set {key}={value!r}: not a number (n takes JSON)") from None
    return out


def parse_init(text: str) -> Any:
    """``random``, ``stance`` (all phases 3π/2) or a phase in radians."""
    if text == "random":
        return "random"
    if text == "stance":
        return 1.5 * math.pi
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--init {text!r}: allowed 'random', 'stance', or a phase") from None


def _clean(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def _emit_json(obj: dict[str, Any]) -> None:
    click.echo(json.dumps(_clean(obj), allow_nan=False))


def _fmt(xs: Any, nd: int = 2) -> str:
    return "  ".join("—" if x is None or not math.isfinite(x) else f"{x:.{nd}f}" for x in xs)


class _Main(click.Group):
    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ConfigError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(2)
        except IntegrationError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(1)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            ctx.exit(130)


@click.group(cls=_Main)
@click.version_option(package_name="gaitmodes", prog_name="gaitmodes")
def main() -> None:
    """Body-coupled oscillator model of quadruped gait (Tero et al.)."""


def common_options(f: Any) -> Any:
    """Options shared by simulate and ensemble."""
    opts = [
        click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True),
        click.option("--omega", default="1.5", show_default=True, help="number or knots t:w,t:w"),
        click.option("--t-end", type=float, default=10_000.0, show_default=True),
        click.option("--dt", type=float, default=0.01, show_default=True),
        click.option("--sigma", type=float, default=None, help="noise intensity (default 0)"),
        click.option("--seed", type=int, default=0, show_default=True),
        click.option(
            "--window",
            type=float,
            default=None,
            help="analyse the last W time units [default: 300]",
        ),
        click.option("--method", type=METHOD_CHOICE, default="euler", show_default=True),
        click.option(
            "--init",
            "init",
            default="random",
            show_default=True,
            help="random phases from the seed, 'stance' (all 3π/2), or a phase",
        ),
        click.option(
            "--set",
            "sets",
            multiple=True,
            metavar="NAME=VALUE",
            help="override a parameter: g, gamma_P, gamma_T, gamma_B, k_P, k_T, k_B, sigma, "
            "n (JSON 4x3); repeatable",
        ),
        click.option("--json", "as_json", is_flag=True, help="print one JSON object"),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def _overrides(sigma: float | None, sets: tuple[str, ...]) -> dict[str, Any]:
    over = parse_sets(sets)
    if sigma is not None:
        over["sigma"] = sigma
    if "n" in over:
        # The API's `n` is ensemble's trajectory count; the matrix goes by `coupling`.
        over["coupling"] = over.pop("n")
    return over


@main.command()
@common_options
@click.option("--plot", type=click.Path(dir_okay=False), help="footfall diagram (.png/.svg/.pdf)")
@click.option(
    "--plot-span", type=float, default=30.0, show_default=True, help="time span drawn, at the end"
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
) -> None:
    """Integrate one run and report its gait over the last WINDOW time units."""
    from .simulate import simulate as run

    sim = run(
        preset,
        parse_omega(omega),
        t_end=t_end,
        dt=dt,
        seed=seed,
        window=window,
        method=method,
        init=parse_init(init),
        record="window" if plot else "none",
        **_overrides(sigma, sets),
    )
    if plot:
        from .plot import save_footfall

        t1 = sim.spec.t_end
        save_footfall(sim, plot, window=(t1 - min(plot_span, sim.spec.window), t1))
    d = sim.to_dict()
    if as_json:
        _emit_json(d)
        return
    g = sim.gait
    from rich.console import Console
    from rich.table import Table

    console = Console()
    seq = f" ({g.sequence} sequence)" if g.sequence else ""
    console.print(
        f"[bold]{g.gait}{seq}[/bold]   {sim.params_label()}, ω = {d['omega']}, "
        f"{method}, dt = {dt}, t = [{g.window[0]:g}, {g.window[1]:g}]"
    )
    table = Table("", *LEGS)
    table.add_row("duty factor", *_fmt(g.duty_factor).split("  "))
    table.add_row("lag behind LF", *_fmt(g.phase_lag).split("  "))
    table.add_row("lock", *_fmt(g.lock, 3).split("  "))
    table.add_row("stride period", *_fmt(g.stride_periods, 3).split("  "))
    console.print(table)
    amp = d["mode_amplitude"]
    console.print(
        f"stride period {_fmt([g.stride_period], 3)}   limb phase {_fmt([g.limb_phase], 3)}   "
        f"mode amplitude P {_fmt([amp['P']], 3)}  T {_fmt([amp['T']], 3)}  B {_fmt([amp['B']], 3)}"
    )
    if plot:
        console.print(f"footfall diagram: {plot}")


@main.command()
@common_options
@click.option("--n", "n", type=int, default=4096, show_default=True, help="trajectories")
@click.option("--threads", type=int, default=0, show_default=True, help="0: all cores")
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
    from .simulate import Interrupted
    from .simulate import ensemble as run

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
            **_overrides(sigma, sets),
        )
    except Interrupted as exc:
        done = len(exc.partial) if exc.partial is not None else 0
        click.echo(f"interrupted after {done} of {n} trajectories", err=True)
        if exc.partial is None or not partial:
            sys.exit(130)
        ens = exc.partial
    interrupted = len(ens) < n
    summary = ens.summary()
    out = {**summary, **ens.run_info()}
    if interrupted:
        out["interrupted"] = {"done": len(ens), "requested": n}
    if as_json:
        _emit_json(out)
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
            _fmt(v["duty_factor"]),
            _fmt([v["stride_period"]], 3),
        )
    console.print(table)
    if interrupted:
        console.print(f"partial: {len(ens)} of {n} trajectories (interrupted)")
        sys.exit(130)


@main.command()
@click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True)
@click.option("--sigma", type=float, default=None, help="noise intensity [default: 0.01]")
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--rate", type=float, default=1e-4, show_default=True, help="dω/dt of the sweep")
@click.option("--omega-min", type=float, default=0.35, show_default=True)
@click.option("--omega-max", type=float, default=3.0, show_default=True)
@click.option("--dt", type=float, default=0.01, show_default=True)
@click.option("--method", type=METHOD_CHOICE, default="euler", show_default=True)
@click.option("--width", type=float, default=200.0, show_default=True, help="analysis window")
@click.option("--step", type=float, default=100.0, show_default=True, help="window spacing")
@click.option("--init", "init", default="stance", show_default=True, help="as for simulate")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="sweep figure (.png/.svg/.pdf)")
def hysteresis(
    preset: str,
    sigma: float | None,
    seed: int,
    rate: float,
    omega_min: float,
    omega_max: float,
    dt: float,
    method: str,
    width: float,
    step: float,
    init: str,
    sets: tuple[str, ...],
    as_json: bool,
    plot: str | None,
) -> None:
    """One up-and-down ω sweep: the gait along it and where it changes."""
    from .hysteresis import hysteresis as run

    over = parse_sets(sets)
    # --sigma wins over --set sigma=, as for simulate; 0.01 if neither is given.
    set_sigma = over.pop("sigma", 0.01)
    sigma = set_sigma if sigma is None else sigma
    [sweep] = run(
        preset,
        sigma=sigma,
        seed=seed,
        rate=rate,
        omega_min=omega_min,
        omega_max=omega_max,
        dt=dt,
        method=method,
        width=width,
        step=step,
        init=parse_init(init),
        record_every=10 if plot else None,
        **over,
    )
    if plot:
        from .plot import save, sweep_figure

        stem, ext = plot.rsplit(".", 1) if "." in plot else (plot, "png")
        save(sweep_figure(sweep, sweep.result[0]), stem, (f".{ext}",))
    d = {**sweep.to_dict(), "dt": dt, "method": method, "rate": rate}
    if as_json:
        _emit_json(d)
        return
    click.echo(
        f"{sweep.params.label()}: ω {omega_min:g} → {omega_max:g} → {omega_min:g} at rate "
        f"{rate:g}, σ = {sigma:g}, {method}, dt = {dt:g}, seed {seed}"
    )
    for tr in sweep.transitions:
        click.echo(f"  {tr.direction:>4}  ω = {tr.omega:.3f}  {tr.from_gait} → {tr.to_gait}")
    for w in sweep.widths():
        click.echo(f"  hysteresis {w['gaits']}: width {w['width']:.3f}")
    if not sweep.transitions:
        click.echo("  no transition between stable gaits")


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="report", show_default=True)
@click.option("--quick", is_flag=True, help="reduced report in well under a minute")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def reproduce(out: str, quick: bool, progress: bool | None) -> None:
    """Reproduce the paper claim by claim: HTML, Markdown, JSON and figures in OUT."""
    from .reproduce import reproduce as run

    show = sys.stderr.isatty() if progress is None else progress
    data = run(out, quick=quick, progress=show)
    for c in data["claims"]:
        click.echo(f"{c['verdict']:>14}  {c['claim']}")
    click.echo(f"report: {Path(out) / 'index.html'}  ({data['elapsed_s']} s)")


@main.command()
@click.argument("spec_file", metavar="SPEC.toml", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default="sweep", show_default=True)
@click.option("--scheduler", help="address of a dask.distributed scheduler (tcp://host:8786)")
@click.option("--workers", type=int, help="start a local dask.distributed cluster of N workers")
@click.option("--resume", is_flag=True, help="finish a stopped sweep; recompute nothing stored")
@click.option("--threads", type=int, default=0, show_default=True, help="engine threads (local)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="gait map (.png/.svg)")
@click.option(
    "--hildebrand", type=click.Path(dir_okay=False), help="duty factor against limb phase"
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["zarr", "netcdf"]),
    default="zarr",
    show_default=True,
    help="netcdf: also write OUT/sweep.nc when done",
)
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
def sweep(
    spec_file: str,
    out: str,
    scheduler: str | None,
    workers: int | None,
    resume: bool,
    threads: int,
    as_json: bool,
    plot: str | None,
    hildebrand: str | None,
    fmt: str,
    progress: bool | None,
) -> None:
    """Run the sweep of SPEC.toml into OUT/sweep.zarr (resumable; local or on Dask)."""
    from collections import Counter

    from .gait import GAITS
    from .sweeps import load_spec
    from .sweeps import sweep as run

    if scheduler and workers:
        raise ConfigError("--scheduler and --workers: give one or the other")
    spec = load_spec(spec_file)
    show = sys.stderr.isatty() if progress is None else progress
    ds = run(
        spec,
        out,
        resume=resume,
        scheduler=scheduler,
        workers=workers,
        threads=threads,
        progress=show,
        format=fmt,
    )
    codes = Counter(int(c) for c in ds["gait_code"].values.ravel())
    summary = {
        "out": str(Path(out) / ("sweep.nc" if fmt == "netcdf" else "sweep.zarr")),
        "dims": {k: len(v) for k, v in spec.axes().items()} | {"seed": spec.run.seeds},
        "n_runs": spec.n_runs,
        "gaits": {("not run" if c < 0 else GAITS[c]): n for c, n in sorted(codes.items())},
        "failed": int((ds["status"].values == 1).sum()),
        "spec_digest": spec.digest(),
    }
    if plot:
        from .plot import gait_map_1d, gait_map_2d, save

        axes = [k for k in spec.axes() if len(spec.axes()[k]) > 1]
        fig = gait_map_2d(ds, axes[0], axes[1]) if len(axes) >= 2 else gait_map_1d(ds, axes[0])
        stem, ext = plot.rsplit(".", 1) if "." in plot else (plot, "png")
        save(fig, stem, (f".{ext}",))
        summary["plot"] = plot
    if hildebrand:
        from .plot import hildebrand as hildebrand_plot
        from .plot import save

        stem, ext = hildebrand.rsplit(".", 1) if "." in hildebrand else (hildebrand, "png")
        save(hildebrand_plot(ds), stem, (f".{ext}",))
        summary["hildebrand"] = hildebrand
    if as_json:
        _emit_json(summary)
        return
    click.echo(f"{summary['n_runs']} runs -> {summary['out']}")
    for g, n in summary["gaits"].items():
        click.echo(f"  {g:>18}: {n / summary['n_runs']:.3f}")


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="demo", show_default=True)
@click.option("--t-end", type=float, default=10_000.0, show_default=True)
def demo(out: str, t_end: float) -> None:
    """The horse at ω = 0.7, 1.5, 3.0: footfall diagrams and a summary."""
    from .plot import save_footfall
    from .simulate import simulate as run

    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    summary = []
    for omega in (0.7, 1.5, 3.0):
        sim = run("horse", omega, t_end=t_end, window=300.0, seed=1)
        stem = path / f"horse_omega{omega:g}"
        for ext in (".png", ".svg"):
            save_footfall(sim, str(stem) + ext, window=(sim.spec.t_end - 30.0, sim.spec.t_end))
        d = sim.to_dict()
        summary.append(d)
        click.echo(
            f"horse ω = {omega}: {d['gait']}  duty factor {_fmt(sim.gait.duty_factor)}  "
            f"lag {_fmt(sim.gait.phase_lag)}  -> {stem}.png"
        )
    (path / "summary.json").write_text(json.dumps(_clean(summary), indent=2))
    click.echo(f"wrote {path / 'summary.json'}")


if __name__ == "__main__":  # pragma: no cover
    main()
