"""The one progress bar: rich's, on stderr (stdout carries the results, e.g. ``--json``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["Bar", "progress_bar"]

Bar = Callable[..., None]
"""``bar(done)`` moves the bar (``describe=`` relabels it); ``bar(None)`` stops and clears it."""


def progress_bar(
    label: str,
    total: float,
    *,
    rate: str | None = None,
    remaining: bool = True,
    transient: bool = True,
    width: int | None = None,
) -> Bar:
    """A started bar of ``total`` units, labelled ``label``.

    ``rate`` names the unit of a rate column (``"runs"`` gives ``1,234
    runs/s``); ``remaining`` adds the time remaining; a ``transient`` bar
    leaves nothing behind when stopped (a log keeps no stale bar); ``width``
    pads the label (a bar whose label changes).
    """
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task: Any) -> Text:
            return Text(f"{task.speed:,.0f} {rate}/s" if task.speed else "")

    columns: list[Any] = [
        TextColumn(f"{{task.description:<{width}}}" if width else "{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
    ]
    if rate:
        columns.append(Rate())
    columns.append(TimeElapsedColumn())
    if remaining:
        columns.append(TimeRemainingColumn())
    bar = Progress(*columns, transient=transient, console=Console(stderr=True))
    task = bar.add_task(label, total=total)
    bar.start()

    def update(done: float | None, describe: str | None = None) -> None:
        if done is None:
            bar.stop()
            return
        if describe is None:
            bar.update(task, completed=done)
        else:
            bar.update(task, completed=done, description=describe)

    return update
