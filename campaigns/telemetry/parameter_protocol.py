"""The vehicle's side of the MAVLink parameter protocol, over its parameter table.

``PARAM_REQUEST_LIST`` is answered with a ``PARAM_VALUE`` of every parameter in index
order, ``PARAM_REQUEST_READ`` with the one asked for by index (or by name when the index
is negative; an unknown one gets no answer), ``PARAM_SET`` with the value in use, changed
or not; a refused change also sends a ``STATUSTEXT`` with the reason. Values are
``MAV_PARAM_TYPE_REAL32`` in the parameter's own unit
(:mod:`campaigns.telemetry.parameters` lists them). A change is applied from the next
guidance step when it fits the range, the other parameters and the flight
(:meth:`ParameterProtocol.set_parameter`).
"""

from __future__ import annotations

from campaigns.sil.flight_modes import check_loiter_radius, settings_with
from campaigns.telemetry import missions
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.parameters import ParameterTable
from guidance.settings import GuidanceSettings

__all__ = ["ParameterProtocol", "param_text"]


def param_text(raw) -> str:
    """A parameter name as a message carries it (bytes or str, NUL-padded) as text."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")


class ParameterProtocol:
    """The parameter table and the messages that read and change it (module docstring).

    Parameters
    ----------
    vehicle : campaigns.telemetry.VehicleLink
        The vehicle whose flight a change must fit: its ``read_only_reason``, ``flying``,
        ``mission``, ``first_seq``, ``navigator`` and ``refuse``.
    transport : campaigns.telemetry.transport.Transport
        Where the answers go.
    parameters : ParameterTable
        The parameters served.
    base_settings : GuidanceSettings
        The guidance settings the parameters change.
    """

    def __init__(self, vehicle, transport, parameters: ParameterTable,
                 base_settings: GuidanceSettings) -> None:
        self.vehicle = vehicle
        self.transport = transport
        self.table = parameters
        self.base_settings = base_settings

    def flight_settings(self, overrides: dict[str, float] | None = None) -> GuidanceSettings:
        """The guidance settings the parameters give (ValueError if they do not fit)."""
        return settings_with(self.base_settings, **self.table.settings_changes(overrides))

    def send_param(self, name: str) -> None:
        """PARAM_VALUE of ``name`` (value in use, index, count)."""
        table = self.table
        self.transport.send(self.transport.mav.param_value_send, name.encode("ascii"),
                            float(table.values[name]), mavlink.MAV_PARAM_TYPE_REAL32,
                            len(table), table.index(name))

    def on_request_list(self, message) -> None:
        """PARAM_REQUEST_LIST: every parameter."""
        for name in self.table.names:
            self.send_param(name)

    def on_request_read(self, message) -> None:
        """PARAM_REQUEST_READ: the parameter of that index, or of that name."""
        names = self.table.names
        name = param_text(message.param_id)
        if message.param_index >= 0:
            if message.param_index < len(names):
                self.send_param(names[message.param_index])
        elif name in names:
            self.send_param(name)

    def on_set(self, message) -> None:
        """PARAM_SET: change the parameter if it fits, answer with the value in use."""
        name = param_text(message.param_id)
        if name not in self.table.values:
            self.vehicle.refuse(f"no parameter {name[:16]}")
            return
        reason = self.set_parameter(name, float(message.param_value))
        if reason:
            self.vehicle.refuse(f"{name} not set: {reason}")
        self.send_param(name)  # the value in use, changed or not

    def set_parameter(self, name: str, value: float) -> str:
        """Change parameter ``name`` to ``value`` if it fits (range, the other parameters,
        the flight): applied from the next guidance step. Returns why not, '' when set."""
        vehicle, table = self.vehicle, self.table
        if vehicle.read_only_reason:
            return vehicle.read_only_reason
        reason = table.check_range(name, value)
        if reason:
            return reason
        overrides = {name: value}
        try:
            settings = self.flight_settings(overrides)
            radius = table.loiter_radius_m(overrides)
            if vehicle.flying and vehicle.mission is not None:
                missions.check_legs(vehicle.mission, settings.proximity_radius_m,
                                    vehicle.first_seq)
            if vehicle.navigator is not None:
                vehicle.navigator.retune(settings, radius)
            elif vehicle.flying:
                raise ValueError("this flight's guidance is fixed")
            else:
                check_loiter_radius(settings, radius)
        except ValueError as error:
            return table.explain(str(error))
        table.values[name] = float(value)
        return ""
