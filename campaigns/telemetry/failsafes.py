"""The vehicle's failsafes: a lost ground station and a low or critical battery.

Checked at every telemetry sample (10 Hz) of a commandable flight (``campaigns.fly``); a
campaign's runs (``campaigns.run --mavlink``) are not commandable and never switch, so
their flights do not depend on who watches them.

* **Ground station lost** (ArduPlane's ``FS_GCS_TIMEOUT``, PX4's ``COM_DL_LOSS_T``): once a
  ground station's heartbeat has been seen (a HEARTBEAT of type ``MAV_TYPE_GCS``), no
  heartbeat for ``FS_GCS_TIMEOUT`` seconds of wall-clock time, the ground station's clock,
  switches to ``FS_GCS_ACTION``: 1 RTL (the default), 2 LOITER, 0 continue. A STATUSTEXT
  says why. When heartbeats come back the mode stays until the pilot changes it, as
  ArduPilot does.
* **Battery** (ArduPilot's ``BATT_FS_LOW_ACT``, PX4's ``COM_LOW_BAT_ACT``): the charge the
  battery model computes every step at or below ``BATT_LOW_PCT`` switches to RTL, at or
  below ``BATT_CRT_PCT`` to a loiter at home (landing is not modelled: RTL here ends on
  the circle at home), each once, with a STATUSTEXT.

A parameter at 0 turns its failsafe off.
"""

from __future__ import annotations

import time

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry.mavlink import mavlink

__all__ = ["Failsafes", "GCS_ACTIONS", "battery_stage"]

#: ``FS_GCS_ACTION``'s values.
GCS_ACTIONS = {0: None, 1: FlightMode.RTL, 2: FlightMode.LOITER}


def battery_stage(battery_pct: float, values: dict) -> int:
    """0 (charge above both), 1 (at or below ``BATT_LOW_PCT``), 2 (at or below
    ``BATT_CRT_PCT``); a threshold at 0 is off. The failsafe and ``BATTERY_STATUS``'s
    charge state read the same stage."""
    critical, low = values["BATT_CRT_PCT"], values["BATT_LOW_PCT"]
    if 0 < critical and battery_pct <= critical:
        return 2
    return 1 if 0 < low and battery_pct <= low else 0


class Failsafes:
    """The failsafes of one vehicle link (module docstring).

    Parameters
    ----------
    link : campaigns.telemetry.VehicleLink
        Its parameters, navigator and STATUSTEXT.
    clock : callable, optional
        Wall-clock seconds (``time.monotonic``).
    """

    def __init__(self, link, clock=time.monotonic) -> None:
        self.link = link
        self.clock = clock
        self.last_heartbeat_s: float | None = None
        self.link_lost = False
        self.battery_stage = 0          # 0 none, 1 low, 2 critical
        #: what each failsafe did, in order: (kind, text)
        self.events: list[tuple[str, str]] = []

    def heard(self, message) -> None:
        """A message arrived: note a ground station's heartbeat."""
        if message.get_type() == "HEARTBEAT" and message.type == mavlink.MAV_TYPE_GCS:
            self.last_heartbeat_s = self.clock()
            self.link_lost = False

    def check(self, battery_pct: float) -> None:
        """Act on a lost link and the battery's charge (module docstring)."""
        navigator = self.link.navigator
        if navigator is None:
            return
        values = self.link.parameters.values
        timeout = values["FS_GCS_TIMEOUT"]
        if (timeout > 0 and self.last_heartbeat_s is not None and not self.link_lost
                and self.clock() - self.last_heartbeat_s > timeout):
            self.link_lost = True
            mode = GCS_ACTIONS[int(values["FS_GCS_ACTION"])]
            self._act("gcs", mode, f"failsafe: no ground station heartbeat for {timeout:g} s: "
                      f"{mode.name if mode is not None else 'mission continues'}",
                      mavlink.MAV_SEVERITY_CRITICAL)
        stage = battery_stage(battery_pct, values)
        if stage > self.battery_stage:
            self.battery_stage = stage
            if stage == 2:
                self._act("battery", FlightMode.RTL, f"failsafe: battery critical "
                          f"{battery_pct:.0f} %: loiter at home", mavlink.MAV_SEVERITY_CRITICAL)
            else:
                self._act("battery", FlightMode.RTL, f"failsafe: battery low "
                          f"{battery_pct:.0f} %: RTL", mavlink.MAV_SEVERITY_WARNING)

    def _act(self, kind: str, mode: FlightMode | None, text: str, severity: int) -> None:
        navigator = self.link.navigator
        try:
            if mode is FlightMode.RTL and navigator.mode is not FlightMode.RTL:
                navigator.return_home()
            elif mode is FlightMode.LOITER and navigator.mode is not FlightMode.LOITER:
                navigator.loiter_here()
        except ValueError as error:         # no flight to switch yet
            text = f"{text} refused: {error}"
        self.events.append((kind, text))
        self.link.statustext(severity, text)
