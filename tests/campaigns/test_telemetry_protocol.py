"""The vehicle's side of the MAVLink protocols, in this process, against a pymavlink ground
station on loopback (no simulation): mission upload with home as item 0 and the result of
each kind of bad mission, the parameter protocol, commands and their COMMAND_ACK, modes in
the heartbeat, sensor bits, STATUSTEXT chunks, garbage."""

import math
import socket
import time

import pytest

from campaigns.sil.flight_modes import FlightMode, Navigator
from campaigns.telemetry import PARAMETERS, VehicleLink, url_for_run
from campaigns.telemetry.mavlink import mavlink, mavutil
from campaigns.telemetry.modes import CUSTOM_MODES, base_mode
from guidance.heading_loop import HeadingLoop
from guidance.mission_files import mission_from_local
from guidance.settings import GuidanceSettings
from guidance.waypoints import NavState, WaypointGuidance
from .loopback import NORTH, east_deg_per_m, free_udp_port

HOME = (45.4953, 9.7965, 250.0)
EAST = east_deg_per_m(HOME[0])


class Pair:
    """A VehicleLink and a ground station, pumped by hand."""

    def __init__(self, **link_args):
        port = free_udp_port()
        self.gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                              source_component=190)
        self.link = VehicleLink(f"udpout:127.0.0.1:{port}", **link_args)
        self.messages = []
        self.link.heartbeat()  # the ground station learns the vehicle's address
        self.expect("HEARTBEAT")

    def send(self, name, *args):
        getattr(self.gcs.mav, f"{name}_send")(*args)

    def expect(self, kind, seconds=2.0, where=lambda m: True):
        """Pump both ends until a message of ``kind`` (a name or a tuple of names) matching
        ``where`` arrives; every message received is kept in ``messages``."""
        kinds = (kind,) if isinstance(kind, str) else kind
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.link.poll()
            message = self.gcs.recv_match(blocking=True, timeout=0.01)
            if message is None:
                continue
            self.messages.append(message)
            if message.get_type() in kinds and where(message):
                return message
        raise AssertionError(f"no {kind} within {seconds} s")

    def texts(self):
        """The STATUSTEXTs received, chunks joined (MAVLink 2's id and chunk_seq)."""
        texts, pending = [], {}
        for m in self.messages:
            if m.get_type() != "STATUSTEXT":
                continue
            if m.id == 0:
                texts.append(m.text)
                continue
            pending.setdefault(m.id, {})[m.chunk_seq] = m.text
            if len(m.text) < 50:
                chunks = pending.pop(m.id)
                texts.append("".join(chunks[k] for k in sorted(chunks)))
        return texts

    def text_with(self, words, seconds=2.0):
        """The first STATUSTEXT (received already, or to come) that contains ``words``."""
        deadline = time.monotonic() + seconds
        while True:
            for text in self.texts():
                if words in text:
                    return text
            if time.monotonic() > deadline:
                raise AssertionError(f"no STATUSTEXT with {words!r}: {self.texts()}")
            try:
                self.expect("STATUSTEXT", 0.2)
            except AssertionError:
                pass

    def close(self):
        self.link.close()
        self.gcs.close()


@pytest.fixture
def pair():
    p = Pair()
    yield p
    p.close()


def item(seq, lat, lon, alt, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
         command=mavlink.MAV_CMD_NAV_WAYPOINT):
    return (seq, frame, command, lat, lon, alt)


def mission_items(points, home=HOME, home_frame=mavlink.MAV_FRAME_GLOBAL):
    """Home as item 0 (AMSL), then waypoints (north, east, alt above home)."""
    items = [item(0, home[0], home[1], home[2], home_frame)]
    for seq, (north, east, alt) in enumerate(points, start=1):
        items.append(item(seq, home[0] + north * NORTH, home[1] + east * EAST, alt))
    return items


SQUARE = [(200.0, 0.0, 100.0), (200.0, 300.0, 100.0), (500.0, 300.0, 100.0)]


