"""MAVLink telemetry against real ground-station peers: a pymavlink ground station in this
process, the simulated vehicle (``python -m campaigns.fly``, JSBSim and the SMPC) in
another, and headless MAVProxy. Each flight is short and paced fast (the vehicle's wall
clock runs 10 to 20 times simulated time)."""

import math
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

from guidance.mission_files import load_mission, mission_from_local, write_plan  # noqa: E402
from .loopback import NORTH, east_deg_per_m, free_udp_port  # noqa: E402

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

mavlink = mavutil.mavlink
REPO = Path(__file__).resolve().parents[2]
HOME = (45.4953, 9.7965, 300.0)
EAST = east_deg_per_m(HOME[0])


def local(lat_e7, lon_e7):
    """(north, east) of a position in degE7 about HOME, m."""
    return (lat_e7 / 1e7 - HOME[0]) / NORTH, (lon_e7 / 1e7 - HOME[1]) / EAST


@pytest.fixture
def short_mission(tmp_path):
    mission = mission_from_local(HOME, [(0.0, 0.0, 100.0), (250.0, 0.0, 100.0),
                                        (250.0, 250.0, 100.0)], source="short")
    path = tmp_path / "short.plan"
    write_plan(mission, path)
    return path


def start_vehicle(url: str, *args: str, module: str = "campaigns.fly") -> subprocess.Popen:
    """``python -m MODULE --mavlink URL ARGS`` (the vehicle, or its test double)."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen([sys.executable, "-m", module, "--mavlink", url, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=REPO)


class GroundStation:
    """A minimal pymavlink ground station listening on a UDP port."""

    def __init__(self, port: int) -> None:
        self.link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=190)
        self.messages: list = []

    def pump(self, seconds: float, until=None):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            message = self.link.recv_match(blocking=True, timeout=0.05)
            if message is None or message.get_type() == "BAD_DATA":
                continue
            self.messages.append(message)
            if until is not None and until(message):
                return message
        return None

    def wait(self, kind: str, seconds: float = 30.0, where=lambda m: True):
        message = self.pump(seconds, until=lambda m: m.get_type() == kind and where(m))
        assert message is not None, f"no {kind} within {seconds} s"
        return message

    def of(self, kind: str) -> list:
        return [m for m in self.messages if m.get_type() == kind]

    def texts(self) -> list[str]:
        return [m.text for m in self.of("STATUSTEXT")]

    def send(self, name: str, *args) -> None:
        getattr(self.link.mav, f"{name}_send")(*args)

    def command(self, name: str, *params) -> int:
        number = getattr(mavlink, f"MAV_CMD_{name}")
        self.send("command_long", 1, 1, number, 0, *(list(params) + [0] * 7)[:7])
        return self.wait("COMMAND_ACK", 10.0, where=lambda m: m.command == number).result

    def set_param(self, name: str, value: float) -> float:
        self.send("param_set", 1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
        return self.wait("PARAM_VALUE", 10.0, where=lambda m: m.param_id == name).param_value

    def upload(self, items) -> object:
        """Upload ``(frame, command, lat, lon, alt)`` items 0..n; the MISSION_ACK."""
        self.send("mission_count", 1, 1, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
        while True:
            message = self.pump(10.0, until=lambda m: m.get_type() in (
                "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"))
            assert message is not None, "the vehicle stopped asking for items"
            if message.get_type() == "MISSION_ACK":
                return message
            frame, command, lat, lon, alt = items[message.seq]
            self.send("mission_item_int", 1, 1, message.seq, frame, command, 0, 1, 0, 0, 0, 0,
                      round(lat * 1e7), round(lon * 1e7), alt, mavlink.MAV_MISSION_TYPE_MISSION)

    def close(self) -> None:
        self.link.close()


def mission_items(points):
    """Home (item 0, frame GLOBAL, its altitude above mean sea level), then waypoints
    ``(north, east, altitude above home)``."""
    items = [(mavlink.MAV_FRAME_GLOBAL, 16, HOME[0], HOME[1], HOME[2])]
    items += [(mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, HOME[0] + n * NORTH,
               HOME[1] + e * EAST, alt) for n, e, alt in points]
    return items


def finish(process: subprocess.Popen, timeout: float = 120.0,
           gcs: "GroundStation | None" = None) -> tuple[int, str, str]:
    """Wait for the vehicle to exit, listening on the ground station meanwhile."""
    deadline = time.monotonic() + timeout
    while gcs is not None and process.poll() is None and time.monotonic() < deadline:
        gcs.pump(0.2)
    out, err = process.communicate(timeout=max(deadline - time.monotonic(), 1.0))
    if gcs is not None:
        gcs.pump(0.3)
    return process.returncode, out, err


def test_streams_the_messages_at_their_rates(short_mission):
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "20", "--max-sim-time", "30")
    try:
        # ask for the mission while it flies (20 s of flight, 1 s of wall time, still ahead:
        # asked at 29 s the flight could end first on a fast machine): home, then waypoints
        gcs.pump(60.0, until=lambda m: m.get_type() == "ATTITUDE" and m.time_boot_ms >= 10000)
        gcs.send("mission_request_list", 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        count = gcs.wait("MISSION_COUNT", 10.0)
        assert count.count == 4
        items = []
        for seq in range(count.count):
            gcs.send("mission_request_int", 1, 1, seq, mavlink.MAV_MISSION_TYPE_MISSION)
            items.append(gcs.wait("MISSION_ITEM_INT", 10.0, where=lambda m, s=seq: m.seq == s))
        gcs.send("mission_ack", 1, 1, mavlink.MAV_MISSION_ACCEPTED,
                 mavlink.MAV_MISSION_TYPE_MISSION)
        code, out, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err

    beats = gcs.of("HEARTBEAT")
    assert beats and all(b.get_srcSystem() == 1 and b.get_srcComponent() == 1 for b in beats)
    flying = [b for b in beats if b.system_status == mavlink.MAV_STATE_ACTIVE]
    assert flying and flying[-1].type == mavlink.MAV_TYPE_FIXED_WING
    assert flying[-1].autopilot == mavlink.MAV_AUTOPILOT_GENERIC
    assert flying[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert mavutil.mode_string_v10(flying[-1]) == "AUTO"
    assert all(m.get_msgbuf()[0] == 0xFD for m in beats)  # MAVLink 2 frames

    attitude = gcs.of("ATTITUDE")
    span_s = (attitude[-1].time_boot_ms - attitude[0].time_boot_ms) / 1000.0
    assert span_s > 25.0
    for kind, rate_hz, slack in (("ATTITUDE", 10, 0.1), ("GLOBAL_POSITION_INT", 10, 0.1),
                                 ("VFR_HUD", 10, 0.1), ("NAV_CONTROLLER_OUTPUT", 10, 0.1),
                                 ("BATTERY_STATUS", 1, 0.25), ("GPS_RAW_INT", 1, 0.25),
                                 ("SYSTEM_TIME", 1, 0.25)):
        rate = len(gcs.of(kind)) / span_s
        assert rate == pytest.approx(rate_hz, rel=slack), kind
    assert len(beats) / span_s >= 0.9  # also sent while waiting to start

    position = gcs.of("GLOBAL_POSITION_INT")
    for p in position:
        assert abs(p.lat / 1e7 - HOME[0]) < 0.01 and abs(p.lon / 1e7 - HOME[1]) < 0.01
        assert p.relative_alt == pytest.approx(100_000, abs=8_000)  # mm
        assert p.alt == pytest.approx((HOME[2] + 100.0) * 1000, abs=8_000)
    speed = [math.hypot(p.vx, p.vy) for p in position]  # cm/s
    assert min(speed) > 900 and max(speed) < 1800
    gps = gcs.of("GPS_RAW_INT")
    assert all(g.fix_type == mavlink.GPS_FIX_TYPE_3D_FIX and g.satellites_visible > 6
               for g in gps)
    assert abs(gps[-1].lat - position[-1].lat) < 300  # degE7: within 3 m of the position
    assert gps[-1].vel == pytest.approx(math.hypot(position[-1].vx, position[-1].vy), abs=150)
    times = gcs.of("SYSTEM_TIME")
    assert abs(times[-1].time_unix_usec / 1e6 - time.time()) < 120
    hud = gcs.of("VFR_HUD")
    assert all(8.0 < h.airspeed < 19.0 for h in hud)
    assert hud[0].airspeed == pytest.approx(13.5, abs=0.5)  # the trimmed start
    battery = gcs.of("BATTERY_STATUS")
    assert battery[0].battery_remaining >= battery[-1].battery_remaining
    assert battery[-1].current_consumed > battery[0].current_consumed  # mAh, falling charge
    assert 6000 < battery[-1].voltages[0] < 8500  # mV
    assert 100 < battery[-1].current_battery < 1500  # cA
    # about 70 min at cruise power from a full battery (the model's endurance)
    assert 3000 < battery[-1].time_remaining < 6000, battery[-1].time_remaining
    status = gcs.of("SYS_STATUS")[-1]
    present = status.onboard_control_sensors_present
    assert status.onboard_control_sensors_health & present == present
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_GEOFENCE
    home = gcs.of("HOME_POSITION")
    assert home and home[-1].latitude == round(HOME[0] * 1e7)
    assert home[-1].altitude == round(HOME[2] * 1000)
    nav = gcs.of("NAV_CONTROLLER_OUTPUT")
    assert all(abs(n.xtrack_error) < 50 for n in nav)
    assert max(n.wp_dist for n in nav) > 100 and min(n.wp_dist for n in nav) < 60
    assert {m.seq for m in gcs.of("MISSION_CURRENT")} >= {2, 3}
    # the first waypoint is reached at the start (the flight starts on it), then the second
    assert [m.seq for m in gcs.of("MISSION_ITEM_REACHED")][:2] == [1, 2]

    planned = load_mission(short_mission)
    assert items[0].frame == mavlink.MAV_FRAME_GLOBAL and items[0].z == pytest.approx(HOME[2])
    for item, w in zip(items[1:], planned.waypoints, strict=True):
        assert item.command == mavlink.MAV_CMD_NAV_WAYPOINT
        assert item.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        assert item.x == round(w.lat_deg * 1e7) and item.y == round(w.lon_deg * 1e7)
        assert item.z == pytest.approx(w.altitude_m)


#: Home at the origin; the mission starts 300 m north of it and flies two corners.
SQUARE = [(300.0, 0.0, 100.0), (300.0, 400.0, 100.0), (700.0, 400.0, 100.0),
          (700.0, 0.0, 100.0)]


def closest_approach_m(positions, north, east):
    return min(math.hypot(n - north, e - east) for n, e in positions)


def test_a_ground_station_flies_the_vehicle():
    """Upload with home as item 0, parameters changed in flight moving the track, RTL to
    within 100 m of home, the mission resumed, the flight ended by a forced disarm."""
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--speedup", "10", "--missions", "1",
                            "--wait-timeout", "60", "--max-sim-time", "400")
    try:
        beat = gcs.wait("HEARTBEAT", 60.0)
        assert beat.system_status == mavlink.MAV_STATE_STANDBY  # waiting for a mission
        assert not beat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        ack = gcs.upload(mission_items(SQUARE))
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED
        gcs.wait("HEARTBEAT", 10.0, where=lambda m: m.system_status == mavlink.MAV_STATE_ACTIVE)
        # the first corner (item 2) with the default turn rate, 20 deg/s
        gcs.wait("MISSION_ITEM_REACHED", 60.0, where=lambda m: m.seq == 2)
        # the second corner (item 3) at 10 deg/s, twice the turn radius: the turn rate first
        # is refused (60 m circles are too tight for it), the loiter radius first is not
        assert gcs.set_param("NAV_TURN_RATE", 10.0) == 20.0
        assert gcs.set_param("WP_LOITER_RAD", 100.0) == 100.0
        assert gcs.set_param("NAV_TURN_RATE", 10.0) == 10.0
        gcs.wait("MISSION_ITEM_REACHED", 60.0, where=lambda m: m.seq == 3)
        assert gcs.set_param("NAV_TURN_RATE", 20.0) == 20.0
        assert gcs.set_param("WP_LOITER_RAD", 60.0) == 60.0
        # return to launch: home, 800 m away
        assert gcs.command("NAV_RETURN_TO_LAUNCH") == mavlink.MAV_RESULT_ACCEPTED
        beat = gcs.wait("HEARTBEAT", 10.0, where=lambda m: m.custom_mode == 11)
        assert mavutil.mode_string_v10(beat) == "RTL"
        near = gcs.wait("GLOBAL_POSITION_INT", 60.0,
                        where=lambda m: math.hypot(*local(m.lat, m.lon)) < 100.0)
        home_reached_ms = near.time_boot_ms
        gcs.pump(1.5)  # 15 s of circling
        # continue the mission: toward item 4, where it was going
        assert gcs.command("MISSION_START") == mavlink.MAV_RESULT_ACCEPTED
        gcs.wait("MISSION_CURRENT", 10.0, where=lambda m: m.seq == 4 and m.mission_mode == 1)
        beat = gcs.wait("HEARTBEAT", 10.0, where=lambda m: m.custom_mode == 10)
        gcs.pump(0.5)
        assert gcs.command("COMPONENT_ARM_DISARM", 0, 21196) == mavlink.MAV_RESULT_ACCEPTED
        code, out, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err
    assert "mission received: 4 waypoints" in out
    assert "flight ended (ended by the ground station)" in out
    texts = gcs.texts()
    assert any(t.startswith("mission accepted: 4 waypoints") for t in texts)
    assert any("NAV_TURN_RATE not set" in t for t in texts)
    positions = [(m.time_boot_ms, *local(m.lat, m.lon)) for m in gcs.of("GLOBAL_POSITION_INT")]
    track = [(n, e) for _, n, e in positions]
    # the flight started on item 1, 300 m from home
    assert math.hypot(*track[0]) == pytest.approx(300.0, abs=15.0)
    # the corner flown at 10 deg/s is cut twice as wide as the one at 20 deg/s: the
    # parameter moved the track (an arc of radius R passes R (sqrt(2) - 1) from a 90 deg
    # corner: 16 m at 38.7 m, 32 m at 77 m)
    first = closest_approach_m(track, *SQUARE[1][:2])
    second = closest_approach_m(track, *SQUARE[2][:2])
    assert first < 22.0 and second > 26.0, (first, second)
    # home reached, then circled at the loiter radius until the mission resumed
    circling = [math.hypot(n, e) for t, n, e in positions if home_reached_ms + 8000 < t
                < home_reached_ms + 14000]
    assert circling and max(circling) < 100.0 and min(circling) > 20.0
    reached = [m.seq for m in gcs.of("MISSION_ITEM_REACHED")]
    assert reached[:3] == [1, 2, 3]
    ended = gcs.of("HEARTBEAT")[-1]
    assert ended.system_status == mavlink.MAV_STATE_STANDBY


def test_a_failed_flight_does_not_end_the_vehicle():
    """The first flight's plant departs (a test double flies it, tests/campaigns/doubles.py);
    the vehicle says so and flies the next
    mission. (Missions without a home item here: the MAVLink default, --no-home-item.)"""
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--speedup", "20", "--missions", "1",
                            "--wait-timeout", "60", "--max-sim-time", "20",
                            "--no-home-item", module="tests.campaigns.doubles")
    try:
        gcs.wait("HEARTBEAT", 60.0)
        items = mission_items(SQUARE)[1:]
        assert gcs.upload(items).type == mavlink.MAV_MISSION_ACCEPTED
        failed = gcs.wait("STATUSTEXT", 60.0, where=lambda m: "flight failed" in m.text)
        assert failed.severity == mavlink.MAV_SEVERITY_ERROR
        gcs.wait("HEARTBEAT", 10.0, where=lambda m: m.system_status == mavlink.MAV_STATE_STANDBY)
        assert vehicle.poll() is None  # still there, waiting for a mission
        assert gcs.upload(items).type == mavlink.MAV_MISSION_ACCEPTED
        gcs.send("mission_request_list", 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        assert gcs.wait("MISSION_COUNT", 10.0).count == 4  # the waypoints, no home
        code, out, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err
    assert "flight failed" in err and "Traceback" not in err
    assert "flight ended (time limit 20 s): 20.0 s" in out


def test_no_ground_station_listening(short_mission):
    port = free_udp_port()  # nobody there
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "1000", "--max-sim-time", "15")
    code, out, err = finish(vehicle)
    assert code == 0, err
    assert "flight ended (time limit 15 s): 15.0 s" in out


@pytest.mark.parametrize("law", ["l1", "npfg"])
def test_the_vehicle_flies_a_path_following_law(short_mission, law):
    port = free_udp_port()  # nobody there
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "1000", "--max-sim-time", "15", "--guidance", law)
    code, out, err = finish(vehicle)
    assert code == 0, err
    assert "flight ended (time limit 15 s): 15.0 s" in out


@pytest.mark.parametrize("scheme", ["udp", "tcp"])
def test_a_ground_station_that_goes_away_does_not_slow_the_flight(short_mission, scheme,
                                                                    monkeypatch):
    """The vehicle's only waits are its pacer's: with its ground station gone (closed before
    the flight, the peer of every send dead), nothing in a send or a receive sleeps
    (pymavlink's TCP client would sleep 1 s per reconnect attempt in each send). The flight
    runs in this process so that every ``time.sleep`` is seen; no wall-clock figure is
    asserted."""
    from campaigns.sil.loop import mission_for
    from campaigns.telemetry import streams
    from campaigns.telemetry.vehicle import Vehicle, VehicleOptions

    port = free_udp_port()
    if scheme == "udp":
        gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
        url = f"udpout:127.0.0.1:{port}"
    else:  # a ground station serving TCP, the vehicle its client
        gcs = mavutil.mavlink_connection(f"tcpin:127.0.0.1:{port}")
        url = f"tcp:127.0.0.1:{port}"
    vehicle = Vehicle(url, VehicleOptions(speedup=20.0, max_sim_time_s=10.0))
    if scheme == "tcp":
        gcs.listen.settimeout(10.0)
        accepted, _ = gcs.listen.accept()  # the vehicle dialled in: now the peer goes away
        accepted.close()
    gcs.close()
    sleeps = []
    real_sleep = time.sleep

    def recording_sleep(seconds):
        caller = sys._getframe(1).f_code.co_filename
        sleeps.append((caller, seconds))
        real_sleep(seconds)

    monkeypatch.setattr(time, "sleep", recording_sleep)
    try:
        report = vehicle.fly(mission_for(str(short_mission)), "short", str(short_mission))
    finally:
        vehicle.close()
    assert report.ok, report.text
    assert report.text.startswith("flight ended (time limit 10 s): 10.0 s"), report.text
    assert report.samples == 101  # every 10 Hz sample published, none skipped
    others = [(f, s) for f, s in sleeps if Path(f) != Path(streams.__file__)]
    assert not others, others[:5]
    assert any(Path(f) == Path(streams.__file__) for f, _ in sleeps)  # it did pace


@pytest.mark.parametrize("args, words", [
    (["--mavlink", "udpout:127.0.0.1:1", "--speedup", "0"], "--speedup"),
    (["--mavlink", "udpout:127.0.0.1:1", "--scenario", "moon"], "moon"),
    (["--mavlink", "udpout:127.0.0.1:1", "--missions", "-1"], "--missions"),
    (["--scenario", "urban"], "--mavlink"),
])
def test_bad_input_exits_2(args, words):
    out = subprocess.run([sys.executable, "-m", "campaigns.fly", *args], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=60)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr
    assert "Traceback" not in out.stderr


# ---------------------------------------------------------------- MAVProxy


class MAVProxy:
    """Headless MAVProxy (no map, no console) driven through its command line."""

    def __init__(self, port: int, folder: Path) -> None:
        self.process = subprocess.Popen(
            ["mavproxy.py", f"--master=udpout:127.0.0.1:{port}", f"--state-basedir={folder}"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, cwd=folder)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line.rstrip("\n"))

    def command(self, text: str) -> None:
        self.process.stdin.write(text + "\n")
        self.process.stdin.flush()

    def wait_for(self, words: str, seconds: float = 30.0) -> str:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if words in line:
                    return line
            time.sleep(0.05)
        raise AssertionError(f"MAVProxy never printed {words!r}:\n" + "\n".join(self.lines[-40:]))

    def close(self) -> str:
        if self.process.poll() is None:
            try:
                self.process.stdin.close()  # the end of its input ends MAVProxy
                self.process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.process.kill()
        self._reader.join(timeout=5)
        return "\n".join(self.lines)


def wpl_file(path: Path) -> Path:
    """A ``QGC WPL 110`` file as ArduPilot and MAVProxy write it: line 0 home at altitude 0
    (absolute frame), then four waypoints at 100 m relative."""
    lines = ["QGC WPL 110",
             f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t0.000000\t1"]
    for seq, (north, east, alt) in enumerate(SQUARE, start=1):
        lines.append(f"{seq}\t0\t3\t16\t0\t0\t0\t0\t{HOME[0] + north * NORTH:.8f}\t"
                     f"{HOME[1] + east * EAST:.8f}\t{alt:.6f}\t1")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.skipif(shutil.which("mavproxy.py") is None,
                    reason="MAVProxy is not installed (pip install MAVProxy)")
def test_mavproxy_loads_a_wpl_file_changes_a_parameter_and_flies_rtl(tmp_path):
    wpl = wpl_file(tmp_path / "square.txt")
    port = free_udp_port()
    # the vehicle listens and MAVProxy connects to it
    vehicle = start_vehicle(f"udpin:127.0.0.1:{port}", "--speedup", "8", "--missions", "1",
                            "--wait-timeout", "60", "--max-sim-time", "90")
    mavproxy = MAVProxy(port, tmp_path)
    try:
        mavproxy.wait_for("Detected vehicle 1:1", 60.0)
        mavproxy.wait_for("Received 11 parameters")
        mavproxy.command(f"wp load {wpl}")
        mavproxy.wait_for("Got MISSION_ACK: TYPE_MISSION: ACCEPTED")
        mavproxy.wait_for("ARMED")
        mavproxy.command("param set AIRSPD_CRUISE 15.5")
        for _ in range(20):  # "param show" prints what MAVProxy has heard back so far
            mavproxy.command("param show AIRSPD_CRUISE")
            try:
                mavproxy.wait_for("AIRSPD_CRUISE    15.5", 0.5)
                break
            except AssertionError:
                continue
        mavproxy.command("wp list")
        mavproxy.wait_for("Saved 5 waypoints")
        mavproxy.wait_for("waypoint 3", 30.0)  # past the first corner
        mavproxy.command("mode RTL")
        mavproxy.wait_for("Mode RTL")
        code, out, err = finish(vehicle, timeout=60.0)
    finally:
        vehicle.kill()
        text = mavproxy.close()
    (tmp_path / "mavproxy.txt").write_text(text)  # what a pilot would have read
    assert code == 0, err
    assert "Mode AUTO" in text
    assert "fence breach" not in text and "Failed to set" not in text, text
    assert f"Loaded 5 waypoints from {wpl}" in text
    # the list MAVProxy read back: home, then the four waypoints at 100 m above it
    assert f"16 0 {HOME[0]:.10f} {HOME[1]:.10f} 0.000000" in text
    assert text.count(" 100.000000 p1=") == 4
    assert "flight ended (time limit 90 s)" in out
    # the telemetry log MAVProxy wrote: the airspeed changed, RTL went home
    log = mavutil.mavlink_connection(str(tmp_path / "mav.tlog"))
    airspeed, distance, mode = [], [], None
    while (message := log.recv_match(type=["VFR_HUD", "GLOBAL_POSITION_INT", "HEARTBEAT"])):
        if message.get_type() == "HEARTBEAT":
            if message.get_srcSystem() == 1:
                mode = message.custom_mode
        elif message.get_type() == "VFR_HUD":
            airspeed.append(message.airspeed)
        elif mode == 11:
            distance.append(math.hypot(*local(message.lat, message.lon)))
    assert max(airspeed) > 15.0 and min(airspeed) < 14.0  # 13.5 at the start, then 15.5
    assert distance and min(distance) < 100.0, distance[-5:]


def test_the_vehicle_flies_a_campaign_toml_s_tables(tmp_path, short_mission):
    """``campaigns.fly --config FILE``: the ground station sees the file's guidance (its
    turn-rate limit as NAV_TURN_RATE) and the flight takes the file's tables; a bad file is
    one line and exit 2."""
    from campaigns.settings import CampaignSettings, load_campaign
    from campaigns.telemetry.vehicle import Vehicle, VehicleOptions
    from guidance.settings import GuidanceSettings

    toml = tmp_path / "campaign.toml"
    toml.write_text(CampaignSettings(scenario="short", mission_path=str(short_mission),
                                     guidance_settings=GuidanceSettings(turn_rate_limit_dps=12.0,
                                                                        heading_kp=2.5)
                                     ).to_toml())
    tables = load_campaign(toml)
    vehicle = Vehicle(f"udpout:127.0.0.1:{free_udp_port()}", VehicleOptions(tables=tables))
    try:
        assert vehicle.link.parameters.values["NAV_TURN_RATE"] == 12.0
        flight = vehicle._settings("uploaded", str(short_mission))
        assert flight.guidance_settings.heading_kp == 2.5
        assert flight.smpc == tables.smpc and flight.runs == 1 and flight.uncertainty == 0.0
    finally:
        vehicle.close()
    bad = tmp_path / "bad.toml"
    bad.write_text(toml.read_text().replace("heading_kp = 2.5", "heading_kp = -1.0"))
    out = subprocess.run([sys.executable, "-m", "campaigns.fly", "--mavlink",
                          "udpout:127.0.0.1:1", "--config", str(bad)], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=60)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and "heading_kp" in out.stderr
