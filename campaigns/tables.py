"""Cells and rows of the text tables the scripts and experiments print and write.

One home for what their tables share: a number in a format spec with a mark for a value
that is missing (``n/a``, or ``-`` where a table says so), a share printed as a percentage
(``100 x share``), and the rows of a markdown table, ``| a | b |`` under a header and its
``|---|---|`` rule.
"""

from __future__ import annotations

import math

__all__ = ["number", "percent", "markdown_row", "markdown_rule", "markdown_header",
           "markdown_table"]


def number(value, spec: str, *, scale: float = 1.0, unit: str = "", missing: str = "n/a",
           nan_missing: bool = False) -> str:
    """``format(value * scale, spec) + unit``, or ``missing`` when ``value`` is None (and
    when it is NaN, with ``nan_missing``). ``value`` is not multiplied when ``scale`` is 1,
    so that an integer keeps an integer spec (``"d"``)."""
    if value is None or (nan_missing and isinstance(value, float) and math.isnan(value)):
        return missing
    if scale != 1.0:
        value = value * scale
    return format(value, spec) + unit


def percent(share, spec: str = ".1f", *, unit: str = "", missing: str = "n/a",
            nan_missing: bool = False) -> str:
    """A share (a fraction of one) as a percentage: ``format(100 * share, spec) + unit``,
    or ``missing`` as :func:`number` says (e.g. ``percent(0.0123, ".2f") == "1.23"``)."""
    return number(share, spec, scale=100, unit=unit, missing=missing,
                  nan_missing=nan_missing)


def markdown_row(cells) -> str:
    """One markdown table row: ``| a | b | c |``."""
    return "| " + " | ".join(cells) + " |"


def markdown_rule(columns: int) -> str:
    """The rule under a markdown header of ``columns`` columns: ``|---|---|``."""
    return "|" + "---|" * columns


def markdown_header(header) -> list[str]:
    """A markdown table's header row and its rule."""
    header = list(header)
    return [markdown_row(header), markdown_rule(len(header))]


def markdown_table(header, rows) -> str:
    """A markdown table: ``header`` (cells), its rule, then one row per item of ``rows``
    (each a sequence of cells), lines joined by newlines (no newline at the end)."""
    return "\n".join([*markdown_header(header), *(markdown_row(row) for row in rows)])
