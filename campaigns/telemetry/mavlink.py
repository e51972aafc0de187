"""pymavlink, imported speaking MAVLink 2 (it speaks MAVLink 1 unless ``MAVLINK20`` is set
before its first import): every telemetry module takes ``mavutil`` and ``mavlink`` from here."""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink

__all__ = ["mavlink", "mavutil"]
