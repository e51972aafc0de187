"""The vehicle's MAVLink connection: open it, send frames without blocking, receive them.

A link with no ground station, a ground station that leaves and comes back, and garbage on
the link never touch the simulation: every send is non-blocking and a failed one is
counted and dropped (:meth:`Transport.send`), unparsable bytes are dropped by pymavlink's
parser (on UDP, each datagram is parsed on its own: a bad frame never swallows the next
datagram's bytes), and a receive that fails ends the current poll (:class:`LinkBroken`).
pymavlink's TCP client would reconnect inside its send and receive calls, sleeping a second
between attempts; here it does not (:class:`TcpRedial` dials again between the flight's steps).
"""

from __future__ import annotations

import socket
import struct
import time
from collections import deque

from campaigns.telemetry.mavlink import mavutil

__all__ = ["COMPONENT_ID", "LISTENING_SCHEMES", "SYSTEM_ID", "LinkBroken", "TcpRedial",
           "Transport", "open_connection", "peer_of", "url_for_run"]

SYSTEM_ID = 1
COMPONENT_ID = 1
#: Longest STATUSTEXT text, bytes; a longer one goes in chunks.
_STATUSTEXT_CHUNK = 50

#: pymavlink schemes on which the vehicle listens (a campaign's runs need a port each).
LISTENING_SCHEMES = ("udpin", "udp", "tcpin")


def _reset_parser(parser) -> None:
    """Empty pymavlink's parser: its buffer and the length of the frame it expects."""
    parser.buf = bytearray()
    parser.buf_index = 0
    parser.expected_length = mavutil.mavlink.HEADER_LEN_V1 + 2
    parser.have_prefix_error = False


class LinkBroken(Exception):
    """A receive failed (a broken datagram, a reset connection): stop reading for now."""


def peer_of(message) -> tuple[int, int]:
    """``(system, component)`` of the sender of ``message``."""
    return message.get_srcSystem(), message.get_srcComponent()


def url_for_run(url: str, index: int) -> str:
    """The URL of a campaign's run ``index``: the same address for a link the run opens
    toward a ground station (``udpout``, ``tcp``, ...), the port plus ``index`` for one it
    listens on (``udpin``, ``tcpin``), since two runs cannot listen on one port.

    Raises
    ------
    ValueError
        A listening URL without a ``:PORT`` at its end, or a port past 65535.
    """
    scheme, _, rest = url.partition(":")
    if scheme not in LISTENING_SCHEMES or index == 0:
        return url
    host, _, port = rest.rpartition(":")
    if not port.isdigit() or not host:
        raise ValueError(f"{url}: expected {scheme}:HOST:PORT")
    if int(port) + index > 65535:
        raise ValueError(f"{url}: port {int(port) + index} of run {index} is past 65535")
    return f"{scheme}:{host}:{int(port) + index}"


def open_connection(url: str, system_id: int):
    """``(connection, redial)``: a pymavlink connection that never blocks the flight, and
    the :class:`TcpRedial` that dials again for a TCP client (None for the others)."""
    is_tcp_client = url.startswith("tcp:")
    connection = mavutil.mavlink_connection(url, source_system=system_id,
                                            source_component=COMPONENT_ID,
                                            autoreconnect=not is_tcp_client)
    return connection, (TcpRedial(connection) if is_tcp_client else None)


class TcpRedial:
    """Keeps a pymavlink TCP client from blocking when its ground station goes away: the
    lost socket is closed (sends are dropped, receives find nothing), and every
    :data:`REDIAL_S` of wall time one connection attempt of at most :data:`DIAL_TIMEOUT_S`
    is made from :meth:`Transport.connected`, so a ground station that comes back is found."""

    REDIAL_S = 5.0
    DIAL_TIMEOUT_S = 0.05

    def __init__(self, connection) -> None:
        self.connection = connection
        self.lost_since: float | None = None
        self._last_attempt = 0.0
        connection.handle_eof = self.lost
        connection.handle_disconnect = self.lost

    def lost(self) -> None:
        """The peer closed or reset the connection."""
        port = self.connection.port
        if port is not None:
            try:
                port.close()
            except OSError:
                pass
        self.connection.port = None
        if self.lost_since is None:
            self.lost_since = time.monotonic()

    def tick(self) -> None:
        """Dial again if the connection is lost and the last attempt is old enough."""
        now = time.monotonic()
        if self.lost_since is None or now - self._last_attempt < self.REDIAL_S:
            return
        self._last_attempt = now
        try:
            port = socket.create_connection(self.connection.destination_addr,
                                            timeout=self.DIAL_TIMEOUT_S)
        except OSError:
            return
        port.setblocking(False)
        port.setsockopt(socket.SOL_TCP, socket.TCP_NODELAY, 1)
        self.connection.port = port
        self.connection.fd = port.fileno()
        self.lost_since = None


