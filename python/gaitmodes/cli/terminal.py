"""What the command line owes the terminal: an encoding it can hold, signals, a closed pipe.

- Output in an encoding that cannot hold ω, μ, →, … (``PYTHONIOENCODING=ascii``,
  a latin-1 locale) is written with ASCII spellings of those (``omega``,
  ``mu``, ``->``) and ``?`` for anything else, never a UnicodeEncodeError.
- SIGTERM stops a command as Ctrl-C does (what was kept is said, as for
  Ctrl-C) and exits 143 (128 + SIGTERM) instead of 130.
- A closed pipe (``gaitmodes simulate | head -1``) ends the command quietly
  with exit 141 (128 + SIGPIPE), as the shell's own tools end: the output
  was cut, the run did not fail.
"""

from __future__ import annotations

import codecs
import os
import signal
import sys
import threading
from typing import Any, NoReturn

__all__ = [
    "ASCII",
    "CLOSED_PIPE",
    "TERMINATED",
    "closed_pipe",
    "console",
    "interrupt_code",
    "interrupted_line",
    "note_terminated",
    "setup",
]

CLOSED_PIPE = 141
"""The exit code when the reader of the output went away (128 + SIGPIPE)."""
TERMINATED = 143
"""The exit code after a SIGTERM (128 + SIGTERM)."""
INTERRUPTED = 130
"""The exit code after a Ctrl-C (128 + SIGINT)."""

ASCII = {
    "ω": "omega",
    "Ω": "Omega",
    "μ": "mu",
    "γ": "gamma",
    "θ": "theta",
    "π": "pi",
    "σ": "sigma",
    "φ": "phi",
    "λ": "lambda",
    "Δ": "Delta",
    "δ": "delta",
    "≤": "<=",
    "≥": ">=",
    "≠": "!=",
    "≈": "~",
    "±": "+/-",
    "×": "x",
    "·": "*",
    "−": "-",
    "–": "-",
    "—": "--",
    "…": "...",
    "→": "->",
    "←": "<-",
    "↑": "^",
    "↓": "v",
    "²": "^2",
    "³": "^3",
    "⁷": "^7",
    "⁻": "^-",
    "✓": "ok",
    "✗": "x",
    "°": " deg",
    "’": "'",
    "“": '"',
    "”": '"',
}
"""ASCII spellings of the characters the command line prints."""

_state = {"terminated": False}


def _spell(exc: UnicodeError) -> tuple[str, int]:
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    text = exc.object[exc.start : exc.end]
    return "".join(ASCII.get(c, "?") for c in text), exc.end


codecs.register_error("gaitmodes-ascii", _spell)


def _holds_ours(stream: Any) -> bool:
    enc = getattr(stream, "encoding", None) or "ascii"
    try:
        "ω μ → ≤ —".encode(enc)
    except (UnicodeEncodeError, LookupError):
        return False
    return True


def _on_sigterm(signum: int, frame: Any) -> None:
    _state["terminated"] = True
    raise KeyboardInterrupt


def setup() -> None:
    """Make stdout and stderr safe for the encoding, and SIGTERM stop as Ctrl-C does."""
    for stream in (sys.stdout, sys.stderr):
        if not _holds_ours(stream) and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="gaitmodes-ascii")
    _state["terminated"] = False
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)


def note_terminated() -> None:
    """Record a SIGTERM that another handler took (the explorer's server)."""
    _state["terminated"] = True


def interrupt_code() -> int:
    """130 after a Ctrl-C, 143 after a SIGTERM."""
    return TERMINATED if _state["terminated"] else INTERRUPTED


def interrupted_line() -> str:
    """The one line of a command stopped by a signal."""
    return "terminated (SIGTERM)" if _state["terminated"] else "interrupted"


def closed_pipe() -> NoReturn:
    """Exit quietly after the reader of stdout went away (exit :data:`CLOSED_PIPE`)."""
    # Whatever is still buffered would fail again at exit: stdout goes nowhere now.
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover - no file descriptor
        pass
    sys.exit(CLOSED_PIPE)


def console(**kwargs: Any) -> Any:
    """A rich Console for a command's output whose closed pipe is :func:`closed_pipe`'s.

    (Rich's own handling exits 1, which would read as a numerical failure.)
    """
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            closed_pipe()

    return _Console(**kwargs)
