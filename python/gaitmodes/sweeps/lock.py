"""One sweep at a time in a folder: a lock file held while a sweep writes there.

The lock is the operating system's (``filelock``: ``flock`` on POSIX), so
it is released however its holder ends, a SIGKILL included. Beside it a
small note says who holds it (process id, host, command), for the one line
that refuses a second sweep.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
from collections.abc import Iterator
from pathlib import Path

from ..checks import refuse

__all__ = ["LOCK", "LOCK_FILES", "OWNER", "folder_lock"]

LOCK = ".gaitmodes.lock"
"""The lock file in a sweep's folder."""
OWNER = ".gaitmodes.lock.json"
"""Who holds the lock: ``{"pid", "host", "command"}``."""
LOCK_FILES = frozenset({LOCK, OWNER})
"""The names a new sweep's folder may already hold (a folder is otherwise new or empty)."""


def _holder(folder: Path) -> str:
    try:
        d = json.loads((folder / OWNER).read_text())
        return f"process {int(d['pid'])} on {d['host']} ({d['command']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


@contextlib.contextmanager
def folder_lock(folder: Path, option: str = "out") -> Iterator[None]:
    """Hold ``folder``'s lock for the block; refused at once (exit 2) if another holds it."""
    from filelock import FileLock, Timeout

    lock = FileLock(str(folder / LOCK), timeout=0, thread_local=False)
    try:
        lock.acquire()
    except Timeout:
        raise refuse(
            option,
            str(folder),
            f"a folder no other sweep is writing to ({_holder(folder)} holds it; wait for it, "
            "or stop it and use --resume)",
        ) from None
    owner = folder / OWNER
    try:
        note = {"pid": os.getpid(), "host": socket.gethostname(), "command": " ".join(sys.argv)}
        with contextlib.suppress(OSError):
            owner.write_text(json.dumps(note))
        yield
    finally:
        with contextlib.suppress(OSError):
            owner.unlink()
        lock.release()