class Transport:
    """One open MAVLink connection of the vehicle (system ``system_id``, component
    :data:`COMPONENT_ID`).

    Parameters
    ----------
    url : str
        Any pymavlink connection string: ``udpout:127.0.0.1:14550`` (send to a ground
        station listening there), ``udpin:0.0.0.0:14550`` (wait for one), ``tcp:host:port``.
    system_id : int
        The vehicle's MAVLink system id.

    Attributes
    ----------
    connection : pymavlink connection
        The connection.
    mav : pymavlink MAVLink
        Its encoder: ``transport.send(transport.mav.heartbeat_send, ...)``.
    send_errors : int
        Sends that failed and were dropped.
    received : int
        Messages received.
    """

    def __init__(self, url: str, system_id: int) -> None:
        self.url = url
        self.connection, self._redial = open_connection(url, system_id)
        self.mav = self.connection.mav
        self.send_errors = 0
        self.received = 0
        self._text_id = 0
        self._pending: deque = deque()

    def send(self, fn, *args) -> None:
        """Call the pymavlink sender ``fn`` with ``args``; a failure is counted and dropped."""
        try:
            fn(*args)
        except (OSError, struct.error, ValueError):
            # nobody listening, a ground station gone, a value out of its field: the
            # flight goes on
            self.send_errors += 1

    def statustext(self, severity: int, text: str) -> None:
        """Send ``text`` as STATUSTEXT, in 50-character chunks when longer."""
        data = text.encode("ascii", "replace")
        if len(data) <= _STATUSTEXT_CHUNK:
            self.send(self.mav.statustext_send, severity, data, 0, 0)
            return
        self._text_id = self._text_id % 65535 + 1
        chunks = [data[i:i + _STATUSTEXT_CHUNK] for i in range(0, len(data), _STATUSTEXT_CHUNK)]
        if len(chunks[-1]) == _STATUSTEXT_CHUNK:
            chunks.append(b"")  # a full last chunk is followed by an empty one
        for seq, chunk in enumerate(chunks):
            self.send(self.mav.statustext_send, severity, chunk, self._text_id, seq)

    def connected(self) -> bool:
        """False while a TCP client's connection is lost (after one more dial if due)."""
        redial = self._redial
        if redial is not None:
            redial.tick()
            if redial.lost_since is not None:
                return False
        return True

    def receive(self):
        """The next message waiting (counted in :attr:`received`), None when none; never
        blocks.

        Raises
        ------
        LinkBroken
            The receive failed.
        """
        try:
            if isinstance(self.connection, mavutil.mavudp):
                message = self._next_of_datagrams()
            else:
                message = self.connection.recv_match(blocking=False)
        except Exception as error:  # noqa: BLE001 - a broken datagram or a reset connection
            raise LinkBroken(str(error)) from error
        if message is not None:
            self.received += 1
        return message

    def _next_of_datagrams(self):
        """UDP: each datagram parsed on its own. A MAVLink frame never spans datagrams, so
        what one leaves unparsed (a truncated frame, garbage that starts like a header) is
        dropped before the next is read; a stream parser would wait for the rest of that
        "frame" in the next datagrams and swallow their commands."""
        if self._pending:
            return self._pending.popleft()
        data = self.connection.recv()
        if not data:
            return None
        parser = self.connection.mav
        _reset_parser(parser)
        message = parser.parse_char(data)
        while message is not None:
            self.connection.post_message(message)
            self._pending.append(message)
            message = parser.parse_char(b"")
        _reset_parser(parser)
        return self._pending.popleft() if self._pending else None

    def close(self) -> None:
        """Close the connection."""
        try:
            self.connection.close()
        except (OSError, AttributeError):  # a TCP client whose socket is already gone
            pass
