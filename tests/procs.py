"""Processes the tests start: their own ports, always killed, and their stop measured fairly.

A test that starts a process does so in ``with started(...) as proc:``; the
process is killed when the block ends, however it ends, so that a failing
test leaves nothing running to trip the next one.

How fast a process stops after Ctrl-C is measured in CPU time as well as in
wall time (:func:`stop`). On a loaded machine the wall time from the signal
to the exit can be many times the work done in it, while the CPU time the
process spends after the signal is what it computes before it notices: a
process that ignores the signal and computes on shows it on any machine,
and a loaded one does not make a prompt stop look slow. The wall time is
then held to a generous bound that catches a process that hangs without
computing (a lock, a sleep).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

TICK = os.sysconf("SC_CLK_TCK")
WALL_BOUND = 15.0
"""Seconds from a signal to the exit that no loaded machine explains (a hang)."""


def free_port() -> int:
    """A port no one listens on now (the kernel's pick)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of a running process so far (its threads together)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def wait_until(cond: Any, timeout: float = 60.0, what: str = "condition") -> None:
    """Wait until ``cond()`` is true (polled every 20 ms; an AssertionError after ``timeout``)."""
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"{what} not met within {timeout} s"
        time.sleep(0.02)


def wait_for_cpu(proc: subprocess.Popen[Any], seconds: float, timeout: float = 120.0) -> None:
    """Wait until ``proc`` has computed for ``seconds`` of CPU (it is at work, not starting)."""
    deadline = time.monotonic() + timeout
    while cpu_seconds(proc.pid) < seconds:
        assert proc.poll() is None, "the process ended before it was at work"
        assert time.monotonic() < deadline, f"the process did not compute {seconds} s of CPU"
        time.sleep(0.02)


def wait_for_port(port: int, proc: subprocess.Popen[Any], timeout: float = 120.0) -> None:
    """Wait until something accepts connections on ``port`` (or ``proc`` dies)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
            return
        except OSError:
            assert proc.poll() is None, f"the server exited with {proc.returncode}"
            assert time.monotonic() < deadline, f"nothing listens on port {port}"
            time.sleep(0.05)


@contextlib.contextmanager
def started(args: list[Any], **kw: Any) -> Iterator[subprocess.Popen[Any]]:
    """``subprocess.Popen(args, **kw)``, killed (and reaped) when the block ends."""
    proc = subprocess.Popen([str(a) for a in args], **kw)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        with contextlib.suppress(Exception):
            proc.communicate(timeout=30)


@dataclass
class Stopped:
    """How a process ended after a signal."""

    returncode: int
    out: str | bytes
    err: str | bytes
    wall: float
    """Seconds from the signal to the exit."""
    cpu: float
    """CPU seconds the process spent after the signal (its threads together)."""
    terminal: bytes = b""
    """What it wrote to ``drain`` (a terminal's master side) after the signal."""


def _read_fd(fd: int, into: list[bytes]) -> None:
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:  # the child closed the terminal
            return
        if not chunk:
            return
        into.append(chunk)


def stop(
    proc: subprocess.Popen[Any], sig: int = signal.SIGINT, drain: int | None = None
) -> Stopped:
    """Send ``sig``, collect the output, and measure the stop in wall and CPU time.

    The process is reaped here (``os.wait4``, whose resource usage gives its
    CPU time to the end), so its pipes, and the file descriptor ``drain``
    (a pty's master side), are read on threads meanwhile.
    """
    got: dict[str, Any] = {}
    readers = []
    terminal: list[bytes] = []
    if drain is not None:
        t = threading.Thread(target=_read_fd, args=(drain, terminal))
        t.start()
        readers.append(t)
    for name in ("stdout", "stderr"):
        pipe = getattr(proc, name)
        if pipe is not None:
            t = threading.Thread(target=lambda p=pipe, n=name: got.__setitem__(n, p.read()))
            t.start()
            readers.append(t)
    before = cpu_seconds(proc.pid)
    sent = time.monotonic()
    proc.send_signal(sig)
    deadline = sent + 120
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError("the process did not stop within 120 s of the signal")
        time.sleep(0.005)
    wall = time.monotonic() - sent
    proc.returncode = os.waitstatus_to_exitcode(status)
    for t in readers:
        t.join(timeout=30)
    empty = "" if proc.text_mode else b""  # type: ignore[attr-defined]
    return Stopped(
        returncode=proc.returncode,
        out=got.get("stdout", empty),
        err=got.get("stderr", empty),
        wall=wall,
        cpu=usage.ru_utime + usage.ru_stime - before,
        terminal=b"".join(terminal),
    )


def assert_prompt(s: Stopped, cpu: float = 1.0) -> None:
    """A stop within a second of work (``cpu`` CPU seconds, threads together) and no hang."""
    assert s.cpu < cpu, f"{s.cpu:.2f} s of CPU after the signal (allowed < {cpu})"
    assert s.wall < WALL_BOUND, f"{s.wall:.1f} s from the signal to the exit"
