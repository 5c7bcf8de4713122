"""What the commands share: option types, parsing, output targets, errors and JSON."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import click

from ..checks import refuse, show
from ..errors import ConfigError, IntegrationError, MissingExtra
from ..jsonable import json_ready
from ..model import PRESETS, Params
from ..schedule import Schedule
from ..simulation import INITS, METHODS

REPORT = "https://github.com/gaitmodes/gaitmodes/issues"
"""Where internal errors are to be reported."""


MAX_SET_CHARS = 10_000
"""The longest VALUE a ``--set NAME=VALUE`` may have."""


PLOT_FORMATS = (".png", ".svg", ".pdf")


class Choice(click.Choice[str]):
    """A choice whose refusal reads ``VALUE: allowed A, B, C``."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        """The value if it is a choice, else the one-line refusal."""
        if value in self.choices:
            return value
        self.fail(f"{show(value)}: allowed {', '.join(map(repr, self.choices))}", param, ctx)


class _Number(click.ParamType[Any]):
    """A float (``real``) or an int (``count``) whose refusal reads ``VALUE: allowed …``."""

    def __init__(self, kind: type) -> None:
        self.kind = kind
        self.name = "float" if kind is float else "integer"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        """The value if it is a choice, else the one-line refusal."""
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


METHOD_CHOICE = Choice(list(METHODS))


PRESET_CHOICE = Choice(sorted(PRESETS))


_API_ALIASES = {"state": "from_state"}
"""API names whose option goes by another name."""
_RANGES = {"omega_range": ("omega_lo", "omega_hi"), "param_range": ("param_lo", "param_hi")}
"""The API's ranges (a pair) and the two options (``--from``/``--to``) each is given by."""


def _cli_name(message: str, ctx: click.Context) -> str:
    """``t_end = …`` → ``--t-end = …`` where the API's name is one of this command's options."""
    name, sep, rest = message.partition(" = ")
    base, _, suffix = name.partition(" (")
    if not sep or " " in base:
        return message
    if base in _RANGES:
        opts = {p.name: p.opts[0] for p in ctx.command.params if isinstance(p, click.Option)}
        ends = _RANGES[base]
        if all(e in opts for e in ends):
            return f"{opts[ends[0]]}/{opts[ends[1]]}{sep}{rest}"
    api = _API_ALIASES.get(base, base)
    for param in ctx.command.params:
        if param.name == api and isinstance(param, click.Option):
            base = param.opts[0]
            return f"{base}{' (' + suffix if suffix else ''}{sep}{rest}"
    return message


def fail_with(code: int, message: str) -> None:
    """Print ``message`` on one line to stderr and exit with ``code``."""
    click.echo(" ".join(message.split("\n")), err=True)
    sys.exit(code)


class Command(click.Command):
    """Maps the package's errors to one line and the brief's exit codes."""

    def invoke(self, ctx: click.Context) -> Any:
        """Run the command; the package's errors become one line and an exit code."""
        try:
            return super().invoke(ctx)
        except ConfigError as exc:
            fail_with(2, f"error: {_cli_name(str(exc), ctx)}")
        except IntegrationError as exc:
            fail_with(1, f"error: {exc}")
        except MissingExtra as exc:
            fail_with(3, f"error: {exc}")
        except BrokenPipeError:
            # Here, before click's main, which would make a closed pipe exit 1.
            from .terminal import closed_pipe

            closed_pipe()


def echo_transitions(transitions: Sequence[Any], widths: Sequence[dict[str, Any]]) -> None:
    """Print a sweep's transitions and hysteresis loops, a line each."""
    for tr in transitions:
        click.echo(f"  {tr.direction:>4}  ω = {tr.omega:.3f}  {tr.from_gait} → {tr.to_gait}")
    for w in widths:
        click.echo(f"  hysteresis {w['gaits']}: width {w['width']:.3f}")
    if not transitions:
        click.echo("  no transition between stable gaits")


def echo_written(console: Any, what: str, path: Any) -> None:
    """``what: path`` on one line, the path as given (never wrapped, never read as markup)."""
    console.print(f"{what}: {path}", soft_wrap=True, markup=False, highlight=False)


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
    """A name of :data:`~gaitmodes.simulation.INITS` or a phase in radians."""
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
    """Check an output file's path before any work (:func:`gaitmodes.files.check_target`).

    A path without a suffix gets the first of ``suffixes``; the path returned
    is the file written.
    """
    from ..files import check_target

    return None if path is None else str(check_target(option, path, suffixes))


def write_figure(option: str, path: str, draw: Any) -> None:
    """Draw and save a figure (written aside and renamed: :func:`gaitmodes.plot.write`).

    A fault of the write is an :class:`~gaitmodes.errors.OutputError` naming
    the path (exit 74); nothing partial is left.
    """
    draw(path)


def format_size(n: float) -> str:
    """Bytes as ``12.3 MB``."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"  # pragma: no cover


def format_duration(s: float) -> str:
    """Seconds as ``42 s``, ``3 min`` or ``1.2 h``."""
    if s < 60:
        return f"{max(s, 1):.0f} s"
    if s < 3600:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def emit_json(obj: dict[str, Any]) -> None:
    """Print one JSON object on stdout (NaN as null)."""
    click.echo(json.dumps(json_ready(obj), allow_nan=False))


def fmt(xs: Any, nd: int = 2) -> str:
    """Numbers with ``nd`` decimals, two spaces apart (— for a missing one)."""
    return "  ".join("—" if x is None or not math.isfinite(x) else f"{x:.{nd}f}" for x in xs)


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


def model_overrides(sigma: float | None, sets: tuple[str, ...]) -> dict[str, Any]:
    """The model overrides of ``--set`` with ``--sigma`` (which wins)."""
    over = parse_sets(sets)
    if sigma is not None:
        over["sigma"] = sigma
    if "n" in over:
        # The API's `n` is ensemble's trajectory count; the matrix goes by `coupling`.
        over["coupling"] = over.pop("n")
    return over
