"""MAVLink telemetry against a real ground-station peer: a pymavlink GCS in this process,
the simulated vehicle (`python -m campaigns.fly`) in another."""

import math
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

from guidance.mission_files import load_mission, mission_from_local, write_plan  # noqa: E402

mavlink = mavutil.mavlink
REPO = Path(__file__).resolve().parents[2]
HOME = (45.4953, 9.7965, 300.0)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def short_mission(tmp_path):
    mission = mission_from_local(HOME, [(0.0, 0.0, 100.0), (250.0, 0.0, 100.0),
                                        (250.0, 250.0, 100.0)], source="short")
    path = tmp_path / "short.plan"
    write_plan(mission, path)
    return path


def start_vehicle(url: str, *args: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen([sys.executable, "-m", "campaigns.fly", "--mavlink", url,
                             *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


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

    def of(self, kind: str) -> list:
        return [m for m in self.messages if m.get_type() == kind]

    def send(self, name: str, *args) -> None:
        getattr(self.link.mav, f"{name}_send")(*args)

    def close(self) -> None:
        self.link.close()


def finish(process: subprocess.Popen, timeout: float = 120.0,
           gcs: "GroundStation | None" = None) -> tuple[int, str, str]:
    """Wait for the vehicle to exit, listening on the ground station meanwhile."""
    deadline = time.monotonic() + timeout
    while gcs is not None and process.poll() is None and time.monotonic() < deadline:
        gcs.pump(0.2)
    out, err = process.communicate(timeout=max(deadline - time.monotonic(), 1.0))
    if gcs is not None:
        gcs.pump(0.5)
    return process.returncode, out, err


def test_streams_the_messages_at_their_rates(short_mission):
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "20", "--max-sim-time", "30")
    try:
        gcs.pump(60.0, until=lambda m: m.get_type() == "ATTITUDE" and m.time_boot_ms >= 29000)
        # ask for the mission while it flies
        gcs.send("mission_request_list", 1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        count = gcs.pump(10.0, until=lambda m: m.get_type() == "MISSION_COUNT")
        assert count is not None and count.count == 3
        items = []
        for seq in range(count.count):
            gcs.send("mission_request_int", 1, 1, seq, mavlink.MAV_MISSION_TYPE_MISSION)
            item = gcs.pump(10.0, until=lambda m, s=seq: m.get_type() == "MISSION_ITEM_INT"
                            and m.seq == s)
            assert item is not None
            items.append(item)
        gcs.send("mission_ack", 1, 1, mavlink.MAV_MISSION_ACCEPTED,
                 mavlink.MAV_MISSION_TYPE_MISSION)
        code, out, err = finish(vehicle)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err

    beats = gcs.of("HEARTBEAT")
    assert beats and all(b.get_srcSystem() == 1 and b.get_srcComponent() == 1 for b in beats)
    assert beats[-1].type == mavlink.MAV_TYPE_FIXED_WING
    assert beats[-1].autopilot == mavlink.MAV_AUTOPILOT_GENERIC
    assert beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert beats[-1].base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    assert all(m.get_msgbuf()[0] == 0xFD for m in beats)  # MAVLink 2 frames

    attitude = gcs.of("ATTITUDE")
    span_s = (attitude[-1].time_boot_ms - attitude[0].time_boot_ms) / 1000.0
    assert span_s > 25.0
    for kind, rate_hz, slack in (("ATTITUDE", 10, 0.1), ("GLOBAL_POSITION_INT", 10, 0.1),
                                 ("VFR_HUD", 10, 0.1), ("NAV_CONTROLLER_OUTPUT", 10, 0.1),
                                 ("SYS_STATUS", 1, 0.25), ("BATTERY_STATUS", 1, 0.25)):
        rate = len(gcs.of(kind)) / span_s
        assert rate == pytest.approx(rate_hz, rel=slack), kind
    # heartbeats are also sent while waiting to start; at least 1 Hz over the flight
    assert len(beats) / span_s >= 0.9

    position = gcs.of("GLOBAL_POSITION_INT")
    for p in position:
        assert abs(p.lat / 1e7 - HOME[0]) < 0.01 and abs(p.lon / 1e7 - HOME[1]) < 0.01
        assert p.relative_alt == pytest.approx(100_000, abs=8_000)  # mm
        assert p.alt == pytest.approx((HOME[2] + 100.0) * 1000, abs=8_000)
    speed = [math.hypot(p.vx, p.vy) for p in position]  # cm/s
    assert min(speed) > 900 and max(speed) < 1800
    hud = gcs.of("VFR_HUD")
    assert all(8.0 < h.airspeed < 19.0 for h in hud)  # m/s, plausible (control is tested elsewhere)
    assert hud[0].airspeed == pytest.approx(13.5, abs=0.5)  # the trimmed start
    battery = gcs.of("BATTERY_STATUS")
    assert battery[0].battery_remaining >= battery[-1].battery_remaining
    assert battery[-1].current_consumed > battery[0].current_consumed  # mAh, falling charge
    assert 6000 < battery[-1].voltages[0] < 8500  # mV
    assert 100 < battery[-1].current_battery < 1500  # cA
    nav = gcs.of("NAV_CONTROLLER_OUTPUT")
    assert all(abs(n.xtrack_error) < 50 for n in nav)
    assert max(n.wp_dist for n in nav) > 100 and min(n.wp_dist for n in nav) < 60
    assert {m.seq for m in gcs.of("MISSION_CURRENT")} >= {1, 2}

    # the downloaded mission is the file's
    planned = load_mission(short_mission)
    for item, w in zip(items, planned.waypoints):
        assert item.command == mavlink.MAV_CMD_NAV_WAYPOINT
        assert item.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        assert item.x == round(w.lat_deg * 1e7) and item.y == round(w.lon_deg * 1e7)
        assert item.z == pytest.approx(w.altitude_m)


def test_parameters_version_and_unsupported_commands(short_mission):
    port = free_udp_port()
    gcs = GroundStation(port)
    # 40 s of flight at 2x: 20 s of wall time to talk to it
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "2")
    try:
        assert gcs.pump(60.0, until=lambda m: m.get_type() == "ATTITUDE") is not None
        gcs.send("param_request_list", 1, 1)
        gcs.pump(3.0)
        values = {p.param_id: p for p in gcs.of("PARAM_VALUE")}
        assert set(values) == {"WP_RADIUS", "AIRSPD_CRUISE", "NAV_MAX_CTE"}
        assert values["WP_RADIUS"].param_value == pytest.approx(20.0)
        assert values["AIRSPD_CRUISE"].param_value == pytest.approx(13.5)
        assert all(p.param_count == 3 for p in values.values())
        gcs.messages.clear()
        gcs.send("param_request_read", 1, 1, b"WP_RADIUS", -1)
        reply = gcs.pump(3.0, until=lambda m: m.get_type() == "PARAM_VALUE")
        assert reply is not None and reply.param_id == "WP_RADIUS"
        gcs.send("param_set", 1, 1, b"WP_RADIUS", 60.0, mavlink.MAV_PARAM_TYPE_REAL32)
        reply = gcs.pump(3.0, until=lambda m: m.get_type() == "PARAM_VALUE")
        assert reply.param_value == pytest.approx(20.0)  # in flight: the value in use stays
        gcs.send("command_long", 1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                 mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        version = gcs.pump(3.0, until=lambda m: m.get_type() == "AUTOPILOT_VERSION")
        assert version is not None
        assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        gcs.send("command_long", 1, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0)
        ack = gcs.pump(3.0, until=lambda m: m.get_type() == "COMMAND_ACK"
                       and m.command == mavlink.MAV_CMD_NAV_TAKEOFF)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_UNSUPPORTED
        # garbage and a truncated frame on the link: the vehicle keeps flying and answering
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        address = next(iter(gcs.link.clients))  # the vehicle's socket, as the GCS saw it
        raw.sendto(b"\xfd\x09\x00\x00garbage\xff\xfe" * 20, address)
        raw.sendto(gcs.link.mav.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs.link.mav)[:7], address)
        raw.close()
        gcs.messages.clear()
        # the stream parser resynchronises on the next frames; a ground station retries
        for _ in range(5):
            gcs.send("param_request_read", 1, 1, b"", 1)
            reply = gcs.pump(0.5, until=lambda m: m.get_type() == "PARAM_VALUE")
            if reply is not None:
                break
        assert reply is not None and reply.param_id == "AIRSPD_CRUISE"
        assert gcs.of("ATTITUDE"), "the vehicle stopped streaming after the garbage"
        code, out, err = finish(vehicle)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err


def upload(gcs: GroundStation, points: list[tuple[float, float, float]]) -> object:
    gcs.send("mission_count", 1, 1, len(points), mavlink.MAV_MISSION_TYPE_MISSION)
    while True:
        message = gcs.pump(10.0, until=lambda m: m.get_type() in (
            "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"))
        assert message is not None, "the vehicle stopped asking for items"
        if message.get_type() == "MISSION_ACK":
            return message
        lat, lon, alt = points[message.seq]
        gcs.send("mission_item_int", 1, 1, message.seq,
                 mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
                 0, 1, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), alt,
                 mavlink.MAV_MISSION_TYPE_MISSION)


def test_upload_a_mission_and_see_it_flown():
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--speedup", "20", "--wait-timeout", "60")
    try:
        beat = gcs.pump(30.0, until=lambda m: m.get_type() == "HEARTBEAT")
        assert beat is not None
        assert beat.system_status == mavlink.MAV_STATE_STANDBY  # waiting for a mission
        # a malformed one first: two identical waypoints
        bad = upload(gcs, [(HOME[0], HOME[1], 100.0), (HOME[0], HOME[1], 100.0)])
        assert bad.type == mavlink.MAV_MISSION_INVALID
        north = 300.0 / 111_132.0  # deg of latitude
        points = [(HOME[0], HOME[1], 100.0), (HOME[0] + north, HOME[1], 100.0),
                  (HOME[0] + north, HOME[1] + north / math.cos(math.radians(HOME[0])), 100.0)]
        ack = upload(gcs, points)
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED
        gcs.messages.clear()
        code, out, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err
    assert "mission received: 3 waypoints" in out
    position = gcs.of("GLOBAL_POSITION_INT")
    assert position, "no telemetry after the upload"
    north_most = max(p.lat for p in position) / 1e7
    east_most = max(p.lon for p in position) / 1e7
    assert north_most == pytest.approx(points[1][0], abs=40 / 111_132.0)
    assert east_most == pytest.approx(points[2][1], abs=60 / 78_000.0)
    assert {m.seq for m in gcs.of("MISSION_CURRENT")} >= {1, 2}
    assert "waypoints reached 3/3" in out


def test_no_ground_station_listening(short_mission):
    port = free_udp_port()  # nobody there
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "1000", "--max-sim-time", "15")
    code, out, err = finish(vehicle)
    assert code == 0, err
    assert "flown 15.0 s" in out


