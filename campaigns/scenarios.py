"""Scenarios: a mission name or a mission file, and the mission's fixed wind direction.

``landslide``, ``paddy`` and ``urban`` name the three missions of the paper, stored next to
this module as QGroundControl ``.plan`` files (written by the guidance package's author, see
``campaigns/MISSIONS.md``). Anything else is taken as a path to a ``.plan`` or QGC WPL
``.waypoints`` file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

__all__ = ["MISSIONS", "WIND_TO_DEG", "Scenario", "ScenarioError", "resolve_scenario",
           "check_mission_file"]

_HERE = Path(__file__).resolve().parent

#: The paper's missions and their files.
MISSIONS: dict[str, Path] = {name: _HERE / f"{name}.plan" for name in ("landslide", "paddy",
                                                                        "urban")}

#: Fixed wind direction per mission, degrees clockwise from north, where the air moves
#: toward. The paper draws the direction as an arrow on its figures but gives no number;
#: these are chosen here so that each mission has legs across and along the wind.
WIND_TO_DEG: dict[str, float] = {"landslide": 45.0, "paddy": 90.0, "urban": 30.0}

#: Direction used for a mission given as a file, unless ``--wind-direction`` says otherwise.
DEFAULT_WIND_TO_DEG = 0.0

_SUFFIXES = (".plan", ".waypoints", ".txt")


class ScenarioError(ValueError):
    """The scenario is neither a known mission nor a readable mission file."""


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario.

    Attributes
    ----------
    name : str
        Short name used in output folder names (the mission name or the file's stem).
    path : Path
        Absolute path of the mission file.
    wind_to_deg : float
        The mission's fixed wind direction (see :data:`WIND_TO_DEG`).
    """

    name: str
    path: Path
    wind_to_deg: float


def resolve_scenario(text: str) -> Scenario:
    """Turn ``landslide|paddy|urban`` or a file path into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        With a one-line message naming what is wrong.
    """
    if text in MISSIONS:
        path = MISSIONS[text]
        if not path.is_file():
            raise ScenarioError(f"scenario {text!r}: mission file {path} is missing")
        return Scenario(text, path, WIND_TO_DEG[text])
    path = Path(text).expanduser()
    if path.suffix.lower() not in _SUFFIXES and not path.exists():
        raise ScenarioError(
            f"scenario {text!r}: expected one of {', '.join(MISSIONS)} or a path to a "
            ".plan / .waypoints file"
        )
    if not path.is_file():
        raise ScenarioError(f"scenario {text!r}: no such mission file")
    return Scenario(path.stem, path.resolve(), DEFAULT_WIND_TO_DEG)


def check_mission_file(path: str | Path) -> None:
    """Parse the mission file at ``path`` now, so that a bad file is a usage error before a
    command writes anything.

    Raises
    ------
    ScenarioError
        One line naming the file: unreadable, malformed, or fewer than two waypoints.
    """
    from guidance.mission_files import load_mission

    try:
        mission = load_mission(path)
    except (OSError, ValueError, KeyError) as exc:
        line = str(exc).splitlines()[0]  # the loader's messages name the file already
        raise ScenarioError(line if str(path) in line else f"{path}: {line}") from None
    if len(mission.waypoints) < 2:
        raise ScenarioError(f"{path}: a mission needs at least 2 waypoints")
