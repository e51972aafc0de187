"""The simulated vehicle's end of a MAVLink 2 connection: one object routing the messages.

The vehicle is a fixed wing reporting ``MAV_AUTOPILOT_GENERIC``, system 1 (or the run's
number in a campaign), component 1. :class:`VehicleLink` holds what the vehicle is doing
(its mission, the flight and its navigator, whether uploads are accepted or the flights are
fixed) and hands the work to one object per concept:

* :class:`campaigns.telemetry.transport.Transport`: the connection, sending frames without
  blocking, receiving them;
* :class:`campaigns.telemetry.streams.TelemetryStreams`: the streams sent while flying and
  while waiting (heartbeat, status, position, ... at 1 and 10 Hz) and the vehicle's clock;
* :class:`campaigns.telemetry.mission_protocol.MissionProtocol`: mission download and
  upload (:mod:`campaigns.telemetry.missions`, item 0 home), ``MISSION_CLEAR_ALL``,
  ``MISSION_ITEM_INT`` with ``current = 2`` (fly there);
* :class:`campaigns.telemetry.parameter_protocol.ParameterProtocol`: the parameter
  protocol over :mod:`campaigns.telemetry.parameters`;
* :mod:`campaigns.telemetry.commands`: commands and mode changes, answered here with
  ``COMMAND_ACK``; ``MISSION_SET_CURRENT``; MAVLink FTP with a NAK (no files: a ground
  station falls back to the parameter protocol at once).

``STATUSTEXT`` says what a pilot should read: mission accepted or refused and why, mode
changes, flight ended or failed, a refused parameter (a refusal said once however often
the ground station retries, :meth:`VehicleLink.refuse`).

Garbage on the link never touches the simulation: a message for another system or
component is ignored, a message that does not make sense is ignored or refused with its
reason, and nothing received can raise into the flight (:meth:`VehicleLink.poll`).
"""

from __future__ import annotations

import struct
import time

from campaigns.sil.flight_modes import DEFAULT_LOITER_RADIUS_M, FlightMode
from campaigns.telemetry import commands
from campaigns.telemetry.failsafes import Failsafes
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.mission_protocol import MissionProtocol
from campaigns.telemetry.parameter_protocol import ParameterProtocol
from campaigns.telemetry.parameters import ParameterTable
from campaigns.telemetry.streams import TelemetrySample, TelemetryStreams
from campaigns.telemetry.transport import COMPONENT_ID, SYSTEM_ID, LinkBroken, Transport, peer_of
from guidance.settings import GuidanceSettings

__all__ = ["VehicleLink"]

#: The same refusal is said once in this long, s.
_REFUSAL_REPEAT_S = 5.0
#: A MAVLink FTP NAK, error "unknown command" (the FTP payload's opcode 129, error 7).
_FTP_NAK, _FTP_UNKNOWN_COMMAND = 129, 7


