"""The vehicle's transport (campaigns.telemetry.transport): on UDP each datagram is parsed on
its own, so garbage that starts like a MAVLink 2 header never swallows the next datagram."""

from __future__ import annotations

import socket
import time

from campaigns.telemetry.mavlink import mavlink, mavutil
from campaigns.telemetry.transport import Transport
from .loopback import free_udp_port


def _types_within(transport: Transport, seconds: float) -> list[str]:
    seen, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        message = transport.receive()
        if message is None:
            time.sleep(0.01)
        else:
            seen.append(message.get_type())
    return seen


def test_a_truncated_frame_does_not_swallow_the_next_datagram():
    port = free_udp_port()
    vehicle = Transport(f"udpin:127.0.0.1:{port}", 1)
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        # a MAVLink 2 magic byte and a 200-byte payload length, then nothing: a stream
        # parser waits for 212 bytes, the next datagrams' included
        for _ in range(3):
            raw.sendto(bytes([0xFD, 200, 0, 0, 7, 255, 190, 0, 0, 0]), ("127.0.0.1", port))
            gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        seen = _types_within(vehicle, 0.5)
        assert seen.count("HEARTBEAT") == 3, seen
        # and the link goes on
        gcs.mav.param_request_list_send(1, 1)
        assert "PARAM_REQUEST_LIST" in _types_within(vehicle, 0.5)
    finally:
        raw.close()
        gcs.close()
        vehicle.close()


def test_after_2000_random_datagrams_the_next_request_is_read_at_once():
    """Seeded garbage, a third of it starting with the MAVLink 2 magic byte, then one
    PARAM_REQUEST_READ: it is among the messages of the poll that reads its datagram."""
    import numpy as np

    rng = np.random.default_rng(29)
    port = free_udp_port()
    vehicle = Transport(f"udpin:127.0.0.1:{port}", 1)
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        for k in range(2000):
            data = bytearray(rng.integers(0, 256, int(rng.integers(1, 280)), dtype=np.uint8))
            if k % 3 == 0:
                data[0] = 0xFD
            raw.sendto(bytes(data), ("127.0.0.1", port))
            if k % 100 == 99:
                _types_within(vehicle, 0.02)            # read as the vehicle's polls do
        _types_within(vehicle, 0.3)
        gcs.mav.param_request_read_send(1, 1, b"WP_RADIUS", -1)
        assert "PARAM_REQUEST_READ" in _types_within(vehicle, 0.3)
    finally:
        raw.close()
        gcs.close()
        vehicle.close()
