"""Statistics over runs and the Markdown tables of every study.

One convention everywhere (ablate, sweep, report, experiment, the resolution
study): a value that does not exist (None, an empty CSV cell, NaN) is left out;
the centre is the median and the spread the interquartile range, both by
numpy's default linear interpolation (``numpy.percentile``); a cell reads
``median [first quartile, third quartile]``; a cell with no value reads ``–``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Sequence

import numpy as np

from srnn_drake.core.files import atomic_write_text

#: The text of a cell whose value does not exist.
MISSING = "–"


def present(values: Iterable) -> list[float]:
    """The values that exist, as floats (None, "" and NaN left out)."""
    kept = []
    for value in values:
        if value is None or value == "":
            continue
        number = float(value)
        if not math.isnan(number):
            kept.append(number)
    return kept


def quartiles(values: Iterable) -> tuple[float, float, float] | None:
    """(median, first quartile, third quartile) of the values that exist; None if none."""
    kept = present(values)
    if not kept:
        return None
    q1, median, q3 = np.percentile(kept, [25, 50, 75])
    return float(median), float(q1), float(q3)


def median(values: Iterable) -> float | None:
    """The median of the values that exist; None if none."""
    stats = quartiles(values)
    return None if stats is None else stats[0]


def number(value, digits: int = 2) -> str:
    """A value with ``digits`` decimals (ints as they are); ``–`` when missing, ``∞``."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return MISSING
    if isinstance(value, float) and math.isinf(value):
        return "∞" if value > 0 else "-∞"
    if isinstance(value, (bool, int, np.integer)):
        return str(value)
    return f"{value:.{digits}f}"


def format_quartiles(stats: tuple[float, float, float] | None, digits: int) -> str:
    """``median [q1, q3]`` of :func:`quartiles`' result; ``–`` for None."""
    if stats is None:
        return MISSING
    centre, q1, q3 = stats
    return f"{centre:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"


def median_iqr(values: Iterable, digits: int = 1) -> str:
    """The cell of the convention: ``median [q1, q3]`` of the values that exist."""
    return format_quartiles(quartiles(values), digits)


def count(flags: Sequence) -> str:
    """``k/n``: how many of ``flags`` are true."""
    return f"{sum(bool(f) for f in flags)}/{len(flags)}"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A Markdown table; cells are written with ``str``."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def write_csv(path: str | os.PathLike, rows: Sequence[dict]) -> None:
    """One CSV line per row (atomically); columns in order of first appearance."""
    columns = list(dict.fromkeys(key for row in rows for key in row))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, restval="")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buffer.getvalue())


def format_seeds(seeds: Sequence[int]) -> str:
    """The ``--seeds`` text of some seeds: ``0-9`` for a range, else ``1,4,7``."""
    seeds = sorted(seeds)
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))
