"""The vehicle's failsafes (campaigns.telemetry.failsafes): a lost ground station and a low
or critical battery switch a commandable flight, once each, and say why."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry.failsafes import Failsafes
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.parameters import ParameterTable
from guidance.settings import GuidanceSettings
from .loopback import free_udp_port


class _Navigator:
    def __init__(self):
        self.mode = FlightMode.AUTO

    def return_home(self):
        self.mode = FlightMode.RTL

    def loiter_here(self):
        self.mode = FlightMode.LOITER


class _Link:
    def __init__(self, **values):
        self.parameters = ParameterTable.from_settings(GuidanceSettings(), 60.0)
        self.parameters.values.update(values)
        self.navigator = _Navigator()
        self.texts = []

    def statustext(self, severity, text):
        self.texts.append((severity, text))


class _Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _heartbeat(kind=mavlink.MAV_TYPE_GCS):
    return SimpleNamespace(get_type=lambda: "HEARTBEAT", type=kind)


@pytest.mark.parametrize("action,mode", [(1.0, FlightMode.RTL), (2.0, FlightMode.LOITER),
                                         (0.0, FlightMode.AUTO)])
def test_a_lost_ground_station_switches_once_and_the_mode_stays(action, mode):
    link, clock = _Link(FS_GCS_ACTION=action), _Clock()
    failsafes = Failsafes(link, clock)
    clock.now = 100.0
    failsafes.check(80.0)                           # no ground station seen yet: nothing
    assert link.navigator.mode is FlightMode.AUTO and not link.texts
    failsafes.heard(_heartbeat())
    clock.now = 104.9
    failsafes.check(80.0)
    assert link.navigator.mode is FlightMode.AUTO
    clock.now = 105.1
    failsafes.check(80.0)
    failsafes.check(80.0)
    assert link.navigator.mode is mode and len(link.texts) == 1
    assert "no ground station heartbeat for 5 s" in link.texts[0][1]
    failsafes.heard(_heartbeat())                   # back: the mode stays
    clock.now = 106.0
    failsafes.check(80.0)
    assert link.navigator.mode is mode and len(link.texts) == 1


def test_only_a_ground_stations_heartbeat_counts_and_0_is_off():
    link, clock = _Link(), _Clock()
    failsafes = Failsafes(link, clock)
    failsafes.heard(_heartbeat(mavlink.MAV_TYPE_FIXED_WING))    # another vehicle
    clock.now = 60.0
    failsafes.check(80.0)
    assert link.navigator.mode is FlightMode.AUTO
    off = _Link(FS_GCS_TIMEOUT=0.0)
    failsafes = Failsafes(off, clock)
    failsafes.heard(_heartbeat())
    clock.now = 600.0
    failsafes.check(80.0)
    assert off.navigator.mode is FlightMode.AUTO and not off.texts


def test_the_battery_sends_it_home_at_low_and_says_critical_once():
    link = _Link()
    failsafes = Failsafes(link, _Clock())
    for pct in (50.0, 20.5):
        failsafes.check(pct)
    assert link.navigator.mode is FlightMode.AUTO and not link.texts
    failsafes.check(20.0)
    assert link.navigator.mode is FlightMode.RTL
    assert link.texts[-1] == (mavlink.MAV_SEVERITY_WARNING, "failsafe: battery low 20 %: RTL")
    for pct in (15.0, 10.0, 9.0):
        failsafes.check(pct)
    assert [t for _, t in link.texts] == ["failsafe: battery low 20 %: RTL",
                                          "failsafe: battery critical 10 %: loiter at home"]
    assert [kind for kind, _ in failsafes.events] == ["battery", "battery"]


def test_the_failsafe_parameters_are_checked():
    table = ParameterTable.from_settings(GuidanceSettings(), 60.0)
    assert table.check_range("FS_GCS_ACTION", 1.5).endswith("expected a whole number")
    assert "outside" in table.check_range("BATT_LOW_PCT", 120.0)
    assert table.check_range("FS_GCS_TIMEOUT", 0.0) == ""
    assert "FS_GCS_TIMEOUT" in table.names and len(table) == 11


# ------------------------------------------------------- with the vehicle (campaigns.fly)

def _beating(gcs, seconds: float) -> None:
    """Listen for ``seconds``, sending a ground station's heartbeat every second."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        gcs.send("heartbeat", mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        gcs.pump(min(1.0, max(end - time.monotonic(), 0.01)))