class VehicleLink:
    """The simulated vehicle's end of a MAVLink connection (module docstring).

    Parameters
    ----------
    url : str
        Any pymavlink connection string: ``udpout:127.0.0.1:14550`` (send to a ground
        station listening there), ``udpin:0.0.0.0:14550`` (wait for one), ``tcp:host:port``.
    mission : Mission or None
        The mission served to downloads; None while waiting for an upload.
    parameters : ParameterTable, optional
        Parameters served by the parameter protocol; the defaults of ``base_settings``.
    system_id : int, optional
        MAVLink system id (1; a campaign's run ``i`` is ``i + 1``).
    base_settings : GuidanceSettings, optional
        The guidance settings the parameters change (the defaults).
    home_item : bool, optional
        Missions carry home as item 0 (ArduPilot's convention, the default); False: they do
        not (MAVLink's default, QGroundControl's for a generic vehicle).

    Attributes
    ----------
    mission : Mission or None
        The mission the vehicle has: flown, served to downloads.
    navigator : campaigns.sil.flight_modes.Navigator or None
        The flight's guidance while a commandable flight is flown.
    flying : bool
        A flight is in progress.
    accept_uploads : bool
        Mission uploads are accepted (while waiting for a mission).
    read_only_reason : str
        When set, commands and parameter changes are refused with this reason (a
        campaign's flights are fixed by its settings).
    first_seq : int
        The item number of the mission's first waypoint (1 after home, or 0).
    refused : int
        Requests refused and messages that made no sense.
    transport, streams, mission_protocol, parameter_protocol
        The objects the work is handed to (module docstring).
    """

    def __init__(self, url: str, mission=None, parameters: ParameterTable | None = None, *,
                 system_id: int = SYSTEM_ID, base_settings: GuidanceSettings | None = None,
                 home_item: bool = True) -> None:
        if not 1 <= system_id <= 250:
            raise ValueError(f"system id {system_id} outside 1..250")
        self.system_id = system_id
        self.home_item = bool(home_item)
        self.first_seq = int(self.home_item)
        self.transport = Transport(url, system_id)
        self.mission = mission
        base_settings = base_settings or GuidanceSettings()
        self.parameter_protocol = ParameterProtocol(
            self, self.transport,
            parameters or ParameterTable.from_settings(base_settings, DEFAULT_LOITER_RADIUS_M),
            base_settings)
        self.navigator = None
        self.flying = False
        self.accept_uploads = mission is None
        self.read_only_reason = ""
        self.mission_protocol = MissionProtocol(self, self.transport)
        self.streams = TelemetryStreams(self, self.transport)
        self.refused = 0
        #: the failsafes of a commandable flight (:mod:`campaigns.telemetry.failsafes`)
        self.failsafes = Failsafes(self)
        self._peers: set[tuple[int, int]] = set()
        self._last_refusal = ("", 0.0)
        self._routes = self._answers()

    def _answers(self) -> dict:
        """Who answers each message: the method of the protocol it belongs to."""
        missions, parameters = self.mission_protocol, self.parameter_protocol
        return {
            "MISSION_REQUEST_LIST": missions.on_request_list,
            "MISSION_REQUEST_INT": missions.on_request_item,
            "MISSION_REQUEST": missions.on_request_item,
            "MISSION_ACK": missions.on_ack,
            "MISSION_COUNT": missions.on_count,
            "MISSION_ITEM_INT": missions.on_item,
            "MISSION_ITEM": missions.on_item,
            "MISSION_CLEAR_ALL": missions.on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
            "PARAM_REQUEST_LIST": parameters.on_request_list,
            "PARAM_REQUEST_READ": parameters.on_request_read,
            "PARAM_SET": parameters.on_set,
            "COMMAND_LONG": self._on_command,
            "COMMAND_INT": self._on_command,
            "SET_MODE": self._on_set_mode,
            "FILE_TRANSFER_PROTOCOL": self._on_ftp,
        }

    # --- state ---------------------------------------------------------------------------
    @property
    def mode(self) -> FlightMode:
        """The flight mode reported (AUTO unless a commandable flight is elsewhere)."""
        return self.navigator.mode if self.navigator is not None else FlightMode.AUTO

    @property
    def parameters(self) -> ParameterTable:
        """The parameters served by the parameter protocol."""
        return self.parameter_protocol.table

    @property
    def base_settings(self) -> GuidanceSettings:
        """The guidance settings the parameters change."""
        return self.parameter_protocol.base_settings

    @property
    def check_start(self):
        """Called with an uploaded mission before it is accepted; raises ValueError if the
        flight cannot start with it (None: not checked)."""
        return self.mission_protocol.check_start

    @check_start.setter
    def check_start(self, check) -> None:
        self.mission_protocol.check_start = check

    @property
    def uploaded(self):
        """The last mission accepted from a ground station (None: none since reset)."""
        return self.mission_protocol.uploaded

    @uploaded.setter
    def uploaded(self, mission) -> None:
        self.mission_protocol.uploaded = mission

    @property
    def upload_error(self) -> str:
        """Why the last upload was refused ('' after one accepted)."""
        return self.mission_protocol.upload_error

    @property
    def send_errors(self) -> int:
        """Sends that failed and were dropped."""
        return self.transport.send_errors

    @property
    def received(self) -> int:
        """Messages received."""
        return self.transport.received

    def flight_settings(self, overrides: dict[str, float] | None = None) -> GuidanceSettings:
        """The guidance settings the parameters give (ValueError if they do not fit)."""
        return self.parameter_protocol.flight_settings(overrides)

    def boot_time_s(self) -> float:
        """The vehicle's clock: simulated time in flight, wall time while waiting, s."""
        return self.streams.boot_time_s()

    def start_flight(self, mission, navigator=None) -> None:
        """A flight of ``mission`` starts (commanded through ``navigator`` if given)."""
        self.streams.start_flight()
        self.mission, self.navigator, self.flying = mission, navigator, True
        self.accept_uploads = False
        self.statustext(mavlink.MAV_SEVERITY_INFO,
                        f"flying {len(mission.waypoints)} waypoints, "
                        f"{mission.path_length_m:.0f} m, in AUTO")

    def end_flight(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO, *,
                   accept_uploads: bool = True) -> None:
        """The flight is over: say why, then wait (uploads accepted if ``accept_uploads``)."""
        self.streams.end_flight()
        self.flying, self.navigator = False, None
        self.accept_uploads = accept_uploads
        self.statustext(severity, text)
        self.heartbeat()

    # --- sending ------------------------------------------------------------------------
    def statustext(self, severity: int, text: str) -> None:
        """Send ``text`` as STATUSTEXT, in 50-character chunks when longer."""
        self.transport.statustext(severity, text)

    def refuse(self, text: str) -> None:
        """Tell the pilot why something was refused (once: ground stations retry a refused
        request, MAVProxy three times a second or more apart, and the same reason within
        :data:`_REFUSAL_REPEAT_S` is not sent again)."""
        self.refused += 1
        now = time.monotonic()
        if text == self._last_refusal[0] and now - self._last_refusal[1] < _REFUSAL_REPEAT_S:
            return
        self._last_refusal = (text, now)
        self.statustext(mavlink.MAV_SEVERITY_WARNING, text)

    def heartbeat(self) -> None:
        """Send a heartbeat (and the standard-modes CURRENT_MODE)."""
        self.streams.heartbeat()

    def idle(self) -> None:
        """While no flight runs: heartbeat and status at 1 Hz of wall time, then answer."""
        self.streams.idle()
        self.poll()

    def publish(self, sample: TelemetrySample) -> None:
        """Send what is due at ``sample.time_s``, then answer what came in."""
        self.streams.publish(sample)
        self.poll()

    def item_reached(self, waypoint: int, last: bool) -> None:
        """Waypoint ``waypoint`` (guidance index) was reached; ``last`` ends the mission."""
        self.streams.item_reached(waypoint, last)

    def send_mission_current(self, waypoint: int) -> None:
        """MISSION_CURRENT: the item of ``waypoint``, the item count, the mission's state."""
        self.streams.send_mission_current(waypoint)

    def send_home(self) -> None:
        """HOME_POSITION of the mission (nothing without one)."""
        self.streams.send_home()

    def send_version(self) -> None:
        """AUTOPILOT_VERSION: MAVLink 2, mission items as integers, float parameters."""
        self.streams.send_version()

    def send_available_mode(self, index: int) -> None:
        """AVAILABLE_MODES for mode ``index`` (1-based, the order of CUSTOM_MODES)."""
        self.streams.send_available_mode(index)

    def send_param(self, name: str) -> None:
        """PARAM_VALUE of ``name`` (value in use, index, count)."""
        self.parameter_protocol.send_param(name)

    def set_parameter(self, name: str, value: float) -> str:
        """Change parameter ``name`` to ``value`` if it fits (range, the other parameters,
        the flight): applied from the next guidance step. Returns why not, '' when set."""
        return self.parameter_protocol.set_parameter(name, value)

    # --- receiving ----------------------------------------------------------------------
    def poll(self, max_messages: int = 50) -> None:
        """Answer the messages waiting on the link (never blocks, never raises)."""
        transport = self.transport
        if not transport.connected():
            return
        for _ in range(max_messages):
            try:
                message = transport.receive()
            except LinkBroken:
                return
            if message is None:
                break
            try:
                self._handle(message)
            except Exception:  # noqa: BLE001 - a malformed message changes nothing
                self.refused += 1
                continue
        self.mission_protocol.check_timeouts()

    def _for_us(self, message) -> bool:
        target = getattr(message, "target_system", self.system_id)
        return target in (0, self.system_id)

    def _handle(self, message) -> None:
        kind = message.get_type()
        if kind == "BAD_DATA" or not self._for_us(message):
            return
        self.failsafes.heard(message)
        component = getattr(message, "target_component", COMPONENT_ID)
        if component not in (0, COMPONENT_ID):
            return
        peer = peer_of(message)
        if peer not in self._peers:
            # a ground station that just connected waits for a heartbeat before it reads
            # anything else (MAVProxy drops what comes first): greet it before answering
            self._peers.add(peer)
            self.heartbeat()
        answer = self._routes.get(kind)
        if answer is not None:
            answer(message)

    # --- commands -----------------------------------------------------------------------
    def _report(self, result: int, text: str) -> None:
        """Say what a command did (accepted) or why it was refused."""
        if not text:
            return
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self.statustext(mavlink.MAV_SEVERITY_INFO, text)
        else:
            self.refuse(text)

    def _ack(self, message, command: int, result: int) -> None:
        self.transport.send(self.transport.mav.command_ack_send, command, result, 0, 0,
                            *peer_of(message))

    def _on_command(self, message) -> None:
        try:
            result, text = commands.execute(self, message)
        except (ValueError, OverflowError, TypeError):  # NaN or inf where a number is read
            result, text = mavlink.MAV_RESULT_DENIED, "command parameters are not valid numbers"
        self._ack(message, message.command, result)
        self._report(result, text)
        commands.after_ack(self, message, result)

    def _on_set_mode(self, message) -> None:
        result, text = commands.set_mode(self, int(message.base_mode), int(message.custom_mode))
        self._ack(message, mavlink.MAVLINK_MSG_ID_SET_MODE, result)
        self._report(result, text)

    def _on_set_current(self, message) -> None:
        # the older message has no acknowledgement: MISSION_CURRENT and the text answer it
        self._report(*commands.set_current(self, int(message.seq)))

    def _on_ftp(self, message) -> None:
        payload = bytes(message.payload)
        if len(payload) < 12:
            return
        seq, session, opcode = struct.unpack_from("<HBB", payload)
        reply = bytearray(251)
        struct.pack_into("<HBBBBB", reply, 0, (seq + 1) & 0xFFFF, session, _FTP_NAK, 1,
                         opcode, 0)
        reply[12] = _FTP_UNKNOWN_COMMAND
        self.transport.send(self.transport.mav.file_transfer_protocol_send, 0,
                            *peer_of(message), reply)

    def close(self) -> None:
        """Close the connection."""
        self.transport.close()