def upload(pair, items):
    """The upload protocol from the ground station's side; returns the MISSION_ACK."""
    pair.send("mission_count", 1, 1, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
    while True:
        message = pair.expect(("MISSION_REQUEST_INT", "MISSION_ACK"), 3.0)
        if message.get_type() == "MISSION_ACK":
            return message
        _, frame, command, lat, lon, alt = items[message.seq]
        pair.send("mission_item_int", 1, 1, message.seq, frame, command, 0, 1, 0, 0, 0, math.nan,
                  round(lat * 1e7), round(lon * 1e7), alt, mavlink.MAV_MISSION_TYPE_MISSION)


def test_a_mission_with_home_as_item_0_is_accepted_and_served_back(pair):
    ack = upload(pair, mission_items(SQUARE))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    mission = pair.link.uploaded
    assert (mission.home_lat_deg, mission.home_lon_deg, mission.home_altitude_m) == \
        pytest.approx(HOME, abs=1e-7)
    assert len(mission.waypoints) == 3
    assert [w.altitude_m for w in mission.waypoints] == [100.0] * 3
    assert mission.waypoints[0].north_m == pytest.approx(200.0, abs=0.5)
    assert pair.text_with("mission accepted").startswith("mission accepted: 3 waypoints, 60")
    home = pair.expect("HOME_POSITION")
    assert home.latitude == round(HOME[0] * 1e7) and home.altitude == 250_000
    # the download is the same items: home first, then the waypoints above home
    pair.send("mission_request_list", 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
    assert pair.expect("MISSION_COUNT").count == 4
    pair.send("mission_request_int", 1, 1, 0, mavlink.MAV_MISSION_TYPE_MISSION)
    zero = pair.expect("MISSION_ITEM_INT", where=lambda m: m.seq == 0)
    assert (zero.frame, zero.z) == (mavlink.MAV_FRAME_GLOBAL, pytest.approx(250.0))
    pair.send("mission_request", 1, 1, 2, mavlink.MAV_MISSION_TYPE_MISSION)
    two = pair.expect("MISSION_ITEM", where=lambda m: m.seq == 2)
    assert two.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT and two.z == 100.0
    assert two.y == pytest.approx(HOME[1] + 300.0 * EAST, abs=1e-6)
    pair.send("mission_request_int", 1, 1, 9, mavlink.MAV_MISSION_TYPE_MISSION)
    assert pair.expect("MISSION_ACK").type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_an_absolute_frame_is_read_above_mean_sea_level(pair):
    items = mission_items(SQUARE)
    seq, _, command, lat, lon, _ = items[2]
    items[2] = (seq, mavlink.MAV_FRAME_GLOBAL_INT, command, lat, lon, 370.0)
    assert upload(pair, items).type == mavlink.MAV_MISSION_ACCEPTED
    assert pair.link.uploaded.waypoints[1].altitude_m == pytest.approx(120.0)


def _with(items, seq, **changes):
    names = ("seq", "frame", "command", "lat", "lon", "alt")
    values = dict(zip(names, items[seq]))
    values.update(changes)
    out = list(items)
    out[seq] = tuple(values[n] for n in names)
    return out


BASE = mission_items(SQUARE)


@pytest.mark.parametrize("items, result, words", [
    # the case: a waypoint at 0 m above home (item 0 taken as a waypoint would be)
    (_with(BASE, 2, alt=0.0), mavlink.MAV_MISSION_INVALID_PARAM7, "item 2: altitude 0 m"),
    (_with(BASE, 2, frame=mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT),
     mavlink.MAV_MISSION_UNSUPPORTED_FRAME, "item 2: frame 11"),
    (_with(BASE, 1, command=mavlink.MAV_CMD_NAV_TAKEOFF), mavlink.MAV_MISSION_UNSUPPORTED,
     "item 1: command 22"),
    (_with(BASE, 3, command=mavlink.MAV_CMD_DO_JUMP), mavlink.MAV_MISSION_UNSUPPORTED,
     "item 3: DO_JUMP"),
    (_with(BASE, 3, lat=95.0), mavlink.MAV_MISSION_INVALID_PARAM5_X, "item 3: latitude"),
    (_with(BASE, 3, lon=-200.0), mavlink.MAV_MISSION_INVALID_PARAM6_Y, "item 3: longitude"),
    (_with(BASE, 0, lat=-91.0), mavlink.MAV_MISSION_INVALID_PARAM5_X, "item 0: latitude"),
    (_with(BASE, 3, lat=BASE[2][3] + 10.0 * NORTH, lon=BASE[2][4]), mavlink.MAV_MISSION_INVALID,
     "item 3: leg from item 2 is 10.0 m, shorter than WP_RADIUS 20 m"),
    (_with(BASE, 3, lat=BASE[2][3], lon=BASE[2][4]), mavlink.MAV_MISSION_INVALID,
     "item 3: repeats the waypoint before it"),
    (_with(BASE, 3, lat=HOME[0] + 0.5), mavlink.MAV_MISSION_INVALID, "km from home"),
    (BASE[:2] + [_with(BASE, 2, command=mavlink.MAV_CMD_DO_CHANGE_SPEED)[2]],
     mavlink.MAV_MISSION_INVALID, "1 waypoint(s)"),
    (_with(BASE, 0, command=mavlink.MAV_CMD_NAV_LOITER_UNLIM), mavlink.MAV_MISSION_UNSUPPORTED,
     "item 0: home"),
])
def test_a_mission_it_cannot_fly_gets_the_result_that_names_the_problem(pair, items, result,
                                                                        words):
    ack = upload(pair, items)
    assert ack.type == result, (ack.type, pair.texts())
    assert pair.link.uploaded is None
    assert words in pair.text_with("mission refused"), pair.texts()
    assert words in pair.link.upload_error
    # and the vehicle still takes a good one afterwards
    assert upload(pair, BASE).type == mavlink.MAV_MISSION_ACCEPTED


@pytest.mark.parametrize("count, result", [(0, mavlink.MAV_MISSION_INVALID),
                                           (2, mavlink.MAV_MISSION_INVALID),
                                           (5000, mavlink.MAV_MISSION_NO_SPACE)])
def test_a_count_that_cannot_be_a_mission_is_refused_at_once(pair, count, result):
    pair.send("mission_count", 1, 1, count, mavlink.MAV_MISSION_TYPE_MISSION)
    assert pair.expect("MISSION_ACK").type == result


def test_the_start_check_runs_before_the_ack():
    p = Pair()
    try:
        def no_start(mission):
            raise ValueError("altitude_m must be in [5, 5000]")

        p.link.check_start = no_start
        ack = upload(p, BASE)
        assert ack.type == mavlink.MAV_MISSION_INVALID
        assert "cannot start there: altitude_m" in p.link.upload_error
    finally:
        p.close()


def test_empty_fence_and_rally_lists_are_accepted_others_not(pair):
    pair.send("mission_count", 1, 1, 0, mavlink.MAV_MISSION_TYPE_FENCE)
    assert pair.expect("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    pair.send("mission_count", 1, 1, 3, mavlink.MAV_MISSION_TYPE_RALLY)
    assert pair.expect("MISSION_ACK").type == mavlink.MAV_MISSION_UNSUPPORTED


# ---------------------------------------------------------------- parameters


def test_the_parameter_list_is_complete_and_stable(pair):
    pair.send("param_request_list", 1, 1)
    values = [pair.expect("PARAM_VALUE") for _ in PARAMETERS]
    assert [v.param_id for v in values] == [spec.name for spec in PARAMETERS]
    assert [v.param_index for v in values] == list(range(len(PARAMETERS)))
    assert {v.param_count for v in values} == {len(PARAMETERS)}
    by_name = {v.param_id: v.param_value for v in values}
    defaults = GuidanceSettings()
    assert by_name["WP_RADIUS"] == defaults.proximity_radius_m
    assert by_name["AIRSPD_CRUISE"] == defaults.airspeed_mps
    assert by_name["NAV_TURN_RATE"] == defaults.turn_rate_limit_dps
    assert by_name["ROLL_LIMIT_DEG"] == defaults.bank_limit_deg
    assert by_name["NAV_MAX_CTE"] == defaults.max_acceptable_cte_m
    assert by_name["WP_LOITER_RAD"] == 60.0
    pair.send("param_request_read", 1, 1, b"", 4)
    assert pair.expect("PARAM_VALUE").param_id == PARAMETERS[4].name
    pair.send("param_request_read", 1, 1, b"WP_RADIUS", -1)
    assert pair.expect("PARAM_VALUE").param_index == 0


@pytest.mark.parametrize("name, value, kept, words", [
    ("WP_RADIUS", 500.0, 20.0, "WP_RADIUS 500 m outside [5, 100] m"),
    ("WP_RADIUS", math.nan, 20.0, "not a finite number"),
    ("NAV_TURN_RATE", 35.0, 20.0, "NAV_TURN_RATE: 35.0 deg/s needs more than"),
    ("NAV_MAX_CTE", 25.0, 2.0, "NAV_MAX_CTE: expected less than WP_RADIUS"),
    ("WP_LOITER_RAD", 40.0, 60.0, "WP_LOITER_RAD 40 m is outside [48.3"),
])
def test_a_value_out_of_range_or_that_does_not_fit_is_refused(pair, name, value, kept, words):
    pair.send("param_set", 1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
    echo = pair.expect("PARAM_VALUE")
    assert echo.param_id == name and echo.param_value == kept
    assert pair.link.parameters.values[name] == kept
    assert words in pair.text_with(f"{name} not set")


def test_a_value_in_range_is_applied_to_the_next_flight_and_echoed(pair):
    pair.send("param_set", 1, 1, b"AIRSPD_CRUISE", 15.5, mavlink.MAV_PARAM_TYPE_REAL32)
    echo = pair.expect("PARAM_VALUE")
    assert (echo.param_id, echo.param_value, echo.param_index) == ("AIRSPD_CRUISE", 15.5, 2)
    assert pair.link.flight_settings().airspeed_mps == 15.5
    pair.send("param_set", 1, 1, b"NO_SUCH_PARAM", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    pair.text_with("no parameter NO_SUCH_PARAM")


# ---------------------------------------------------------------- a flight to command


def flying_pair(**link_args):
    """A pair whose link has a flight in progress: a navigator over the square, one
    guidance step flown at its first waypoint."""
    p = Pair(**link_args)
    assert upload(p, BASE).type == mavlink.MAV_MISSION_ACCEPTED
    mission = p.link.uploaded
    guidance = WaypointGuidance(mission, p.link.flight_settings())
    navigator = Navigator(guidance, HeadingLoop(guidance.settings))
    w = mission.waypoints[0]
    navigator.update(NavState(w.north_m, w.east_m, 100.0, 0.0, 13.5, math.pi / 2, 13.5))
    p.link.start_flight(mission, navigator)
    return p, navigator


@pytest.fixture
def flying():
    p, navigator = flying_pair()
    yield p, navigator
    p.close()


def command(pair, name, *params, kind="command_long"):
    number = getattr(mavlink, f"MAV_CMD_{name}")
    if kind == "command_long":
        pair.send("command_long", 1, 1, number, 0, *(list(params) + [0] * 7)[:7])
    else:  # command_int: frame, p1..p4, x, y, z
        frame, *rest = params
        pair.send("command_int", 1, 1, frame, number, 0, 0, *rest)
    return pair.expect("COMMAND_ACK", where=lambda m: m.command == number).result


def heartbeat(pair):
    pair.link.heartbeat()
    return pair.expect("HEARTBEAT")


def test_modes_are_arduplane_custom_modes_in_the_heartbeat(flying):
    p, navigator = flying
    beat = heartbeat(p)
    assert beat.autopilot == mavlink.MAV_AUTOPILOT_GENERIC
    assert beat.type == mavlink.MAV_TYPE_FIXED_WING
    assert beat.custom_mode == 10 and beat.system_status == mavlink.MAV_STATE_ACTIVE
    assert mavutil.mode_string_v10(beat) == "AUTO"  # what MAVProxy prints
    assert beat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    for name, number, mode in (("RTL", 11, FlightMode.RTL), ("LOITER", 12, FlightMode.LOITER),
                               ("GUIDED", 15, FlightMode.GUIDED), ("AUTO", 10, FlightMode.AUTO)):
        result = command(p, "DO_SET_MODE", mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
        assert result == mavlink.MAV_RESULT_ACCEPTED
        assert navigator.mode is mode
        beat = heartbeat(p)
        assert mavutil.mode_string_v10(beat) == name and beat.custom_mode == number
        assert beat.base_mode == base_mode(mode, True)
    current = p.expect("CURRENT_MODE")
    assert current.custom_mode == CUSTOM_MODES[FlightMode.AUTO]
    assert current.standard_mode == mavlink.MAV_STANDARD_MODE_MISSION
    # a mode the simulation does not fly, and the SET_MODE message
    result = command(p, "DO_SET_MODE", mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0)
    assert result == mavlink.MAV_RESULT_DENIED
    p.text_with("mode MANUAL is not flown")
    p.send("set_mode", 1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 11)
    ack = p.expect("COMMAND_ACK", where=lambda m: m.command == mavlink.MAVLINK_MSG_ID_SET_MODE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED and navigator.mode is FlightMode.RTL


def test_each_command_gets_its_ack(flying):
    p, navigator = flying
    ok, denied = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED
    assert command(p, "NAV_RETURN_TO_LAUNCH") == ok and navigator.mode is FlightMode.RTL
    assert command(p, "MISSION_START", 3) == ok and navigator.mode is FlightMode.AUTO
    assert navigator.target == 2  # item 3 is waypoint 2
    assert command(p, "NAV_LOITER_UNLIM") == ok and navigator.mode is FlightMode.LOITER
    assert command(p, "DO_PAUSE_CONTINUE", 1) == ok and navigator.mode is FlightMode.AUTO
    assert command(p, "DO_PAUSE_CONTINUE", 0) == ok and navigator.mode is FlightMode.LOITER
    assert command(p, "DO_PAUSE_CONTINUE", 7) == denied
    assert command(p, "DO_SET_MISSION_CURRENT", 2) == ok and navigator.target == 1
    assert command(p, "DO_SET_MISSION_CURRENT", 9) == denied
    p.send("mission_set_current", 1, 1, 3)
    p.expect("MISSION_CURRENT", where=lambda m: m.seq == 3)
    assert navigator.target == 2
    # airspeed: a parameter change, echoed
    assert command(p, "DO_CHANGE_SPEED", 0, 15.0, -1) == ok
    assert p.expect("PARAM_VALUE").param_value == 15.0
    assert navigator.settings.airspeed_mps == 15.0
    assert command(p, "DO_CHANGE_SPEED", 0, 40.0, -1) == denied
    assert command(p, "DO_CHANGE_SPEED", 1, 12.0, -1) == denied  # a ground speed
    # reposition in COMMAND_INT: a point 400 m east of home at 150 m AMSL + home
    lat, lon = round(HOME[0] * 1e7), round((HOME[1] + 400.0 * EAST) * 1e7)
    result = command(p, "DO_REPOSITION", mavlink.MAV_FRAME_GLOBAL_INT, -1,
                     mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, -80, 0, lat, lon,
                     HOME[2] + 150.0, kind="command_int")
    assert result == ok and navigator.mode is FlightMode.GUIDED
    north, east, altitude, radius = navigator.loiter_center()
    assert (north, east, altitude, radius) == pytest.approx((0.0, 400.0, 150.0, 80.0), abs=2.0)
    assert not navigator.loiter.clockwise
    far = round((HOME[0] + 0.5) * 1e7)
    assert command(p, "DO_REPOSITION", mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0, 0,
                   far, lon, 100.0, kind="command_int") == denied
    assert command(p, "DO_REPOSITION", mavlink.MAV_FRAME_BODY_FRD, -1, 1, 0, 0, lat, lon,
                   10.0, kind="command_int") == denied
    # ArduPilot's guided point: MISSION_ITEM_INT with current = 2
    p.send("mission_item_int", 1, 1, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
           mavlink.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0, round((HOME[0] + 100 * NORTH) * 1e7),
           round(HOME[1] * 1e7), 120.0, mavlink.MAV_MISSION_TYPE_MISSION)
    assert p.expect("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert navigator.loiter_center()[:3] == pytest.approx((100.0, 0.0, 120.0), abs=1.0)
    # arming: already armed; disarm in flight only forced, which ends the flight
    assert command(p, "COMPONENT_ARM_DISARM", 1) == ok
    assert command(p, "COMPONENT_ARM_DISARM", 0) == denied and not navigator.stop_requested
    assert command(p, "COMPONENT_ARM_DISARM", 0, 21196) == ok and navigator.stop_requested
    # requests
    assert command(p, "REQUEST_MESSAGE", mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == ok
    assert p.expect("AUTOPILOT_VERSION").capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert command(p, "REQUEST_MESSAGE", mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES, 0) == ok
    modes = [p.expect("AVAILABLE_MODES") for _ in CUSTOM_MODES]
    assert [(m.custom_mode, m.mode_name) for m in modes] == [(10, "AUTO"), (11, "RTL"),
                                                           (12, "LOITER"), (15, "GUIDED")]
    assert command(p, "GET_HOME_POSITION") == ok
    assert p.expect("HOME_POSITION").longitude == round(HOME[1] * 1e7)
    assert command(p, "REQUEST_MESSAGE", mavlink.MAVLINK_MSG_ID_RAW_IMU) == denied
    # unknown ones, in either message: UNSUPPORTED, never silence
    assert command(p, "NAV_TAKEOFF") == mavlink.MAV_RESULT_UNSUPPORTED
    assert command(p, "DO_SET_SERVO", 1, 1500) == mavlink.MAV_RESULT_UNSUPPORTED
    assert command(p, "NAV_LAND", mavlink.MAV_FRAME_GLOBAL, 0, 0, 0, 0, 0, 0, 0.0,
                   kind="command_int") == mavlink.MAV_RESULT_UNSUPPORTED


def test_commands_without_a_flight_wait_for_one(pair):
    rejected = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(pair, "NAV_RETURN_TO_LAUNCH") == rejected
    assert command(pair, "DO_SET_MODE", 1, 12) == rejected
    assert command(pair, "GET_HOME_POSITION") == rejected
    assert command(pair, "COMPONENT_ARM_DISARM", 1) == rejected
    assert command(pair, "COMPONENT_ARM_DISARM", 0) == mavlink.MAV_RESULT_ACCEPTED


def test_a_campaign_run_shows_everything_and_changes_nothing():
    p, navigator = flying_pair()
    try:
        p.link.read_only_reason = "campaign run: fixed"
        p.link.accept_uploads = False
        assert command(p, "NAV_RETURN_TO_LAUNCH") == mavlink.MAV_RESULT_DENIED
        assert command(p, "DO_CHANGE_SPEED", 0, 15.0, -1) == mavlink.MAV_RESULT_DENIED
        assert navigator.mode is FlightMode.AUTO
        p.send("param_set", 1, 1, b"WP_RADIUS", 30.0, mavlink.MAV_PARAM_TYPE_REAL32)
        assert p.expect("PARAM_VALUE").param_value == 20.0
        p.send("mission_count", 1, 1, 4, mavlink.MAV_MISSION_TYPE_MISSION)
        assert p.expect("MISSION_ACK").type == mavlink.MAV_MISSION_DENIED
        p.text_with("campaign run: fixed")
        assert command(p, "REQUEST_MESSAGE", mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == \
            mavlink.MAV_RESULT_ACCEPTED
    finally:
        p.close()


def test_sensor_bits_say_nothing_is_failing(flying):
    p, _ = flying
    p.link.idle()  # waiting or flying, the bits are consistent
    status = p.expect("SYS_STATUS")
    present, health = status.onboard_control_sensors_present, status.onboard_control_sensors_health
    assert present & health == present
    # no fence, and nothing to breach: MAVProxy reads a cleared health bit as a breach
    assert not present & mavlink.MAV_SYS_STATUS_GEOFENCE
    assert health & mavlink.MAV_SYS_STATUS_GEOFENCE
    assert present & mavlink.MAV_SYS_STATUS_SENSOR_GPS


def test_a_long_statustext_comes_in_chunks(pair):
    text = "x" * 60 + " the end"
    pair.link.statustext(mavlink.MAV_SEVERITY_INFO, text)
    first = pair.expect("STATUSTEXT")
    second = pair.expect("STATUSTEXT")
    assert first.id == second.id != 0 and (first.chunk_seq, second.chunk_seq) == (0, 1)
    assert first.text + second.text == text


def test_garbage_changes_nothing(pair):
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    address = next(iter(pair.gcs.clients))
    before = dict(pair.link.parameters.values)
    for junk in (b"\xfd\x09\x00\x00garbage\xff\xfe" * 20, b"\xfe\x05" + bytes(range(40)),
                 pair.gcs.mav.param_set_encode(1, 1, b"WP_RADIUS", 50.0, 9).pack(
                     pair.gcs.mav)[:-3]):
        raw.sendto(junk, address)
    raw.close()
    # a message that parses but says nothing sensible
    pair.send("mission_item_int", 1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0.0,
              mavlink.MAV_MISSION_TYPE_MISSION)
    pair.send("command_long", 1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, math.nan, math.inf,
              0, 0, 0, 0, 0)
    ack = pair.expect("COMMAND_ACK")
    assert ack.result != mavlink.MAV_RESULT_ACCEPTED
    pair.send("param_request_read", 1, 1, b"", 0)
    assert pair.expect("PARAM_VALUE").param_id == "WP_RADIUS"
    assert pair.link.parameters.values == before
    assert pair.link.uploaded is None and not pair.link.flying


def test_urls_of_a_campaigns_runs():
    assert url_for_run("udpout:127.0.0.1:14550", 7) == "udpout:127.0.0.1:14550"
    assert url_for_run("tcp:gcs:5760", 3) == "tcp:gcs:5760"
    assert url_for_run("udpin:0.0.0.0:14550", 0) == "udpin:0.0.0.0:14550"
    assert url_for_run("udpin:0.0.0.0:14550", 3) == "udpin:0.0.0.0:14553"
    assert url_for_run("tcpin:0.0.0.0:5760", 1) == "tcpin:0.0.0.0:5761"
    with pytest.raises(ValueError, match="past 65535"):
        url_for_run("udpin:0.0.0.0:65535", 1)
    with pytest.raises(ValueError, match="expected udpin:HOST:PORT"):
        url_for_run("udpin:nowhere", 1)


def test_without_a_home_item_every_item_is_a_waypoint():
    """MAVLink's default (QGroundControl and a generic vehicle): item 0 is the first
    waypoint; home goes under it; downloads and MISSION_CURRENT number from 0."""
    p = Pair(home_item=False)
    try:
        ack = upload(p, BASE[1:])
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED
        mission = p.link.uploaded
        assert len(mission.waypoints) == 3
        assert (mission.home_lat_deg, mission.home_lon_deg) == pytest.approx(BASE[1][3:5])
        assert mission.home_altitude_m == 0.0 and mission.waypoints[0].north_m == 0.0
        p.send("mission_request_list", 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        assert p.expect("MISSION_COUNT").count == 3
        p.send("mission_request_int", 1, 1, 0, mavlink.MAV_MISSION_TYPE_MISSION)
        zero = p.expect("MISSION_ITEM_INT")
        assert zero.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT and zero.z == 100.0
        p.send("mission_count", 1, 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        assert p.expect("MISSION_ACK").type == mavlink.MAV_MISSION_INVALID
    finally:
        p.close()


def test_a_proximity_radius_longer_than_a_leg_is_refused_in_flight():
    p, navigator = flying_pair()
    try:
        p.send("param_set", 1, 1, b"WP_RADIUS", 95.0, mavlink.MAV_PARAM_TYPE_REAL32)
        assert p.expect("PARAM_VALUE").param_value == 95.0  # legs of 300 m: fine
        short = mission_from_local(HOME, [(0.0, 0.0, 100.0), (0.0, 300.0, 100.0),
                                          (40.0, 300.0, 100.0)])
        p.link.mission = short
        p.send("param_set", 1, 1, b"WP_RADIUS", 60.0, mavlink.MAV_PARAM_TYPE_REAL32)
        assert p.expect("PARAM_VALUE").param_value == 95.0
        assert "WP_RADIUS 60 m is longer than the 40.0 m leg from item 2 to item 3" in \
            p.text_with("WP_RADIUS not set")
    finally:
        p.close()
