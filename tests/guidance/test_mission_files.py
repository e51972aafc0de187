"""Mission files: valid .plan and WPL files, round trips, and each kind of malformed file."""

import copy
import json
import math
from pathlib import Path

import pytest

from guidance.mission_files import (
    MissionFileError,
    load_mission,
    mission_from_local,
    plan_document,
    read_plan,
    read_wpl,
    write_plan,
)

CAMPAIGNS = Path(__file__).resolve().parents[2] / "campaigns"
HOME = (45.372833, 8.292861, 120.0)
POINTS = [(0.0, 0.0, 100.0), (0.0, 300.0, 100.0), (250.0, 300.0, 110.0), (250.0, 0.0, 90.0)]


@pytest.fixture
def mission():
    return mission_from_local(HOME, POINTS, source="square")


@pytest.fixture
def document(mission):
    return plan_document(mission)


def write_json(tmp_path, document, name="m.plan"):
    path = tmp_path / name
    path.write_text(json.dumps(document))
    return path


def wpl_text(mission, frame=3):
    lines = ["QGC WPL 110",
             f"0\t1\t0\t16\t0\t0\t0\t0\t{mission.home_lat_deg:.9f}\t{mission.home_lon_deg:.9f}"
             f"\t{mission.home_altitude_m}\t1"]
    for index, w in enumerate(mission.waypoints, start=1):
        altitude = w.altitude_m + (mission.home_altitude_m if frame == 0 else 0.0)
        lines.append(f"{index}\t0\t{frame}\t16\t0\t0\t0\t0\t{w.lat_deg:.9f}\t{w.lon_deg:.9f}"
                     f"\t{altitude}\t1")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- valid files


@pytest.mark.parametrize("name, count", [("landslide", 20), ("paddy", 27), ("urban", 36)])
def test_shipped_missions_load(name, count):
    mission = load_mission(CAMPAIGNS / f"{name}.plan")
    assert len(mission.waypoints) == count
    assert all(w.altitude_m == pytest.approx(100.0) for w in mission.waypoints)
    assert mission.ignored_items == ()


def test_plan_round_trip(tmp_path, mission):
    path = write_plan(mission, tmp_path / "out.plan")
    back = read_plan(path)
    assert len(back.waypoints) == len(POINTS)
    for w, (north, east, altitude) in zip(back.waypoints, POINTS, strict=True):
        assert (w.north_m, w.east_m, w.altitude_m) == pytest.approx((north, east, altitude),
                                                                    abs=1e-6)
    assert back.home_altitude_m == HOME[2]
    assert not list(tmp_path.glob(".*tmp"))  # the atomic write left no temporary file
    document = json.loads(path.read_text())
    assert document["fileType"] == "Plan"
    assert {item["command"] for item in document["mission"]["items"]} == {16}


@pytest.mark.parametrize("frame", [3, 0])
def test_wpl_relative_and_absolute(tmp_path, mission, frame):
    path = tmp_path / "m.waypoints"
    path.write_text(wpl_text(mission, frame))
    back = read_wpl(path)
    assert [w.altitude_m for w in back.waypoints] == pytest.approx([p[2] for p in POINTS])
    assert [c for w in back.waypoints for c in (w.north_m, w.east_m)] == pytest.approx(
        [c for p in POINTS for c in p[:2]], abs=1e-3)
    assert load_mission(path).waypoints == back.waypoints  # told apart by content


def test_plan_absolute_altitude_is_made_relative(tmp_path, document):
    item = document["mission"]["items"][1]
    item["frame"], item["params"][6] = 0, HOME[2] + 80.0
    assert read_plan(write_json(tmp_path, document)).waypoints[1].altitude_m == pytest.approx(80.0)


def test_do_commands_are_skipped_and_listed(tmp_path, document):
    items = document["mission"]["items"]
    items.insert(2, {"autoContinue": True, "command": 206, "doJumpId": 9, "frame": 2,
                     "params": [10, 0, 1, 0, 0, 0, 0], "type": "SimpleItem"})
    mission = read_plan(write_json(tmp_path, document))
    assert len(mission.waypoints) == 4
    assert mission.ignored_items == ("mission.items[2] (command 206)",)


