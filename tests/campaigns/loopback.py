"""What the telemetry tests share: a free loopback UDP port and the degrees per metre near
their homes (45.5 deg north)."""

import math
import socket

#: Degrees of latitude per metre, near enough at 45 deg.
NORTH = 1.0 / 111_132.0


def east_deg_per_m(lat_deg: float) -> float:
    """Degrees of longitude per metre at ``lat_deg`` (with :data:`NORTH`)."""
    return NORTH / math.cos(math.radians(lat_deg))


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
