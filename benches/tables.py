"""What the benches that add a section to benches/RESULTS.md share."""

from __future__ import annotations

from pathlib import Path


def append(path: Path | None, lines: list[str]) -> None:
    """Append a Markdown section (its lines) to ``path``, if one is given."""
    if path:
        with path.open("a") as f:
            f.write("\n".join(lines) + "\n")