def test_null_yaw_param_is_accepted(tmp_path, document):
    assert document["mission"]["items"][0]["params"][3] is None
    read_plan(write_json(tmp_path, document))


# ---------------------------------------------------------------- malformed .plan


def _set(path, value):
    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return change


def _delete(path):
    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]
    return change


def _items(fn):
    def change(document):
        fn(document["mission"]["items"])
    return change


def _shift(index, north_m, east_m):
    """Move item ``index`` by a few metres (latitude and longitude steps at 45 deg)."""
    def change(document):
        params = document["mission"]["items"][index]["params"]
        params[4] = document["mission"]["items"][index - 1]["params"][4] + north_m / 111_132.0
        params[5] = document["mission"]["items"][index - 1]["params"][5] + east_m / 78_400.0
    return change


ITEMS = ("mission", "items")
MALFORMED_PLANS = [
    ("bad JSON", None, "line 1 column", "invalid JSON"),
    ("not a plan", _set(("fileType",), "Mission"), "fileType", "Plan"),
    ("no mission", _delete(("mission",)), "mission", "missing"),
    ("no home", _delete(("mission", "plannedHomePosition")), "plannedHomePosition", "expected"),
    ("home not numeric", _set(("mission", "plannedHomePosition"), ["a", 8.0, 0.0]),
     "plannedHomePosition", "latitude is not a number"),
    ("no items", _delete(ITEMS), "mission.items", "missing"),
    ("missing params", _items(lambda i: i[1].pop("params")), "mission.items[1]", "params"),
    ("missing command", _items(lambda i: i[2].pop("command")), "mission.items[2]", "command"),
    ("short params", _items(lambda i: i[1].__setitem__("params", [0, 0, 0])),
     "mission.items[1]", "7 values"),
    ("latitude text", _items(lambda i: i[1]["params"].__setitem__(4, "45.1")),
     "mission.items[1]", "latitude is not a number"),
    ("latitude NaN", _items(lambda i: i[1]["params"].__setitem__(4, float("nan"))),
     "mission.items[1]", "latitude is nan"),
    ("longitude infinite", _items(lambda i: i[2]["params"].__setitem__(5, float("inf"))),
     "mission.items[2]", "longitude is inf"),
    ("latitude range", _items(lambda i: i[1]["params"].__setitem__(4, 95.0)),
     "mission.items[1]", "outside [-90, 90]"),
    ("longitude range", _items(lambda i: i[3]["params"].__setitem__(5, -181.0)),
     "mission.items[3]", "outside [-180, 180]"),
    ("altitude null", _items(lambda i: i[0]["params"].__setitem__(6, None)),
     "mission.items[0]", "altitude is not a number"),
    ("far from home", _items(lambda i: i[3]["params"].__setitem__(4, 46.0)),
     "mission.items[3]", "km from home"),
    ("one waypoint", _items(lambda i: i.__delitem__(slice(1, None))), "mission.items",
     "at least 2"),
    ("duplicate", _items(lambda i: i[2].__setitem__("params", list(i[1]["params"]))),
     "mission.items[2]", "repeats the waypoint before it (mission.items[1])"),
    ("short leg", _shift(2, 12.0, 0.0), "mission.items[2]", "shorter than the 20 m"),
    ("complex item", _items(lambda i: i.append({"type": "ComplexItem",
                                                "complexItemType": "survey"})),
     "mission.items[4]", "survey is a complex item"),
    ("DO_JUMP", _items(lambda i: i.append({"type": "SimpleItem", "command": 177, "frame": 2,
                                           "params": [1, -1, 0, 0, 0, 0, 0]})),
     "mission.items[4]", "DO_JUMP"),
    ("takeoff", _items(lambda i: i[0].__setitem__("command", 22)), "mission.items[0]",
     "navigation command other than NAV_WAYPOINT"),
    ("terrain frame", _items(lambda i: i[1].__setitem__("frame", 10)), "mission.items[1]",
     "terrain"),
    ("local frame", _items(lambda i: i[1].__setitem__("frame", 1)), "mission.items[1]",
     "not a global frame"),
    ("command float", _items(lambda i: i[1].__setitem__("command", 16.5)), "mission.items[1]",
     "command is not an integer"),
    ("item not object", _items(lambda i: i.__setitem__(1, [1, 2])), "mission.items[1]",
     "expected an object"),
]


