"""Campaign settings: one frozen record that says everything needed to rerun a campaign.

The settings are written to ``OUT/campaign.toml`` before the first run starts and are read
back by ``python -m campaigns.run --config OUT/campaign.toml`` (:func:`load_campaign`); a
resumed campaign must agree with them (see :func:`CampaignSettings.resume_conflicts`).

``campaign.toml`` holds five tables, each written with every field (defaults included), so
that the file alone reproduces the campaign's flights:

``[campaign]``
    The mission, the controller and its period, the Monte Carlo draw (seed, runs,
    uncertainty, wind, turbulence), the time cap, the guidance law
    (:class:`CampaignSettings`).
``[plant]``, ``[plant.battery]``, ``[plant.limits]``, ``[plant.sensors.*]``
    What the plant keeps for every run: the turbulence model, the battery's constants,
    the divergence limits and the sensors' parameters (:class:`CampaignPlantSettings`;
    the sensors are flown with ``sensing = "estimated"``); the start point, airspeed,
    mass, inertia and wind of a run are drawn or derived per run.
``[guidance]``
    :class:`guidance.settings.GuidanceSettings` but ``airspeed_mps`` and
    ``guidance_period_s``, which the campaign sets: each run flies at 13.5 m/s x its speed
    factor, and the SIL loop runs its guidance every 0.1 s. ``turn_rate_limit_dps`` is an
    upper bound (checked against ``bank_limit_deg`` at 13.5 m/s): a run at airspeed V turns
    at ``min(turn_rate_limit_dps, 0.9 g tan(bank_limit_deg) / V)``, keeping a 10 % bank
    margin (:func:`campaigns.sil.loop.guidance_settings_for`).
``[smpc]``
    :class:`smpc_autopilot.settings.SMPCSettings`, the offline design (the LQMPC takes its
    weights, horizon, boxes and limits). ``dt_s`` is ``[campaign] controller_dt_s``: written
    for completeness (the table is a whole design settings file for
    ``scripts/design_smpc.py --settings``), left out it follows ``controller_dt_s``, and a
    file whose ``dt_s`` differs is an error.
``[qp]``
    The online QP of the autopilot, SMPC or LQMPC (:class:`QPSettings`): the backend and
    the loops that try the soft QP before the linear-feedback fallback.

A table (or a key) left out keeps its defaults: the files written before a table existed
(``tests/reference/*/campaign.toml``) read back as the campaigns they were.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from aircraft.battery import BatteryParameters
from aircraft.model import PLANT_DT_S
from aircraft.plant import DivergenceLimits
from aircraft.sensors import SensorParameters
from campaigns.config import SettingsError, read_toml, settings_from_table, table_to_toml
from campaigns.qp_settings import LOOPS, LQMPC_QP, QPSettings
from guidance.laws import GUIDANCE_LAWS
from guidance.settings import GUIDANCE_PERIOD_S, GuidanceSettings
from smpc_autopilot.settings import SMPCSettings

__all__ = ["CONTROLLERS", "GUIDANCE_LAWS", "WIND_DRAWS", "CampaignSettings", "SettingsError",
           "CampaignPlantSettings", "QPSettings", "TABLES", "load_campaign",
           "LOG_DT_S", "LOOPS", "TURBULENCE_MODELS", "AUTOPILOTS", "LQMPC_QP", "SENSING",
           "DEFAULT_SENSING", "SENSING_BEFORE_THE_KEY"]

#: Controllers the SIL loop can fly, and their own sampling period in s (the default
#: ``controller_dt_s``): the SMPC of the paper runs at 0.1 s, the LQMPC needed 0.01 s.
CONTROLLERS: dict[str, float] = {"smpc": 0.1, "lqmpc": 0.01}

#: How a run's wind intensity is drawn: ``symmetric`` uniformly in +-``wind_max_mps`` (the
#: paper's), ``fixed`` at ``wind_max_mps`` along ``wind_to_deg`` in every run (the guidance
#: comparison's wind levels; :mod:`campaigns.montecarlo`).
WIND_DRAWS: tuple[str, ...] = ("symmetric", "fixed")
#: Where the SMPC's step runs: in Python, or on the simulated chip (processor-in-the-loop).
AUTOPILOTS: tuple[str, ...] = ("python", "pil")
#: What the autopilot reads: the true state, or the EKF's estimate from the sensor models.
SENSING: tuple[str, ...] = ("ideal", "estimated")
#: The default: the EKF's estimate (its 20-run campaigns met the targets, docs/sensors.md).
DEFAULT_SENSING = "estimated"
#: What a ``campaign.toml`` written before ``[campaign] sensing`` existed flew.
SENSING_BEFORE_THE_KEY = "ideal"

#: Sampling period of the flight log, s (10 Hz).
LOG_DT_S = 0.1

#: The tables of ``campaign.toml``, in file order.
TABLES: tuple[str, ...] = ("campaign", "plant", "guidance", "smpc", "qp")
#: JSBSim turbulence models a campaign may fly (``[plant] turbulence_model``).
TURBULENCE_MODELS: tuple[str, ...] = ("milspec", "tustin")
#: ``[guidance]`` fields the campaign sets itself, and why.
GUIDANCE_SET_PER_RUN: dict[str, str] = {
    "airspeed_mps": "set per run (13.5 m/s x the run's speed factor)",
    "guidance_period_s": f"the SIL loop's guidance period, {GUIDANCE_PERIOD_S} s",
}


@dataclass(frozen=True)
class CampaignPlantSettings:
    """The plant settings a campaign keeps for all its runs (``[plant]``).

    Attributes
    ----------
    turbulence_model : str
        JSBSim turbulence model flown when ``[campaign] turbulence_w20_mps > 0``:
        ``milspec`` (Dryden, MIL-F-8785C; the default) or ``tustin``
        (:data:`TURBULENCE_MODELS`).
    turbulence_severity : int
        Milspec probability-of-exceedance index 1..7 of the high-altitude model (above
        about 600 m; below, ``turbulence_w20_mps`` sets the intensity).
    battery : BatteryParameters
        The battery equation's constants (``[plant.battery]``, :mod:`aircraft.battery`).
    limits : DivergenceLimits
        Where a flight is declared diverged (``[plant.limits]``, :mod:`aircraft.plant`).
    sensors : SensorParameters
        Every sensor's parameters (``[plant.sensors.imu]``, ``.gps``, ``.barometer``,
        ``.airspeed``, ``.magnetometer``; :mod:`aircraft.sensors`), flown with
        ``[campaign] sensing = "estimated"``.
    """

    turbulence_model: str = "milspec"
    turbulence_severity: int = 3
    battery: BatteryParameters = field(default_factory=BatteryParameters)
    limits: DivergenceLimits = field(default_factory=DivergenceLimits)
    sensors: SensorParameters = field(default_factory=SensorParameters)

    def __post_init__(self) -> None:
        if self.turbulence_model not in TURBULENCE_MODELS:
            raise SettingsError(f"turbulence_model: expected one of "
                                f"{', '.join(TURBULENCE_MODELS)}, got {self.turbulence_model!r}")
        if isinstance(self.turbulence_severity, bool) or not isinstance(
                self.turbulence_severity, int) or not 1 <= self.turbulence_severity <= 7:
            raise SettingsError(f"turbulence_severity: expected an integer in 1..7, "
                                f"got {self.turbulence_severity!r}")
        if not isinstance(self.battery, BatteryParameters):
            raise SettingsError(f"battery: expected BatteryParameters, got {self.battery!r}")
        if not isinstance(self.limits, DivergenceLimits):
            raise SettingsError(f"limits: expected DivergenceLimits, got {self.limits!r}")
        if not isinstance(self.sensors, SensorParameters):
            raise SettingsError(f"sensors: expected SensorParameters, got {self.sensors!r}")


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
    plant : CampaignPlantSettings
        The ``[plant]`` table: turbulence model, battery, divergence limits.
    guidance_settings : GuidanceSettings
        The ``[guidance]`` table (``guidance`` is the law's name): the guidance of the
        nominal run, at 13.5 m/s; each run's is
        :func:`campaigns.sil.loop.guidance_settings_for` of it (module docstring).
    smpc : SMPCSettings
        The ``[smpc]`` table; its ``dt_s`` is always ``controller_dt_s`` (given without
        one, or with another, the record takes ``controller_dt_s``: the autopilot has one
        period; :func:`load_campaign` refuses a file whose two periods differ).
    qp : QPSettings
        The ``[qp]`` table: the online QP's backend and soft fallback.
    autopilot : str
        Where the SMPC's step runs (:data:`AUTOPILOTS`): ``python`` (the default) or
        ``pil``, the generated C on the simulated AVR (processor-in-the-loop,
        :mod:`smpc_autopilot.pil_autopilot`; the chip has no soft QP, so ``[qp]
        soft_fallback`` must be empty, and its trim schedule is the nominal one).
    sensing : str
        What the autopilot and the guidance read (:data:`SENSING`): ``estimated`` (the
        default: the navigation EKF on the sensor models, :mod:`campaigns.sil.sensing`) or
        ``ideal`` (the plant's true state, the paper's setting). A ``campaign.toml`` without
        the key reads as ``ideal``: it was written before the key, when every flight was.
    gps_outage_s : tuple of float
        ``(start, duration)``: no GPS fix in that window of simulated time (the filter dead
        reckons on the IMU, the airspeed and the heading); empty: none. Estimated sensing
        only.
    sensor_faults : tuple of str
        Faults of the estimated sensing (:mod:`campaigns.sil.sensor_faults`): ``"KIND AT
        [VALUE]"``, e.g. ``"airspeed_stuck 300"``, ``"gyro_bias 300 0.01"``.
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
    plant: CampaignPlantSettings = field(default_factory=CampaignPlantSettings)
    guidance_settings: GuidanceSettings = field(default_factory=GuidanceSettings)
    smpc: SMPCSettings = field(default_factory=SMPCSettings)
    qp: QPSettings = field(default_factory=QPSettings)
    autopilot: str = "python"
    sensing: str = DEFAULT_SENSING
    gps_outage_s: tuple[float, ...] = ()
    sensor_faults: tuple[str, ...] = ()

    def _check_sensing(self) -> None:
        from campaigns.sil.sensor_faults import parse_fault

        if self.sensing not in SENSING:
            raise SettingsError(f"sensing (--sensing): expected one of {', '.join(SENSING)}, "
                                f"got {self.sensing!r}")
        outage = tuple(self.gps_outage_s) if isinstance(self.gps_outage_s, list | tuple) \
            else None
        if outage is None or len(outage) not in (0, 2) or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and v >= 0
                for v in outage) or (outage and outage[1] <= 0):
            raise SettingsError(f"gps_outage_s: expected [] or [start, duration] in s with "
                                f"duration > 0, got {self.gps_outage_s!r}")
        if outage and self.sensing != "estimated":
            raise SettingsError("gps_outage_s: a GPS outage needs sensing = \"estimated\"")
        object.__setattr__(self, "gps_outage_s", tuple(float(v) for v in outage))
        faults = self.sensor_faults
        if not isinstance(faults, list | tuple) or not all(isinstance(f, str) for f in faults):
            raise SettingsError(f"sensor_faults: expected a list of strings such as "
                                f"\"airspeed_bias 300 2.0\", got {faults!r}")
        for fault in faults:
            try:
                parse_fault(fault)
            except ValueError as exc:
                raise SettingsError(f"sensor_faults: {exc}") from None
        if faults and self.sensing != "estimated":
            raise SettingsError("sensor_faults: sensor faults need sensing = \"estimated\"")
        object.__setattr__(self, "sensor_faults", tuple(faults))

    def _check_autopilot(self) -> None:
        if self.autopilot not in AUTOPILOTS:
            raise SettingsError(f"autopilot (--autopilot): expected one of "
                                f"{', '.join(AUTOPILOTS)}, got {self.autopilot!r}")
        if self.autopilot == "pil":
            if self.controller != "smpc":
                raise SettingsError(f"autopilot pil: the {self.controller} has no C for the "
                                    "chip (only the smpc has)")
            if self.qp.soft_fallback:
                raise SettingsError("autopilot pil: the chip has no soft QP; set [qp] "
                                    "soft_fallback = []")
            if self.known_mass_scale:
                raise SettingsError("autopilot pil: the chip's trim schedule is the nominal "
                                    "one; known_mass_scale needs the Python autopilot")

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
                "controller_dt_s (--controller-dt): expected a multiple of the plant step "
                f"0.01 s up to 1 s, got {self.controller_dt_s!r}"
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
                f"wind_max_mps (--wind-max): expected a speed in [0, 20] m/s, "
                f"got {self.wind_max_mps!r}")
        if not math.isfinite(self.wind_to_deg):
            raise SettingsError(f"wind_to_deg: expected degrees, got {self.wind_to_deg!r}")
        if not (math.isfinite(self.turbulence_w20_mps) and 0.0 <= self.turbulence_w20_mps <= 30.0):
            raise SettingsError(
                f"turbulence_w20_mps (--turbulence): expected W20 in [0, 30] m/s, "
                f"got {self.turbulence_w20_mps!r}")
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
                f"max_sim_time_s (--max-sim-time): expected seconds >= 0 (0: to mission end), "
                f"got {self.max_sim_time_s!r}"
            )
        for name, kind in (("plant", CampaignPlantSettings), ("guidance_settings",
                           GuidanceSettings), ("smpc", SMPCSettings), ("qp", QPSettings)):
            if not isinstance(getattr(self, name), kind):
                raise SettingsError(f"{name}: expected {kind.__name__}, "
                                    f"got {getattr(self, name)!r}")
        for key, why in GUIDANCE_SET_PER_RUN.items():
            if getattr(self.guidance_settings, key) != getattr(GuidanceSettings(), key):
                raise SettingsError(f"[guidance] {key}: {why}, not a campaign setting")
        if self.smpc.dt_s != self.controller_dt_s:
            object.__setattr__(self, "smpc", self.smpc.replace(dt_s=self.controller_dt_s))
        if self.controller == "lqmpc" and self.qp == QPSettings():
            object.__setattr__(self, "qp", LQMPC_QP)
        self._check_sensing()
        self._check_autopilot()

    # ------------------------------------------------------------------ TOML
    def to_toml(self) -> str:
        """The settings as a ``campaign.toml``: every table with every field (module
        docstring), read back equal by :func:`load_campaign`."""
        campaign = [f.name for f in dataclasses.fields(self) if f.name in _TABLE_FIELDS]
        return "\n".join([
            "# MH850 SIL campaign settings: rerun with",
            "#   python -m campaigns.run --config campaign.toml --out <dir>",
            table_to_toml("campaign", self, skip=tuple(campaign)),
            table_to_toml("plant", self.plant),
            "# the guidance of the nominal run (13.5 m/s): each run flies at 13.5 m/s x its",
            "# speed factor and turns at min(turn_rate_limit_dps, 0.9 g tan(bank_limit_deg) / V);",
            f"# {' and '.join(GUIDANCE_SET_PER_RUN)} are set by the campaign, not here",
            table_to_toml("guidance", self.guidance_settings,
                          skip=tuple(GUIDANCE_SET_PER_RUN)),
            "# the offline SMPC design (and the LQMPC's weights); dt_s = controller_dt_s",
            table_to_toml("smpc", self.smpc),
            "# the autopilot's online QP",
            table_to_toml("qp", self.qp),
        ])

    def flat(self) -> dict:
        """Every setting by its name in ``campaign.toml``: ``seed`` for ``[campaign]``,
        ``smpc.horizon_steps``, ``plant.battery.capacity_mah`` for the other tables."""
        out = {}

        def walk(prefix: str, obj) -> None:
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name)
                if dataclasses.is_dataclass(value):
                    walk(f"{prefix}{f.name}.", value)
                else:
                    out[prefix + f.name] = value

        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in _TABLE_FIELDS:
                walk(f"{_TABLE_FIELDS[f.name]}.", value)
            else:
                out[f.name] = value
        return out

    def resume_conflicts(self, previous: CampaignSettings) -> list[str]:
        """Settings (names of :meth:`flat`, every table) that differ from the campaign
        already in OUT (``runs`` may grow or shrink: run i has the same draw whatever the
        number of runs)."""
        mine, theirs = self.flat(), previous.flat()
        return [name for name in mine if name not in ("runs", "scenario")
                and mine[name] != theirs[name]]


#: The fields of :class:`CampaignSettings` that are tables of their own, by table name.
_TABLE_FIELDS: dict[str, str] = {"plant": "plant", "guidance_settings": "guidance",
                                 "smpc": "smpc", "qp": "qp"}


def load_campaign(path: str | Path) -> CampaignSettings:
    """The campaign of a ``campaign.toml`` (:meth:`CampaignSettings.to_toml`).

    ``[campaign]`` is required (with its ``scenario`` and ``mission_path``); a table or a
    key left out keeps its default; ``[smpc] dt_s``, if given, must equal
    ``[campaign] controller_dt_s``. Read by :func:`campaigns.config.settings_from_table`.

    Raises
    ------
    SettingsError
        One line naming the file, the table and the key (unknown table or key, wrong type,
        out of range, the two periods disagreeing).
    """
    data = read_toml(path)
    source = str(path)
    unknown = sorted(set(data) - set(TABLES))
    if unknown:
        raise SettingsError(f"{source}: unknown table or key {unknown[0]!r} "
                            f"(expected the tables {', '.join(f'[{t}]' for t in TABLES)})")
    if "campaign" not in data:
        raise SettingsError(f"{source}: missing table [campaign]")
    guidance = data.get("guidance", {})
    for key, why in GUIDANCE_SET_PER_RUN.items():
        if isinstance(guidance, dict) and key in guidance:
            raise SettingsError(f"{source}: [guidance] {key}: {why}, not a campaign setting")
    tables = {
        "plant": settings_from_table(CampaignPlantSettings, data.get("plant", {}),
                                     source=source, name="plant"),
        "guidance_settings": settings_from_table(
            GuidanceSettings, guidance, source=source, name="guidance"),
        "qp": settings_from_table(QPSettings, data.get("qp", {}), source=source, name="qp"),
    }
    smpc_table = data.get("smpc", {})
    tables["smpc"] = settings_from_table(SMPCSettings, smpc_table, source=source,
                                         name="smpc")
    campaign = data["campaign"]
    if isinstance(campaign, dict) and "sensing" not in campaign:
        campaign = {**campaign, "sensing": SENSING_BEFORE_THE_KEY}
    settings = settings_from_table(CampaignSettings, campaign, source=source,
                                   name="campaign", fixed=tables)
    if isinstance(smpc_table, dict) and "dt_s" in smpc_table and (
            tables["smpc"].dt_s != settings.controller_dt_s):
        raise SettingsError(f"{source}: [smpc] dt_s = {tables['smpc'].dt_s} s disagrees with "
                            f"[campaign] controller_dt_s = {settings.controller_dt_s} s (the "
                            "autopilot has one period)")
    return settings
