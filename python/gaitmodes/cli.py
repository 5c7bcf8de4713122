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
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from .checks import MissingExtra, refuse, show
from .model import LEGS, PRESETS, ConfigError, Params
from .result import IntegrationError
from .schedule import Schedule
from .simulate import INITS, METHODS

REPORT = "https://github.com/gaitmodes/gaitmodes/issues"
"""Where internal errors are to be reported."""
MAX_SET_CHARS = 10_000
"""The longest VALUE a ``--set NAME=VALUE`` may have."""
PLOT_FORMATS = (".png", ".svg", ".pdf")


class _Choice(click.Choice[str]):
    """A choice whose refusal reads ``VALUE: allowed A, B, C``."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if value in self.choices:
            return value
        self.fail(f"{show(value)}: allowed {', '.join(map(repr, self.choices))}", param, ctx)


class _Number(click.ParamType[Any]):
    """A float (``real``) or an int (``count``) whose refusal reads ``VALUE: allowed …``."""

    def __init__(self, kind: type) -> None:
        self.kind = kind
        self.name = "float" if kind is float else "integer"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, self.kind) and not isinstance(value, bool):
            return value
        try:
            return self.kind(value)
        except (TypeError, ValueError):
            self.fail(
                f"{show(value)}: allowed {'a number' if self.kind is float else 'an integer'}"
            )


REAL = _Number(float)
COUNT = _Number(int)
METHOD_CHOICE = _Choice(list(METHODS))
PRESET_CHOICE = _Choice(sorted(PRESETS))


_API_ALIASES = {"state": "from_state"}
"""API names whose option goes by another name."""


def _cli_name(message: str, ctx: click.Context) -> str:
    """``t_end = …`` → ``--t-end = …`` where the API's name is one of this command's options."""
    name, sep, rest = message.partition(" = ")
    base, _, suffix = name.partition(" (")
    if not sep or " " in base:
        return message
    api = _API_ALIASES.get(base, base)
    for param in ctx.command.params:
        if param.name == api and isinstance(param, click.Option):
            base = param.opts[0]
            return f"{base}{' (' + suffix if suffix else ''}{sep}{rest}"
    return message


def _fail(code: int, message: str) -> None:
    click.echo(" ".join(message.split("\n")), err=True)
    sys.exit(code)


class _Command(click.Command):
    """Maps the package's errors to one line and the brief's exit codes."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ConfigError as exc:
            _fail(2, f"error: {_cli_name(str(exc), ctx)}")
        except IntegrationError as exc:
            _fail(1, f"error: {exc}")
        except MissingExtra as exc:
            _fail(3, f"error: {exc}")


def parse_omega(text: str) -> float | Schedule:
    """``"1.5"`` or knots ``"0:0.35,26500:3.0,53000:0.35"``."""
    text = text.strip()
    if ":" not in text:
        try:
            return float(text)
        except ValueError:
            raise refuse("--omega", text, "a number or knots 't:omega,t:omega,...'") from None
    knots = []
    for part in text.split(","):
        try:
            t, w = part.split(":")
            knots.append((float(t), float(w)))
        except ValueError:
            raise refuse("--omega", text, f"knots 't:omega,...' (not {show(part)})") from None
    return Schedule(knots)


def parse_sets(items: tuple[str, ...]) -> dict[str, Any]:
    """``("gamma_P=1.9", "n=[[...]]")`` → overrides, checked against the parameter names."""
    out: dict[str, Any] = {}
    names = Params.field_names()
    for item in items:
        if "=" not in item:
            raise refuse("--set", item, "NAME=VALUE")
        key, value = (s.strip() for s in item.split("=", 1))
        if key not in names:
            raise refuse("--set NAME", key, f"one of {', '.join(names)}")
        if len(value) > MAX_SET_CHARS:
            raise refuse(f"--set {key}", value, f"a value of at most {MAX_SET_CHARS} characters")
        try:
            out[key] = json.loads(value) if key == "n" else float(value)
        except (ValueError, RecursionError):
            what = "a 4x3 JSON matrix" if key == "n" else "a number"
            raise refuse(f"--set {key}", value, what) from None
    return out


def parse_init(text: str) -> Any:
    """A name of :data:`~gaitmodes.simulate.INITS` or a phase in radians."""
    if text in INITS:
        return text
    try:
        return float(text)
    except ValueError:
        raise refuse("--init", text, f"{', '.join(map(repr, INITS))}, or a phase") from None


