"""The vehicle's side of the MAVLink mission protocol: downloads, uploads, clearing.

Download: ``MISSION_REQUEST_LIST`` is answered with ``MISSION_COUNT``, each
``MISSION_REQUEST_INT`` (or the older float ``MISSION_REQUEST``) with its item (numbered as
:mod:`campaigns.telemetry.missions` says, item 0 home unless the vehicle has no home item),
an item out of range with ``MISSION_ACK`` ``INVALID_SEQUENCE``. Fence and rally lists are
empty.

Upload: ``MISSION_COUNT`` starts it (refused while a mission is flown or a campaign's
flights are fixed, or for a count that cannot be a mission); the vehicle asks for each item
in turn with ``MISSION_REQUEST_INT``, asks again after :data:`UPLOAD_RETRY_S` of silence
and gives up after :data:`UPLOAD_MAX_RETRIES` asks without an answer; the last item
received, the whole mission is checked (:func:`campaigns.telemetry.missions.validate_upload`)
and acknowledged ``ACCEPTED`` or with the result that names what is wrong, and a
``STATUSTEXT`` says which. A ``MISSION_ITEM_INT`` with ``current = 2`` outside an upload is
ArduPilot's guided point ("fly there", :func:`campaigns.telemetry.commands.guided_item`).
``MISSION_CLEAR_ALL`` forgets the mission while uploads are accepted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from campaigns.telemetry import commands, missions
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.transport import peer_of

__all__ = ["MissionProtocol", "Upload", "UPLOAD_MAX_RETRIES", "UPLOAD_RETRY_S"]

#: An item not received this long after it was asked for is asked again, s (wall time).
UPLOAD_RETRY_S = 1.0
#: Asks again for one item before the upload is given up.
UPLOAD_MAX_RETRIES = 5
_MISSION = mavlink.MAV_MISSION_TYPE_MISSION


@dataclass(slots=True)
class Upload:
    """An upload in progress: who sends it, how many items, those received by number (as
    :func:`campaigns.telemetry.missions.validate_upload` takes them), when the next was
    asked for (monotonic wall time, s) and how many times it has been asked again."""

    peer: tuple[int, int]
    count: int
    items: dict[int, dict] = field(default_factory=dict)
    asked_s: float = 0.0
    retries: int = 0


class MissionProtocol:
    """The mission protocol's state machine (module docstring).

    Parameters
    ----------
    vehicle : campaigns.telemetry.VehicleLink
        The vehicle whose mission is served and replaced: its ``mission``,
        ``accept_uploads``, ``read_only_reason``, ``home_item``, ``first_seq``,
        ``flight_settings``, ``refuse``, ``statustext``, ``send_home`` and streams.
    transport : campaigns.telemetry.transport.Transport
        Where the answers go.

    Attributes
    ----------
    check_start : callable or None
        Called with an uploaded mission before it is accepted; raises ValueError if the
        flight cannot start with it.
    uploaded : Mission or None
        The last mission accepted from a ground station.
    upload_error : str
        Why the last upload was refused ('' after one accepted).
    """

    def __init__(self, vehicle, transport) -> None:
        self.vehicle = vehicle
        self.transport = transport
        self.check_start = None
        self.uploaded = None
        self.upload_error = ""
        self._upload: Upload | None = None

    def _ack(self, peer, result: int, mission_type: int) -> None:
        self.transport.send(self.transport.mav.mission_ack_send, *peer, result, mission_type)

    # --- download -----------------------------------------------------------------------
    def on_request_list(self, message) -> None:
        """MISSION_REQUEST_LIST: MISSION_COUNT of the mission (0 for fence and rally)."""
        mission_type = getattr(message, "mission_type", _MISSION)
        mission = self.vehicle.mission
        count = 0
        if mission_type == _MISSION and mission is not None:
            count = missions.item_count(mission, self.vehicle.home_item)
        self.transport.send(self.transport.mav.mission_count_send, *peer_of(message), count,
                            mission_type)

    def on_request_item(self, message) -> None:
        """MISSION_REQUEST_INT / MISSION_REQUEST: the item asked for."""
        vehicle, send, mav = self.vehicle, self.transport.send, self.transport.mav
        mission_type = getattr(message, "mission_type", _MISSION)
        try:
            if mission_type != _MISSION or vehicle.mission is None:
                raise IndexError(message.seq)
            frame, command, lat, lon, alt = missions.download_item(
                vehicle.mission, message.seq, vehicle.home_item)
        except IndexError:
            send(mav.mission_ack_send, *peer_of(message),
                 mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        current = int(message.seq == max(vehicle.streams.current_seq, 0) + vehicle.first_seq)
        if message.get_type() == "MISSION_REQUEST":  # the older float message
            if frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
                frame = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
            send(mav.mission_item_send, *peer_of(message), message.seq, frame,
                 command, current, 1, 0.0, 0.0, 0.0, math.nan, lat, lon, alt, _MISSION)
            return
        send(mav.mission_item_int_send, *peer_of(message), message.seq, frame,
             command, current, 1, 0.0, 0.0, 0.0, math.nan, int(round(lat * 1e7)),
             int(round(lon * 1e7)), alt, _MISSION)

    def on_ack(self, message) -> None:
        """MISSION_ACK: the end of a download; nothing to do."""

    # --- upload -------------------------------------------------------------------------
    def _reject(self, peer, error: missions.MissionRejected) -> None:
        self.upload_error = str(error)
        self._ack(peer, error.result, _MISSION)
        self.vehicle.refuse(f"mission refused: {error}")

    def on_count(self, message) -> None:
        """MISSION_COUNT: an upload starts (or is refused)."""
        vehicle = self.vehicle
        peer = peer_of(message)
        mission_type = getattr(message, "mission_type", _MISSION)
        if mission_type != _MISSION:
            # no fence or rally points: an empty list is what the vehicle has already
            self._ack(peer, mavlink.MAV_MISSION_ACCEPTED if message.count == 0
                      else mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
            return
        if not vehicle.accept_uploads:
            reason = vehicle.read_only_reason or "a mission is being flown"
            self._reject(peer, missions.MissionRejected(mavlink.MAV_MISSION_DENIED, None,
                                                        reason))
            return
        try:
            missions.check_count(message.count, vehicle.home_item)
        except missions.MissionRejected as error:
            self._reject(peer, error)
            return
        self._upload = Upload(peer, message.count)
        self._ask_next()

    def _ask_next(self) -> None:
        upload = self._upload
        seq = len(upload.items)
        upload.asked_s = time.monotonic()
        self.transport.send(self.transport.mav.mission_request_int_send, *upload.peer, seq,
                            _MISSION)

    def on_item(self, message) -> None:
        """MISSION_ITEM_INT / MISSION_ITEM: the next item of an upload, or a guided point."""
        if getattr(message, "mission_type", 0) != _MISSION:
            return
        upload = self._upload
        in_upload = upload is not None and peer_of(message) == upload.peer
        if message.get_type() == "MISSION_ITEM":  # float degrees, the older message
            x, y = message.x * 1e7, message.y * 1e7
        else:
            x, y = message.x, message.y
        if not in_upload and message.current == 2:  # ArduPilot's "fly to this point"
            result = commands.guided_item(self.vehicle, message.frame, x, y, message.z)
            self._ack(peer_of(message), result, _MISSION)
            return
        if not in_upload:
            return
        seq = message.seq
        if seq != len(upload.items):
            return  # a duplicate or out of order: asked again on the timeout
        upload.items[seq] = {"command": int(message.command), "frame": int(message.frame),
                             "x": float(x), "y": float(y), "z": float(message.z)}
        upload.retries = 0
        if len(upload.items) < upload.count:
            self._ask_next()
            return
        self._upload = None
        self._finish(upload)

    def _finish(self, upload: Upload) -> None:
        """Check the whole uploaded mission; accept it or say why not."""
        vehicle = self.vehicle
        items = [upload.items[i] for i in range(upload.count)]
        try:
            settings = vehicle.flight_settings()
            mission = missions.validate_upload(items, settings, self.check_start,
                                               vehicle.home_item)
        except missions.MissionRejected as error:
            self._reject(upload.peer, error)
            return
        self.uploaded = vehicle.mission = mission
        self.upload_error = ""
        self._ack(upload.peer, mavlink.MAV_MISSION_ACCEPTED, _MISSION)
        vehicle.statustext(mavlink.MAV_SEVERITY_INFO,
                           f"mission accepted: {len(mission.waypoints)} waypoints, "
                           f"{mission.path_length_m:.0f} m")
        vehicle.send_home()

    def on_clear_all(self, message) -> None:
        """MISSION_CLEAR_ALL: forget the mission if uploads are accepted."""
        vehicle = self.vehicle
        peer = peer_of(message)
        mission_type = getattr(message, "mission_type", _MISSION)
        if mission_type != _MISSION:
            self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        elif vehicle.accept_uploads:
            vehicle.mission = self.uploaded = None
            self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        else:
            self._ack(peer, mavlink.MAV_MISSION_DENIED, mission_type)
            vehicle.refuse("mission not cleared: " + (vehicle.read_only_reason
                                                      or "a mission is being flown"))

    def check_timeouts(self) -> None:
        """Ask again for an item not received in time; give the upload up after
        :data:`UPLOAD_MAX_RETRIES` asks."""
        upload = self._upload
        if upload is None or time.monotonic() - upload.asked_s < UPLOAD_RETRY_S:
            return
        upload.retries += 1
        if upload.retries > UPLOAD_MAX_RETRIES:
            self._upload = None
            self._reject(upload.peer, missions.MissionRejected(
                mavlink.MAV_MISSION_OPERATION_CANCELLED, len(upload.items),
                "the ground station stopped sending items"))
            return
        self._ask_next()