@pytest.mark.parametrize("case, change, item, problem", MALFORMED_PLANS,
                         ids=[case[0] for case in MALFORMED_PLANS])
def test_malformed_plan(tmp_path, document, case, change, item, problem):
    if change is None:
        path = tmp_path / "m.plan"
        path.write_text(json.dumps(document)[:-5])
    else:
        document = copy.deepcopy(document)
        change(document)
        path = write_json(tmp_path, document)
    with pytest.raises(MissionFileError) as info:
        load_mission(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    assert item in message and problem in message, message


def test_missing_file(tmp_path):
    with pytest.raises(MissionFileError, match="no such file"):
        load_mission(tmp_path / "none.plan")


def test_a_mission_file_error_is_a_value_error():
    assert issubclass(MissionFileError, ValueError)


def test_min_leg_follows_the_proximity_radius(tmp_path, document):
    path = write_json(tmp_path, document)
    with pytest.raises(MissionFileError, match="shorter than the 300 m"):
        load_mission(path, min_leg_m=300.0)


# ---------------------------------------------------------------- malformed WPL


def _wpl_lines(fn):
    def change(text):
        lines = text.splitlines()
        fn(lines)
        return "\n".join(lines) + "\n"
    return change


def _wpl_field(line: int, field: int, value: str):
    """Set field ``field`` of line ``line`` (0: the header) to ``value``."""
    def change(lines):
        fields = lines[line].split("\t")
        fields[field] = value
        lines[line] = "\t".join(fields)
    return _wpl_lines(change)


MALFORMED_WPL = [
    ("header", _wpl_lines(lambda lines: lines.__setitem__(0, "QGC WPL 120")), "line 1",
     "header"),
    ("field count", _wpl_lines(lambda lines: lines.__setitem__(3, lines[3].rsplit("\t", 1)[0])),
     "line 4", "12 tab-separated fields, got 11"),
    ("latitude text", _wpl_field(3, 8, "N45.3"), "line 4", "latitude is not a number"),
    ("latitude nan", _wpl_field(3, 8, "nan"), "line 4", "latitude is nan"),
    ("sequence", _wpl_field(4, 0, "7"), "line 5", "index 7 out of sequence (expected 3)"),
    ("only home", _wpl_lines(lambda lines: lines.__delitem__(slice(3, None))), "file",
     "at least 2"),
    ("no home", _wpl_lines(lambda lines: lines.__delitem__(slice(1, None))), "line 2", "home"),
    ("longitude range", _wpl_field(2, 9, "200.0"), "line 3", "outside [-180, 180]"),
]


@pytest.mark.parametrize("case, change, item, problem", MALFORMED_WPL,
                         ids=[case[0] for case in MALFORMED_WPL])
def test_malformed_wpl(tmp_path, mission, case, change, item, problem):
    path = tmp_path / "m.waypoints"
    path.write_text(change(wpl_text(mission)))
    with pytest.raises(MissionFileError) as info:
        read_wpl(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert item in message and problem in message, message


def test_mission_geometry(mission):
    assert mission.leg_lengths_m == pytest.approx((300.0, 250.0, 300.0), abs=1e-6)
    assert mission.path_length_m == pytest.approx(850.0, abs=1e-6)
    assert mission.points()[2] == pytest.approx(POINTS[2], abs=1e-6)
    assert math.isclose(mission.frame.lat_deg, HOME[0])
