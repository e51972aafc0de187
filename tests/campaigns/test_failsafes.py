"""The vehicle's failsafes (campaigns.telemetry.failsafes): a lost ground station and a low
or critical battery switch a commandable flight, once each, and say why."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry.failsafes import Failsafes
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.parameters import ParameterTable
from guidance.settings import GuidanceSettings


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
