"""Battery discharge of the MH850, the paper's equation (battery), driven by the propeller.

The paper's model, with propeller torque ``tau`` [N m] and speed ``omega`` [rad/s]:

.. math::

    I = I_0 + \\frac{dI}{d\\tau}\\,\\tau, \\qquad
    V = (\\omega - r_1 \\tau)\\,\\frac{V_0}{\\omega_0}, \\qquad
    r_1 = -\\frac{\\omega_0}{\\tau_{ST}}, \\qquad
    \\frac{dI}{d\\tau} = \\frac{I_{ST} - I_0}{\\tau_{ST}},

    E_b^{t+1} = E_b^t - \\frac{V^t I^t}{\\eta_b}\\,\\Delta t .

Two variants (``model``):

``"paper"``
    exactly the paper's constants: ``I_ST = 389.5 A``, ``tau_ST = 14.9 N m``,
    ``I0 = 0.8 A``, ``omega0 = 7562.8 rpm``, ``V0 = 7.4 V``, ``eta_b = 0.85``.  Its torque
    constant ``tau_ST / (I_ST - I0) = 0.038 N m/A`` is 4.1 times its back-EMF constant
    ``V0 / omega0 = 0.0093 V s/rad``, so it draws about a quarter of the shaft power.
``"consistent"`` (default)
    the same equations with the torque constant equal to the back-EMF constant,
    ``dI/dtau = omega0 / V0`` (a real DC motor, SI), all else unchanged.

The stored energy is ``5000 mAh x 7.4 V = 37 Wh = 133.2 kJ`` (the paper's "37 kJ" is
a unit slip: 37 Wh).  State of charge is in percent of that energy.  Negative torque
(a windmilling propeller) draws no current: the ESC does not regenerate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .properties import RPM_TO_RADPS

__all__ = ["BatteryParameters", "Battery", "BATTERY_MODELS"]

BATTERY_MODELS = ("consistent", "paper")


@dataclass(frozen=True)
class BatteryParameters:
    """Constants of the paper's battery equation (SIL section), SI units in the names."""

    stall_current_a: float = 389.5
    stall_torque_nm: float = 14.9
    no_load_current_a: float = 0.8
    nominal_speed_rpm: float = 7562.8
    nominal_voltage_v: float = 7.4
    capacity_mah: float = 5000.0
    efficiency: float = 0.85
    model: str = "consistent"

    def __post_init__(self) -> None:
        if self.model not in BATTERY_MODELS:
            raise ValueError(f"battery model must be one of {BATTERY_MODELS}, got {self.model!r}")
        for name in ("stall_current_a", "stall_torque_nm", "nominal_speed_rpm",
                     "nominal_voltage_v", "capacity_mah"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not 0.0 < self.efficiency <= 1.0:
            raise ValueError(f"efficiency must be in (0, 1], got {self.efficiency!r}")
        if not 0.0 <= self.no_load_current_a < self.stall_current_a:
            raise ValueError("no_load_current_a must be in [0, stall_current_a)")

    @property
    def total_energy_j(self) -> float:
        """Stored energy, capacity x nominal voltage: 5 Ah x 7.4 V x 3600 s/h = 133.2 kJ."""
        return self.capacity_mah * 1e-3 * 3600.0 * self.nominal_voltage_v

    @property
    def nominal_speed_radps(self) -> float:
        return self.nominal_speed_rpm * RPM_TO_RADPS

    @property
    def current_per_torque_a_per_nm(self) -> float:
        """dI/dtau: ``(I_ST - I0) / tau_ST`` (paper) or ``omega0 / V0`` (consistent)."""
        if self.model == "paper":
            return (self.stall_current_a - self.no_load_current_a) / self.stall_torque_nm
        return self.nominal_speed_radps / self.nominal_voltage_v


class Battery:
    """Integrates the energy left, one plant step at a time.

    Parameters
    ----------
    parameters : BatteryParameters
        Constants and the model variant.
    """

    __slots__ = ("parameters", "energy_j", "current_a", "voltage_v",
                 "_di_dtau", "_v_per_radps", "_r1", "_i0", "_eta")

    def __init__(self, parameters: BatteryParameters = BatteryParameters()) -> None:
        self.parameters = parameters
        self.energy_j = parameters.total_energy_j
        self.current_a = parameters.no_load_current_a
        self.voltage_v = 0.0
        self._di_dtau = parameters.current_per_torque_a_per_nm
        self._v_per_radps = parameters.nominal_voltage_v / parameters.nominal_speed_radps
        self._r1 = -parameters.nominal_speed_radps / parameters.stall_torque_nm
        self._i0 = parameters.no_load_current_a
        self._eta = parameters.efficiency

    def electric(self, torque_nm, speed_radps):
        """Current [A] and voltage [V] for a propeller torque and speed (equation (battery)),
        numbers or arrays of the same shape (a negative torque, the windmilling propeller,
        draws no current)."""
        torque = np.maximum(torque_nm, 0.0)
        current = self._i0 + self._di_dtau * torque
        voltage = (speed_radps - self._r1 * torque) * self._v_per_radps
        return current, voltage

    def power_w(self, torque_nm: float, speed_radps: float) -> float:
        """Power drawn from the cells, ``V I / eta_b`` [W]."""
        current, voltage = self.electric(torque_nm, speed_radps)
        return float(voltage * current / self._eta)

    def step(self, torque_nm: float, speed_radps: float, dt_s: float) -> None:
        """``E <- E - V I dt / eta_b`` with ``I, V`` from this step's torque and speed."""
        current, voltage = self.electric(torque_nm, speed_radps)
        self.current_a, self.voltage_v = float(current), float(voltage)
        self.energy_j -= self.voltage_v * self.current_a * dt_s / self._eta

    def integrate(self, torques, speeds, dt_s: float, torque_unit_nm: float = 1.0,
                  speed_unit_radps: float = 1.0) -> None:
        """:meth:`step` over a block of plant steps at once (the energy does not act back on
        the flight, so a block of torques and speeds is integrated after it is flown):

            E <- E - (dt / eta_b) sum_k V_k I_k,

        with ``current_a`` and ``voltage_v`` those of the last step. ``torques`` and
        ``speeds`` are sequences of floats in units of ``torque_unit_nm`` and
        ``speed_unit_radps`` (the plant passes JSBSim's readings as read, lb ft and rpm).
        A plant block is about ten steps, where a Python loop costs a third of numpy's
        array calls."""
        i0, di_dtau, r1, v_per_radps = self._i0, self._di_dtau, self._r1, self._v_per_radps
        energy = 0.0
        current = voltage = 0.0
        for torque, speed in zip(torques, speeds):
            torque *= torque_unit_nm
            if torque < 0.0:  # the windmilling propeller draws no current
                torque = 0.0
            current = i0 + di_dtau * torque
            voltage = (speed * speed_unit_radps - r1 * torque) * v_per_radps
            energy += voltage * current
        self.energy_j -= energy * dt_s / self._eta
        self.current_a, self.voltage_v = current, voltage

    @property
    def soc_pct(self) -> float:
        """Energy left in percent of :attr:`BatteryParameters.total_energy_j`."""
        return 100.0 * self.energy_j / self.parameters.total_energy_j

    def endurance_s(self, torque_nm: float, speed_radps: float) -> float:
        """Time to empty a full battery at a constant torque and speed."""
        return self.parameters.total_energy_j / self.power_w(torque_nm, speed_radps)