@pytest.mark.integration
@pytest.mark.slow
def test_a_ground_station_that_stops_its_heartbeats_sees_rtl_after_the_timeout():
    from .test_telemetry import GroundStation, finish, start_vehicle

    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", "paddy", "--speedup",
                            "10", "--sensing", "ideal", "--max-sim-time", "300")
    try:
        gcs.wait("HEARTBEAT", 60.0, where=lambda m: m.custom_mode == 10)     # AUTO
        _beating(gcs, 3.0)
        silent = time.monotonic()
        text = gcs.wait("STATUSTEXT", 15.0, where=lambda m: "no ground station" in m.text)
        waited = time.monotonic() - silent
        assert text.text == "failsafe: no ground station heartbeat for 5 s: RTL"
        assert 4.0 < waited < 8.0, waited
        gcs.wait("HEARTBEAT", 5.0, where=lambda m: m.custom_mode == 11)      # RTL
        _beating(gcs, 2.0)                                                   # back: RTL stays
        beats = [m.custom_mode for m in gcs.of("HEARTBEAT")[-3:]]
        assert beats == [11, 11, 11], beats
        assert gcs.command("COMPONENT_ARM_DISARM", 0, 21196) == mavlink.MAV_RESULT_ACCEPTED
        code, _, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err


@pytest.mark.integration
@pytest.mark.slow
def test_a_small_battery_sends_the_aircraft_home_at_20_percent_and_it_circles_there(tmp_path):
    """Urban with a 1,500 mAh battery: RTL at 20 %, the loiter at home at 10 %, with charge
    left when the flight ends."""
    import dataclasses
    import math

    from aircraft.battery import BatteryParameters
    from campaigns.scenarios import resolve_scenario
    from campaigns.settings import CampaignPlantSettings, CampaignSettings

    from .test_telemetry import GroundStation, finish, start_vehicle

    plant = CampaignPlantSettings(battery=dataclasses.replace(BatteryParameters(),
                                                              capacity_mah=1500.0))
    config = tmp_path / "small_battery.toml"
    config.write_text(CampaignSettings(scenario="urban", mission_path=str(
        resolve_scenario("urban").path), plant=plant).to_toml())
    port = free_udp_port()
    gcs = GroundStation(port)
    vehicle = start_vehicle(f"udpout:127.0.0.1:{port}", "--scenario", "urban", "--speedup",
                            "100", "--sensing", "ideal", "--max-sim-time", "1200",
                            "--config", str(config))
    try:
        low = gcs.wait("STATUSTEXT", 120.0, where=lambda m: "battery low" in m.text)
        gcs.wait("HEARTBEAT", 5.0, where=lambda m: m.custom_mode == 11)
        critical = gcs.wait("STATUSTEXT", 120.0, where=lambda m: "battery critical" in m.text)
        gcs.command("REQUEST_MESSAGE", mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        home = gcs.wait("HOME_POSITION", 10.0)
        code, _, err = finish(vehicle, gcs=gcs)
    finally:
        vehicle.kill()
        gcs.close()
    assert code == 0, err
    assert low.text == "failsafe: battery low 20 %: RTL"
    assert critical.text == "failsafe: battery critical 10 %: loiter at home"
    last = gcs.of("GLOBAL_POSITION_INT")[-1]
    battery = gcs.of("BATTERY_STATUS")[-1]
    assert 0 < battery.battery_remaining <= 10
    assert battery.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL   # BATT_CRT_PCT
    north = (last.lat - home.latitude) / 1e7 * 111_132.0
    east = (last.lon - home.longitude) / 1e7 * 111_132.0 * math.cos(math.radians(
        home.latitude / 1e7))
    assert math.hypot(north, east) < 300.0          # on the circle at home