@pytest.mark.parametrize("args, words", [
    (["--mavlink", "udpout:127.0.0.1:1", "--speedup", "0"], "--speedup"),
    (["--mavlink", "udpout:127.0.0.1:1", "--scenario", "moon"], "moon"),
    (["--scenario", "urban"], "--mavlink"),
])
def test_bad_input_exits_2(args, words):
    out = subprocess.run([sys.executable, "-m", "campaigns.fly", *args], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=60)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr
    assert "Traceback" not in out.stderr


@pytest.mark.skipif(shutil.which("mavproxy.py") is None,
                    reason="MAVProxy is not installed (pip install MAVProxy)")
def test_mavproxy_sees_the_vehicle_and_lists_its_waypoints(short_mission, tmp_path):
    # the vehicle listens (udpin) and MAVProxy connects to it: MAVProxy runs --cmd before
    # it has heard anything, so its "wp list" reaches the vehicle only on a link it opens
    port = free_udp_port()
    vehicle = start_vehicle(f"udpin:127.0.0.1:{port}", "--scenario", str(short_mission),
                            "--speedup", "2", "--max-sim-time", "16")
    time.sleep(2.0)
    mavproxy = subprocess.Popen(
        ["mavproxy.py", f"--master=udpout:127.0.0.1:{port}", "--non-interactive",
         "--cmd=wp list", f"--state-basedir={tmp_path}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path)
    try:
        code, _, err = finish(vehicle)
    finally:
        vehicle.kill()
        mavproxy.terminate()
        text, _ = mavproxy.communicate(timeout=20)
    assert code == 0, err
    assert "Detected vehicle 1:1" in text
    assert "Requesting 3 waypoints" in text and "Saved 3 waypoints" in text, text[-2000:]
    planned = load_mission(short_mission)
    for w in planned.waypoints:  # MAVProxy prints each item: command frame lat lon alt ...
        lat, lon = round(w.lat_deg * 1e7) / 1e7, round(w.lon_deg * 1e7) / 1e7
        assert f"16 6 {lat:.10f} {lon:.10f} {w.altitude_m:.6f}" in text
