"""``QGC WPL 110`` text files: a header line, then 12 tab-separated fields an item, home
first (its altitude above mean sea level)."""

from __future__ import annotations

from pathlib import Path

from guidance.mission_files.mission import (
    ABSOLUTE_FRAMES,
    DEFAULT_MIN_LEG_M,
    Mission,
    MissionFileError,
    build_mission,
    check_altitude,
    check_integer,
    check_latitude,
    check_longitude,
    classify_item,
    read_text,
)

__all__ = ["WPL_HEADER", "parse_wpl", "read_wpl"]

WPL_HEADER = "QGC WPL 110"


def _wpl_float(source: str, item: str, name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MissionFileError(source, item, f"{name} is not a number ({text!r})") from None
    return value


def parse_wpl(source: str, text: str, min_leg_m: float) -> Mission:
    """The mission of the ``QGC WPL 110`` ``text`` read from ``source``."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != WPL_HEADER:
        first = lines[0].strip() if lines else ""
        raise MissionFileError(source, "line 1", f"expected the header {WPL_HEADER!r}, "
                               f"got {first[:40]!r}")
    home_point = None
    entries, ignored = [], []
    sequence = 0
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        item = f"line {number}"
        fields = line.split()
        if len(fields) != 12:
            raise MissionFileError(source, item,
                                   f"expected 12 tab-separated fields, got {len(fields)}")
        values = [_wpl_float(source, item, name, field) for name, field in zip(
            ("index", "current", "frame", "command", "param1", "param2", "param3", "param4",
             "latitude", "longitude", "altitude", "autocontinue"), fields, strict=True)]
        index = check_integer(source, item, "index", values[0])
        if index != sequence:
            raise MissionFileError(source, item, f"index {index} out of sequence "
                                   f"(expected {sequence})")
        sequence += 1
        frame = check_integer(source, item, "frame", values[2])
        command = check_integer(source, item, "command", values[3])
        if index == 0:  # line 0 is home, with its altitude above mean sea level
            home_point = (check_latitude(source, item, values[8]),
                          check_longitude(source, item, values[9]),
                          check_altitude(source, item, values[10]))
            continue
        if classify_item(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        altitude = check_altitude(source, item, values[10])
        if frame in ABSOLUTE_FRAMES:
            altitude -= home_point[2]
        entries.append((item, check_latitude(source, item, values[8]),
                        check_longitude(source, item, values[9]), altitude))
    if home_point is None:
        raise MissionFileError(source, "line 2", "missing the home line (index 0)")
    return build_mission(source, home_point, "file", entries, min_leg_m, None, ignored)


def read_wpl(path: str | Path, *, min_leg_m: float = DEFAULT_MIN_LEG_M) -> Mission:
    """Read a ``QGC WPL 110`` text file (line 0 after the header is home).

    Parameters and errors as :func:`read_plan`.
    """
    path = Path(path)
    return parse_wpl(str(path), read_text(path), min_leg_m)