def plot_target(option: str, path: str | None) -> str | None:
    """Check a figure's path before any work: its folder, and the format from its suffix.

    A path without a suffix gets ``.png``; the path returned is the file written.
    """
    return out_target(option, path, PLOT_FORMATS)


def out_target(option: str, path: str | None, suffixes: Sequence[str]) -> str | None:
    """Check an output file's path before any work: its folder and its suffix.

    A path without a suffix gets the first of ``suffixes``; the path returned
    is the file written.
    """
    if path is None:
        return None
    target = Path(path)
    if target.suffix == "":
        target = target.with_name(target.name + suffixes[0])
    if target.suffix.lower() not in suffixes:
        raise refuse(option, path, f"a file ending in {', '.join(suffixes)}")
    folder = target.parent
    if not folder.is_dir():
        raise refuse(option, path, f"a file in an existing folder ({show(str(folder))} is not one)")
    if not os.access(folder, os.W_OK):
        raise refuse(option, path, f"a file in a folder you can write ({show(str(folder))})")
    if target.is_dir():
        raise refuse(option, path, "a file name (this is a folder)")
    return str(target)


def _write_figure(option: str, path: str, draw: Any) -> None:
    """Draw and save a figure; a failure to write names the option."""
    try:
        draw(path)
    except OSError as exc:
        raise refuse(option, path, f"a path that can be written ({exc.strerror or exc})") from None


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"  # pragma: no cover


def _duration(s: float) -> str:
    if s < 60:
        return f"{max(s, 1):.0f} s"
    if s < 3600:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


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
    """The command group: usage errors in one line, internal errors as exit 70."""

    command_class = _Command

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except click.exceptions.BadParameter as exc:
            name = exc.param.opts[0] if isinstance(exc.param, click.Option) else exc.param_hint
            name = name or (exc.param.name if exc.param else "value")
            _fail(2, f"error: {name} = {exc.message}")
        except click.exceptions.UsageError as exc:
            cmd = exc.ctx.command_path if exc.ctx else "gaitmodes"
            _fail(2, f"error: {exc.format_message()} (see '{cmd} --help')")
        except (KeyboardInterrupt, click.exceptions.Abort):
            _fail(130, "interrupted")
        except click.exceptions.ClickException as exc:
            _fail(exc.exit_code, f"error: {exc.format_message()}")
        except Exception as exc:
            if os.environ.get("GAITMODES_TRACEBACK"):
                raise
            _fail(
                70,
                f"internal error: {type(exc).__name__}: {show(str(exc))}; please report it at "
                f"{REPORT} with the command line (GAITMODES_TRACEBACK=1 shows the traceback)",
            )
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=_Main)
@click.version_option(package_name="gaitmodes", prog_name="gaitmodes")
def main() -> None:
    """Body-coupled oscillator model of quadruped gait (Tero et al.)."""


