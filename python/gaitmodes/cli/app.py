"""The ``gaitmodes`` command group: one line for every error, the brief's exit codes."""

from __future__ import annotations

import os
import sys
from typing import Any

import click

from ..checks import show
from .options import REPORT, Command, fail_with


class _Main(click.Group):
    """The command group: usage errors in one line, internal errors as exit 70."""

    command_class = Command

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except click.exceptions.BadParameter as exc:
            name = exc.param.opts[0] if isinstance(exc.param, click.Option) else exc.param_hint
            name = name or (exc.param.name if exc.param else "value")
            fail_with(2, f"error: {name} = {exc.message}")
        except click.exceptions.UsageError as exc:
            cmd = exc.ctx.command_path if exc.ctx else "gaitmodes"
            fail_with(2, f"error: {exc.format_message()} (see '{cmd} --help')")
        except (KeyboardInterrupt, click.exceptions.Abort):
            fail_with(130, "interrupted")
        except click.exceptions.ClickException as exc:
            fail_with(exc.exit_code, f"error: {exc.format_message()}")
        except Exception as exc:
            _internal(exc)
        except BaseException as exc:
            # A Rust panic reaches Python as pyo3's PanicException, a
            # BaseException: an internal error too, or an interrupt where
            # Python code that Rust ran was stopped by a Ctrl-C.
            if type(exc).__name__ != "PanicException":
                raise
            if "KeyboardInterrupt" in str(exc):
                fail_with(130, "interrupted")
            _internal(exc)
        sys.exit(rv if isinstance(rv, int) else 0)


def _internal(exc: BaseException) -> None:
    """Exit 70 with one line that says how to report it."""
    if os.environ.get("GAITMODES_TRACEBACK"):
        raise exc
    fail_with(
        70,
        f"internal error: {type(exc).__name__}: {show(str(exc))}; please report it at "
        f"{REPORT} with the command line (GAITMODES_TRACEBACK=1 shows the traceback)",
    )


@click.group(cls=_Main)
@click.version_option(package_name="gaitmodes", prog_name="gaitmodes")
def main() -> None:
    """Body-coupled oscillator model of quadruped gait (Tero et al.)."""
