"""The sensors' parameters, each from a named datasheet or from the documented defaults of the
field's estimators (PX4 EKF2, ArduPilot EKF3), in SI. Every field's comment says where its
default comes from; ``docs/sensors.md`` tables them.

Where a datasheet gives a tolerance *before* calibration (the MPU-6000's zero-rate output,
the zero-g offset), the autopilot's boot calibration removes most of it; the default is
then an assumed residual, said so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

__all__ = ["ImuParameters", "GpsParameters", "BaroParameters", "AirspeedParameters",
           "MagParameters", "SensorParameters"]

_DEG = math.pi / 180.0
_G = 9.80665


def _check_positive(obj, names: tuple[str, ...], allow_zero: tuple[str, ...] = ()) -> None:
    for f in fields(obj):
        if f.name not in names:
            continue
        value = getattr(obj, f.name)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value) and (value >= 0 if f.name in allow_zero else value > 0)
        if not ok:
            low = ">= 0" if f.name in allow_zero else "> 0"
            raise ValueError(f"{type(obj).__name__}.{f.name}: expected a number {low}, "
                             f"got {value!r}")


@dataclass(frozen=True)
class ImuParameters:
    """InvenSense MPU-6000 class IMU (PS-MPU-6000A-00 Rev 3.4, sections 6.1 and 6.2)."""

    #: 0.005 deg/s/sqrt(Hz): rate noise spectral density, section 6.1
    gyro_noise_density_radps_rthz: float = 0.005 * _DEG
    #: 400 ug/sqrt(Hz): accelerometer noise power spectral density, section 6.2
    accel_noise_density_mps2_rthz: float = 400e-6 * _G
    #: +-3 %: gyro sensitivity scale factor tolerance at 25 C, section 6.1
    gyro_scale_error: float = 0.03
    #: +-3 %: accelerometer sensitivity initial calibration tolerance, section 6.2
    accel_scale_error: float = 0.03
    #: assumed residual of the boot calibration: 1 % of the +-20 deg/s zero-rate tolerance
    gyro_bias_initial_radps: float = 0.2 * _DEG
    #: assumed residual of the calibration: 10 % of the +-50 mg zero-g tolerance (X, Y)
    accel_bias_initial_mps2: float = 5e-3 * _G
    #: gyro bias random walk: PX4 EKF2_GYR_B_NOISE default 0.001 rad/s^2 (the datasheet
    #: has no bias instability)
    gyro_bias_walk_radps_rts: float = 0.001
    #: accelerometer bias random walk: PX4 EKF2_ACC_B_NOISE default 0.003 m/s^3
    accel_bias_walk_mps2_rts: float = 0.003
    #: +-2000 deg/s: the range PX4's MPU6000 driver sets (FS_SEL_2000_DPS)
    gyro_range_radps: float = 2000.0 * _DEG
    #: +-16 g: the range PX4's MPU6000 driver sets (AFS_SEL_16G)
    accel_range_mps2: float = 16.0 * _G

    def __post_init__(self) -> None:
        names = tuple(f.name for f in fields(self))
        _check_positive(self, names, allow_zero=tuple(n for n in names if "range" not in n))


@dataclass(frozen=True)
class GpsParameters:
    """u-blox M8 class GPS. The NEO-M8 data sheet (UBX-15031086) was not readable here; the
    accuracies are those published for the u-blox M8 (Uputronics MAX-M8Q sheet: 2.5 m CEP,
    0.05 m/s), the rate and latency ArduPilot's."""

    #: 5 Hz: ArduPilot GPS_RATE_MS default 200 ms
    rate_hz: float = 5.0
    #: 0.12 s: ArduPilot's lag for u-blox M8 (AP_GPS_UBLOX get_lag, from flight logs)
    latency_s: float = 0.12
    #: 2.5 m CEP -> sigma = CEP / 1.1774 per horizontal axis (M8, GPS + GLONASS)
    horizontal_sigma_m: float = 2.5 / 1.1774
    #: assumed: vertical 1.5 x horizontal (no vertical figure found for the M8)
    vertical_sigma_m: float = 1.5 * 2.5 / 1.1774
    #: 0.05 m/s: M8 velocity accuracy
    velocity_sigma_mps: float = 0.05

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)),
                        allow_zero=("latency_s", "horizontal_sigma_m", "vertical_sigma_m",
                                    "velocity_sigma_mps"))
        if self.latency_s > 1.0:
            raise ValueError(f"GpsParameters.latency_s: expected at most 1 s, "
                             f"got {self.latency_s!r}")


