"""MAVLink 2 telemetry of simulated flights, and the vehicle's side of the ground-station
protocols, so that QGroundControl, Mission Planner or MAVProxy show a flight as a vehicle
and can command it (:mod:`campaigns.telemetry.link` routes what is received to the protocol
that answers it; :mod:`campaigns.telemetry.streams` says what is sent)."""

from campaigns.telemetry.link import VehicleLink
from campaigns.telemetry.parameters import PARAMETERS, ParameterTable
from campaigns.telemetry.streams import Pacer, TelemetrySample
from campaigns.telemetry.transport import COMPONENT_ID, SYSTEM_ID, url_for_run

__all__ = ["COMPONENT_ID", "PARAMETERS", "SYSTEM_ID", "Pacer", "ParameterTable",
           "TelemetrySample", "VehicleLink", "url_for_run"]
