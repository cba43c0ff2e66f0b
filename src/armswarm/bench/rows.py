"""What the benchmarks do alike with their result rows (one dict per system and problem): write them as CSV,
and group them per family or scenario (then all together) and system for their summaries."""

from __future__ import annotations

import csv
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path


def columns(rows: Iterable[Mapping]) -> list[str]:
    """Every key of ``rows``, in the order they first appear."""
    return list(dict.fromkeys(k for r in rows for k in r))


def write_csv(rows: Iterable[Mapping], path: Path, fields: Sequence[str] | None = None) -> Path:
    """``rows`` as CSV at ``path`` (which must be a file in an existing folder), with the columns ``fields``
    (default :func:`columns` of ``rows``, which then must be a sequence); a missing value is empty."""
    fields = columns(rows) if fields is None else fields
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def by_group_and_system(rows: Sequence[Mapping], key: str) -> Iterator[tuple[str, str, list[Mapping]]]:
    """(group, system, the rows of both) for every value of ``rows``' ``key`` and then "all" (every row), and
    every system, in the order of their first rows; a pair without rows is left out."""
    systems = list(dict.fromkeys(r["system"] for r in rows))
    for group in [*dict.fromkeys(r[key] for r in rows), "all"]:
        for system in systems:
            sel = [r for r in rows if r["system"] == system and (group == "all" or r[key] == group)]
            if sel:
                yield group, system, sel
