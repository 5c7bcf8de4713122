"""Outputs: their paths checked before any work, written aside and renamed, faults named.

Every file gaitmodes writes (a figure, a state, a video, a report, a sweep's
store) goes through here:

- :func:`check_target` refuses, before any work, a path that cannot be
  written: a folder that is missing, not a folder, not writable or behind a
  symlink loop, a name the file system does not allow, a target that is a
  folder or not a regular file (``/dev/full``), or a disk with no space
  left. A refusal is a :class:`~gaitmodes.errors.ConfigError` naming the
  option (exit 2).
- :func:`atomic` writes to a file aside in the same folder and renames it
  into place when whole, so that a kill or a fault at any moment leaves the
  old file or the new one, never part of one.
- :func:`write_fault` turns the system's error during a write (no space,
  an I/O error, a read-only file system) into an
  :class:`~gaitmodes.errors.OutputError` that names the path and the
  system's reason (exit 74).
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from collections.abc import Iterator, Sequence
from pathlib import Path

from .checks import refuse, show
from .errors import OutputError

__all__ = [
    "ASIDE_BYTES",
    "MIN_FREE_BYTES",
    "WRITE_ERRNOS",
    "atomic",
    "check_folder",
    "check_target",
    "write_fault",
    "write_text",
]

MIN_FREE_BYTES = 64 * 1024
"""An output folder's file system needs at least this much free space to start."""

ASIDE_BYTES = 40
"""What :func:`atomic` adds to a file's name for the file it writes aside."""

WRITE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG, errno.EACCES, errno.EPERM}
)
"""The system errors of a write that failed for a fault of the machine (exit 74)."""


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_folder(option: str, folder: str | os.PathLike[str], *, create: bool = False) -> Path:
    """A folder outputs may be written into; refused (exit 2) naming ``option`` otherwise.

    With ``create``, a folder that does not exist yet is allowed where its
    nearest existing parent could hold it (the caller creates it).
    """
    path = Path(folder)
    probe = path
    if create:
        while not os.path.lexists(probe) and probe != probe.parent:
            probe = probe.parent
    try:
        st = os.stat(probe)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise refuse(option, str(folder), "a path without a symlink loop") from None
        if exc.errno == errno.ENAMETOOLONG:
            raise refuse(option, str(folder), "a shorter path") from None
        raise refuse(
            option, str(folder), f"an existing folder ({show(str(probe))}: {exc.strerror})"
        ) from None
    if not stat.S_ISDIR(st.st_mode):
        raise refuse(option, str(folder), f"a folder ({show(str(probe))} is not one)")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise refuse(option, str(folder), f"a folder you can write ({show(str(probe))} is not)")
    _check_space(option, probe)
    return path


def _check_space(option: str, folder: Path) -> None:
    try:
        vfs = os.statvfs(folder)
    except OSError:  # pragma: no cover - a file system that cannot say
        return
    if vfs.f_flag & os.ST_RDONLY:
        raise refuse(option, str(folder), "a folder on a file system that is not read-only")
    free = vfs.f_bavail * vfs.f_frsize
    if free < MIN_FREE_BYTES:
        raise OutputError(
            f"{option} = {show(str(folder))}: no space left on its file system "
            f"({free} bytes free); free some, or write elsewhere"
        )


def check_target(option: str, path: str | os.PathLike[str], suffixes: Sequence[str] = ()) -> Path:
    """An output file's path, checked before any work (see the module's notes).

    A path without a suffix gets the first of ``suffixes`` (when given);
    the path returned is the file that will be written.
    """
    text = os.fspath(path)
    if not text or "\0" in text:
        raise refuse(option, text, "a file name (not empty, no NUL)")
    target = Path(text)
    if suffixes:
        if target.suffix == "":
            target = target.with_name(target.name + suffixes[0])
        if target.suffix.lower() not in suffixes:
            raise refuse(option, text, f"a file ending in {', '.join(suffixes)}")
    folder = target.parent
    if not os.path.isdir(folder):
        try:
            os.stat(folder)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise refuse(option, text, "a path without a symlink loop") from None
        raise refuse(option, text, f"a file in an existing folder ({show(str(folder))} is not one)")
    # Room for the suffix of the file written aside (:func:`atomic`).
    room = _name_max(folder) - ASIDE_BYTES
    if len(target.name.encode()) > room:
        raise refuse(option, text, f"a file name of at most {room} bytes")
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise refuse(option, text, "a path without a symlink loop") from None
        raise refuse(option, text, f"a path that can be written ({exc.strerror})") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise refuse(option, text, "a file name (this is a folder)")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise refuse(option, text, "a regular file (this is a device, a pipe or a socket)")
    check_folder(option, folder)
    return target


def write_fault(path: str | os.PathLike[str], exc: OSError) -> OutputError:
    """The one-line error of a write to ``path`` that the system refused."""
    reason = exc.strerror or str(exc)
    # The whole path (repr: control characters escaped), never trimmed.
    return OutputError(f"could not write {os.fspath(path)!r}: {reason}")


@contextlib.contextmanager
def atomic(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a path aside of ``path`` (same folder) to write; renamed into place when whole.

    On any exception the file aside is removed; an ``OSError`` of the write
    becomes an :class:`~gaitmodes.errors.OutputError` naming ``path``.
    """
    target = Path(path)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.partial{target.suffix}")
    try:
        yield tmp
        os.replace(tmp, target)
    except OSError as exc:
        raise write_fault(target, exc) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic`."""
    with atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
