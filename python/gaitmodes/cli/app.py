"""The ``gaitmodes`` command group: one line for every error, the brief's exit codes."""

from __future__ import annotations

import errno
import os
import sys
from typing import Any

import click

from ..checks import show
from ..errors import OutputError
from ..files import WRITE_ERRNOS
from . import terminal
from .options import REPORT, Command, fail_with


class _Main(click.Group):
    """The command group: usage errors in one line, internal errors as exit 70."""

    command_class = Command

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        terminal.setup()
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
            fail_with(terminal.interrupt_code(), terminal.interrupted_line())
        except click.exceptions.ClickException as exc:
            fail_with(exc.exit_code, f"error: {exc.format_message()}")
        except BrokenPipeError:
            terminal.closed_pipe()
        except OutputError as exc:
            fail_with(74, f"error: {exc}")
        except OSError as exc:
            if exc.errno == errno.ENOMEM:  # (an import, a thread, a mapping: no memory)
                _out_of_memory()
            if exc.errno in WRITE_ERRNOS:
                where = f" {str(exc.filename)!r}" if exc.filename else " an output"
                fail_with(74, f"error: could not write{where}: {exc.strerror or exc}")
            _internal(exc)
        except MemoryError:
            _out_of_memory()
        except ImportError as exc:
            if _mapping_failed(exc):
                _out_of_memory()
            _internal(exc)
        except Exception as exc:
            if _no_threads(exc):
                _out_of_memory()
            _internal(exc)
        except BaseException as exc:
            # A Rust panic reaches Python as pyo3's PanicException, a
            # BaseException: an internal error too, or an interrupt where
            # Python code that Rust ran was stopped by a Ctrl-C.
            if type(exc).__name__ != "PanicException":
                raise
            if "KeyboardInterrupt" in str(exc):
                fail_with(terminal.interrupt_code(), terminal.interrupted_line())
            _internal(exc)
        sys.exit(rv if isinstance(rv, int) else 0)


def _out_of_memory() -> None:
    """Say so in one line and exit 3.

    A process at its memory limit may fail again in its clean-up: a thread
    started at exit printed "RuntimeError: can't start new thread" after the
    line (seen once under load). Errors reported from other threads and from
    finalisers are silenced from here on; the clean-up itself still runs (a
    half-written output is removed).
    """
    import threading

    click.echo(f"error: {OUT_OF_MEMORY}", err=True)
    threading.excepthook = lambda args: None
    sys.unraisablehook = lambda unraisable: None
    sys.exit(3)


OUT_OF_MEMORY = (
    "out of memory: the run needs more than this process may have (ulimit -v, a container's "
    "limit); give it more, or ask for less (fewer trajectories, a shorter record, --threads)"
)
"""The line of a run that ran out of memory (exit 3: the environment lacks it)."""


def _no_threads(exc: Exception) -> bool:
    """A thread that could not be started (its stack is memory the process may not have)."""
    text = str(exc).lower()
    return "can't start new thread" in text or ("could not start" in text and "threads" in text)


def _mapping_failed(exc: ImportError) -> bool:
    """An import that failed for want of memory (a shared library that could not be mapped)."""
    text = str(exc).lower()
    return "cannot allocate memory" in text or "failed to map segment" in text


def _near_memory_limit(share: float = 0.8) -> bool:
    """Whether this process is close to an address-space limit (``ulimit -v``).

    There, a library's failed allocation surfaces as anything (a SystemError
    "error return without exception set", an OSError, a MemoryError): an
    error then is put down to the memory, not reported as a bug.
    """
    import resource

    limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    if limit == resource.RLIM_INFINITY:
        return False
    try:
        for line in open("/proc/self/status", encoding="ascii"):
            if line.startswith("VmPeak:"):
                return int(line.split()[1]) * 1024 >= share * limit
    except (OSError, ValueError):  # pragma: no cover - not Linux
        return False
    return False


def _internal(exc: BaseException) -> None:
    """Exit 70 with one line that says how to report it (exit 3 at a memory limit)."""
    if os.environ.get("GAITMODES_TRACEBACK"):
        raise exc
    if _near_memory_limit():
        _out_of_memory()
    fail_with(
        70,
        f"internal error: {type(exc).__name__}: {show(str(exc))}; please report it at "
        f"{REPORT} with the command line (GAITMODES_TRACEBACK=1 shows the traceback)",
    )


@click.group(cls=_Main)
@click.version_option(package_name="gaitmodes", prog_name="gaitmodes")
def main() -> None:
    """Body-coupled oscillator model of quadruped gait (Tero et al.)."""