@dataclass(frozen=True)
class BaroParameters:
    """MEAS MS5611-01BA03 (DA5611-01BA03_011, Technical Data)."""

    #: 50 Hz: OSR 4096 converts in 8.22 ms (two conversions, pressure and temperature)
    rate_hz: float = 50.0
    #: 0.012 mbar RMS at OSR 4096, about 10 cm at 8.3 m/hPa (ISA, low altitude)
    noise_sigma_m: float = 0.10
    #: assumed slow drift: 0.5 m (the +-1.5 mbar absolute accuracy is 12 m; a flight sees
    #: the slow part of it, thermal drift of the board)
    drift_sigma_m: float = 0.5
    #: assumed: 300 s time constant of that drift
    drift_time_constant_s: float = 300.0

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)),
                        allow_zero=("noise_sigma_m", "drift_sigma_m"))


@dataclass(frozen=True)
class AirspeedParameters:
    """TE / Measurement Specialties MS4525DO, 1 psi differential (4525DO-DS5AI001DP)."""

    #: 1 psi differential
    range_pa: float = 6894.76
    #: 14-bit output over 10-90 % of counts (13,108 counts over 2 psi): 1 count = 1.05 Pa;
    #: assumed noise 2 counts RMS
    noise_pa: float = 2.0 * 2 * 6894.76 / 13108.0
    #: assumed residual offset after the zero at boot: 2 counts, 2.1 Pa (the total error
    #: band is < 1 % of span, 138 Pa, before it; at the MH850's 55-110 Pa of dynamic
    #: pressure a residual of 0.1 % of span, 14 Pa, would be a 1 m/s airspeed error)
    offset_pa: float = 2.0 * 2 * 6894.76 / 13108.0
    #: 100 Hz: PX4's MS4525 driver polls it at that rate
    rate_hz: float = 100.0

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)),
                        allow_zero=("noise_pa", "offset_pa"))


@dataclass(frozen=True)
class MagParameters:
    """Honeywell HMC5883L class magnetometer, as heading."""

    #: 75 Hz: the highest continuous-mode output rate (Table 5; 15 Hz default)
    rate_hz: float = 75.0
    #: heading accuracy 1-2 deg (datasheet, p.1): 1 deg taken as the white noise
    heading_noise_rad: float = 1.0 * _DEG
    #: assumed uncompensated residual (hard iron, declination error): 2 deg
    heading_offset_rad: float = 2.0 * _DEG

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)),
                        allow_zero=("heading_noise_rad", "heading_offset_rad"))


@dataclass(frozen=True)
class SensorParameters:
    """Every sensor's parameters, in one record (``[plant.sensors]`` of a campaign: one
    sub-table per sensor)."""

    imu: ImuParameters = field(default_factory=ImuParameters)
    gps: GpsParameters = field(default_factory=GpsParameters)
    barometer: BaroParameters = field(default_factory=BaroParameters)
    airspeed: AirspeedParameters = field(default_factory=AirspeedParameters)
    magnetometer: MagParameters = field(default_factory=MagParameters)

    def __post_init__(self) -> None:
        kinds = {"imu": ImuParameters, "gps": GpsParameters, "barometer": BaroParameters,
                 "airspeed": AirspeedParameters, "magnetometer": MagParameters}
        for name, kind in kinds.items():
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"SensorParameters.{name}: expected {kind.__name__}, "
                                 f"got {getattr(self, name)!r}")