def common_options(f: Any) -> Any:
    """Options shared by simulate and ensemble."""
    opts = [
        click.option("--preset", type=PRESET_CHOICE, default="horse", show_default=True),
        click.option("--omega", default="1.5", show_default=True, help="number or knots t:w,t:w"),
        click.option("--t-end", type=REAL, default=10_000.0, show_default=True),
        click.option("--dt", type=REAL, default=0.01, show_default=True),
        click.option("--sigma", type=REAL, default=None, help="noise intensity (default 0)"),
        click.option("--seed", type=COUNT, default=None, help="noise seed [default: 0]"),
        click.option(
            "--window",
            type=REAL,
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
    from .simulate import simulate as run
    from .state import RunState

    plot = plot_target("--plot", plot)
    save_state = out_target("--save-state", save_state, (".npz",))
    state = None if from_state is None else RunState.load(from_state, "--from-state")
    if state is not None and len(state) != 1:
        raise refuse("--from-state", from_state, "the state of one run (simulate --save-state)")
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
        progress=sys.stderr.isatty() if progress is None else progress,
        state=state,
        **_overrides(sigma, sets),
    )
    d = sim.to_dict()
    if save_state:
        try:
            sim.state.save(save_state)
        except OSError as exc:
            raise refuse(
                "--save-state", save_state, f"a path that can be written ({exc})"
            ) from None
        d["state_file"] = save_state
    if plot:
        from .plot import save_footfall

        t1 = sim.spec.t_end
        span = (t1 - min(plot_span, sim.spec.window), t1)
        if as_json:  # the results first: a figure that fails never loses them
            _emit_json({**d, "plot": plot})
        _write_figure("--plot", plot, lambda p: save_footfall(sim, p, window=span))
    if as_json:
        if not plot:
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
            # Streamed: each trajectory's gait is kept, its events dropped
            # (memory bounded whatever n). With --partial, chunks of 256.
            keep="summary",
            chunk=min(n, 256) if partial or show else None,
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
    out = {**summary, **ens.run_info(), "complete": not interrupted}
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
@click.option("--sigma", type=REAL, default=None, help="noise intensity [default: 0.01]")
@click.option("--seed", type=COUNT, default=1, show_default=True)
@click.option("--rate", type=REAL, default=1e-4, show_default=True, help="dω/dt of the sweep")
@click.option("--omega-min", type=REAL, default=0.35, show_default=True)
@click.option("--omega-max", type=REAL, default=3.0, show_default=True)
@click.option("--dt", type=REAL, default=0.01, show_default=True)
@click.option("--method", type=METHOD_CHOICE, default="euler", show_default=True)
@click.option("--width", type=REAL, default=200.0, show_default=True, help="analysis window")
@click.option("--step", type=REAL, default=100.0, show_default=True, help="window spacing")
@click.option("--init", "init", default="stance", show_default=True, help="as for simulate")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="override a parameter")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.option("--plot", type=click.Path(dir_okay=False), help="sweep figure (.png/.svg/.pdf)")
@click.option("--progress/--no-progress", default=None, help="default: on for a terminal")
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
    progress: bool | None,
) -> None:
    """One up-and-down ω sweep: the gait along it and where it changes."""
    from .hysteresis import hysteresis as run

    plot = plot_target("--plot", plot)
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
        progress=sys.stderr.isatty() if progress is None else progress,
        **over,
    )
    d = {**sweep.to_dict(), "dt": dt, "method": method, "rate": rate}
    if plot:
        d["plot"] = plot
    if as_json:
        _emit_json(d)
    if plot:
        from .plot import save_figure, sweep_figure

        _write_figure(
            "--plot", plot, lambda p: save_figure(sweep_figure(sweep, sweep.result[0]), p)
        )
    if as_json:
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
    type=_Choice(["zarr", "netcdf"]),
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

    from .gait import GAITS
    from .result import STATUS
    from .sweeps import load_spec, plan, verify
    from .sweeps import sweep as run

    if verify_dir is not None:
        report = verify(verify_dir)
        if as_json:
            _emit_json(report)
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
    spec = load_spec(spec_file)
    cost = plan(spec, threads)
    show = sys.stderr.isatty() if progress is None else progress
    if show or not as_json:
        click.echo(
            f"{cost['n_runs']} runs in {cost['n_chunks']} chunks, a store of about "
            f"{_size(cost['store_bytes'])}, about {_duration(cost['estimated_s'])} on "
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
            f"interrupted: the finished chunks are stored in {out}; "
            f"'gaitmodes sweep {spec_file} --out {out} --resume' finishes the sweep",
            err=True,
        )
        sys.exit(130)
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
        _emit_json(summary)
    if plot:
        from .plot import gait_map_1d, gait_map_2d, save_figure

        axes = [k for k in spec.axes() if len(spec.axes()[k]) > 1]
        axes.sort(key=lambda k: k != "omega")  # ω across when it is swept

        def draw_map(path: str) -> None:
            fig = gait_map_2d(ds, axes[0], axes[1]) if len(axes) >= 2 else gait_map_1d(ds, axes[0])
            save_figure(fig, path)

        _write_figure("--plot", plot, draw_map)
    if hildebrand:
        from .plot import hildebrand as hildebrand_plot
        from .plot import save_figure

        _write_figure("--hildebrand", hildebrand, lambda p: save_figure(hildebrand_plot(ds), p))
    if as_json:
        return
    click.echo(f"{summary['n_runs']} runs -> {summary['out']}")
    for g, n in summary["gaits"].items():
        click.echo(f"  {g:>18}: {n / summary['n_runs']:.3f}")


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="demo", show_default=True)
@click.option("--t-end", type=REAL, default=10_000.0, show_default=True)
def demo(out: str, t_end: float) -> None:
    """The horse at ω = 0.7, 1.5, 3.0: footfall diagrams and a summary."""
    from .plot import save_footfall
    from .simulate import simulate as run

    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    summary = []
    for omega in (0.7, 1.5, 3.0):
        sim = run("horse", omega, t_end=t_end, seed=1)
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
