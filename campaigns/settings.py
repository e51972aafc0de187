"""Campaign settings: one frozen record that says everything needed to rerun a campaign.

The settings are written to ``OUT/campaign.toml`` before the first run starts and are read
back by ``python -m campaigns.run --config OUT/campaign.toml``; a resumed campaign must agree
with them (see :func:`CampaignSettings.resume_conflicts`).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from guidance.laws import GUIDANCE_LAWS

__all__ = ["CONTROLLERS", "GUIDANCE_LAWS", "WIND_DRAWS", "CampaignSettings", "SettingsError",
           "PLANT_DT_S", "LOG_DT_S"]

#: Controllers the SIL loop can fly, and their own sampling period in s (the default
#: ``controller_dt_s``): the SMPC of the paper runs at 0.1 s, the LQMPC needed 0.01 s.
CONTROLLERS: dict[str, float] = {"smpc": 0.1, "lqmpc": 0.01}

#: How a run's wind intensity is drawn: ``symmetric`` uniformly in +-``wind_max_mps`` (the
#: paper's), ``fixed`` at ``wind_max_mps`` along ``wind_to_deg`` in every run (the guidance
#: comparison's wind levels; :mod:`campaigns.montecarlo`).
WIND_DRAWS: tuple[str, ...] = ("symmetric", "fixed")

#: JSBSim integration step of the plant, s.
PLANT_DT_S = 0.01
#: Sampling period of the flight log, s (10 Hz).
LOG_DT_S = 0.1


class SettingsError(ValueError):
    """A setting is out of range or a settings file is malformed (a user mistake)."""


def _is_multiple(value: float, step: float) -> bool:
    ratio = value / step
    return abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1


@dataclass(frozen=True)
class CampaignSettings:
    """Everything a campaign needs, in SI.

    Attributes
    ----------
    scenario : str
        The name given by the user (``landslide``, ``paddy``, ``urban`` or a file path).
    mission_path : str
        Absolute path of the mission file flown (``.plan`` or QGC WPL ``.waypoints``).
    controller : str
        ``smpc`` or ``lqmpc``.
    controller_dt_s : float
        Autopilot sampling period, s; a whole multiple of the plant step 0.01 s.
    seed : int
        Root of ``numpy.random.SeedSequence(seed).spawn(runs)``.
    runs : int
        Number of Monte Carlo runs.
    uncertainty : float
        Half-width u of the uniform draws of the mass, cruise-speed and inertia factors in
        [1 - u, 1 + u]; the paper uses 0.3.
    wind_max_mps : float
        The wind intensity is drawn uniformly in [-wind_max_mps, +wind_max_mps] (or is
        ``wind_max_mps``, see ``wind_draw``).
    wind_draw : str
        ``symmetric`` (the paper's draw, the default) or ``fixed``: every run flies
        ``wind_max_mps`` toward ``wind_to_deg`` (:data:`WIND_DRAWS`).
    wind_to_deg : float
        Fixed wind direction of the mission: where the air moves toward, degrees clockwise
        from north. A negative intensity blows the other way.
    turbulence_w20_mps : float
        JSBSim Dryden (MIL-F-8785C) turbulence in addition to the steady wind: the
        low-altitude intensity parameter, wind speed at 20 ft (sigma_w = 0.1 W20, about
        0.14 m/s horizontal at 100 m for the default 1 m/s); 0 turns it off. Seeded per run.
    max_sim_time_s : float
        0: fly each run to the end of its mission (a run that has not finished after
        twice the nominal mission time plus 600 s fails). > 0: stop every run at this
        simulated time; such a run is complete with ``mission_completed = false``.
    known_mass_scale : bool
        The operator weighs the aircraft: the SMPC's trim is scheduled at the run's true
        mass (``campaigns.sil.loop.trim_schedule_at_mass``) instead of the nominal one, and the
        disturbance observer estimates only what remains. Off by default: the autopilot
        is told nothing of the run's mass.
    guidance : str
        The lateral guidance law (:data:`guidance.laws.GUIDANCE_LAWS`): ``paper`` (the
        default), ``l1`` (ArduPlane) or ``npfg`` (PX4).
    """

    scenario: str
    mission_path: str
    controller: str = "smpc"
    controller_dt_s: float = 0.1
    seed: int = 0
    runs: int = 20
    uncertainty: float = 0.3
    wind_max_mps: float = 1.0
    wind_to_deg: float = 0.0
    turbulence_w20_mps: float = 1.0
    max_sim_time_s: float = 0.0
    known_mass_scale: bool = False
    guidance: str = "paper"
    wind_draw: str = "symmetric"

    def __post_init__(self) -> None:
        if not self.scenario:
            raise SettingsError("scenario: expected a mission name or a file path, got ''")
        if self.controller not in CONTROLLERS:
            raise SettingsError(
                f"controller: expected one of {', '.join(CONTROLLERS)}, got {self.controller!r}"
            )
        if not (math.isfinite(self.controller_dt_s) and self.controller_dt_s > 0
                and _is_multiple(self.controller_dt_s, PLANT_DT_S)
                and self.controller_dt_s <= 1.0):
            raise SettingsError(
                "controller-dt: expected a multiple of the plant step 0.01 s up to 1 s, "
                f"got {self.controller_dt_s!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SettingsError(f"seed: expected an integer >= 0, got {self.seed!r}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or not (
                1 <= self.runs <= 100_000):
            raise SettingsError(f"runs: expected an integer in 1..100000, got {self.runs!r}")
        if not (math.isfinite(self.uncertainty) and 0.0 <= self.uncertainty < 1.0):
            raise SettingsError(
                f"uncertainty: expected a fraction in [0, 1), got {self.uncertainty!r}"
            )
        if not (math.isfinite(self.wind_max_mps) and 0.0 <= self.wind_max_mps <= 20.0):
            raise SettingsError(
                f"wind-max: expected a speed in [0, 20] m/s, got {self.wind_max_mps!r}"
            )
        if not math.isfinite(self.wind_to_deg):
            raise SettingsError(f"wind direction: expected degrees, got {self.wind_to_deg!r}")
        if not (math.isfinite(self.turbulence_w20_mps) and 0.0 <= self.turbulence_w20_mps <= 30.0):
            raise SettingsError(
                f"turbulence: expected W20 in [0, 30] m/s, got {self.turbulence_w20_mps!r}")
        if not isinstance(self.known_mass_scale, bool):
            raise SettingsError(
                f"known_mass_scale: expected true or false, got {self.known_mass_scale!r}")
        if self.guidance not in GUIDANCE_LAWS:
            raise SettingsError(
                f"guidance: expected one of {', '.join(GUIDANCE_LAWS)}, got {self.guidance!r}")
        if self.wind_draw not in WIND_DRAWS:
            raise SettingsError(
                f"wind_draw: expected one of {', '.join(WIND_DRAWS)}, got {self.wind_draw!r}")
        if not (math.isfinite(self.max_sim_time_s) and self.max_sim_time_s >= 0.0):
            raise SettingsError(
                f"max-sim-time: expected seconds >= 0 (0: to mission end), "
                f"got {self.max_sim_time_s!r}"
            )

    # ------------------------------------------------------------------ TOML
    def to_toml(self) -> str:
        """The settings as a TOML document (one ``[campaign]`` table)."""
        lines = ["# MH850 SIL campaign settings: rerun with",
                 "#   python -m campaigns.run --config campaign.toml --out <dir>",
                 "[campaign]"]
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, (int, float)):
                text = repr(value)
            else:
                text = '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'
            lines.append(f"{field.name} = {text}")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_toml(cls, path: str | Path) -> CampaignSettings:
        """Load settings written by :meth:`to_toml`; an unknown or missing key is an error."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except OSError as exc:
            raise SettingsError(f"{path}: cannot read ({exc.strerror})") from None
        except tomllib.TOMLDecodeError as exc:
            raise SettingsError(f"{path}: not valid TOML ({exc})") from None
        if set(data) != {"campaign"} or not isinstance(data["campaign"], dict):
            raise SettingsError(f"{path}: expected exactly one [campaign] table")
        table = data["campaign"]
        names = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise SettingsError(f"{path}: unknown key {unknown[0]!r} in [campaign]")
        for required in ("scenario", "mission_path"):
            if required not in table:
                raise SettingsError(f"{path}: missing key {required!r} in [campaign]")
        kwargs = {}
        for key, value in table.items():
            default = names[key].default
            if isinstance(default, float) and isinstance(value, int) and not isinstance(
                    value, bool):
                value = float(value)
            kwargs[key] = value
        try:
            return cls(**kwargs)
        except SettingsError as exc:
            raise SettingsError(f"{path}: {exc}") from None

    def resume_conflicts(self, previous: CampaignSettings) -> list[str]:
        """Fields that differ from the campaign already in OUT (``runs`` may grow or shrink:
        run i has the same draw whatever the number of runs)."""
        return [
            f.name for f in dataclasses.fields(self)
            if f.name not in ("runs", "scenario") and getattr(self, f.name) != getattr(
                previous, f.name)
        ]
