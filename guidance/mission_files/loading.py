"""A mission file of either format, told apart by its content."""

from __future__ import annotations

from pathlib import Path

from guidance.mission_files.mission import DEFAULT_MIN_LEG_M, Mission, read_text
from guidance.mission_files.qgc_plan import parse_plan
from guidance.mission_files.qgc_wpl import parse_wpl

__all__ = ["load_mission"]


def load_mission(path: str | Path, *, min_leg_m: float = DEFAULT_MIN_LEG_M) -> Mission:
    """Read a ``.plan`` or ``QGC WPL`` mission file, told apart by content, not by name.

    Parameters and errors as :func:`read_plan`.
    """
    path = Path(path)
    text = read_text(path)
    if text.lstrip().startswith("QGC WPL"):
        return parse_wpl(str(path), text, min_leg_m)
    return parse_plan(str(path), text, min_leg_m)
