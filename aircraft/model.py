"""Load the MH850 JSBSim model from this repository into a fresh ``FGFDMExec``.

JSBSim cannot change mass or inertia through properties, so a run with scaled mass or
inertia loads a scaled copy of ``MH850/MH850.xml`` (mass-balance numbers only) from a
temporary folder; engines and systems still come from the repository.  The nominal model
is loaded from the repository directly.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import jsbsim

__all__ = ["AIRCRAFT_DIR", "MODEL_NAME", "ModelScales", "load_fdm", "PLANT_DT_S",
           "NOMINAL_AIRSPEED_MPS", "NOMINAL_ALTITUDE_M"]

AIRCRAFT_DIR = Path(__file__).resolve().parent
MODEL_NAME = "MH850"
MODEL_DIR = AIRCRAFT_DIR / MODEL_NAME
#: JSBSim integration step of the plant, s.
PLANT_DT_S = 0.01
#: The paper's operating point: trim airspeed, m/s, and altitude above home, m (every
#: mission starts at h0 = 100 m; the runs scale the airspeed by their speed factor).
NOMINAL_AIRSPEED_MPS = 13.5
NOMINAL_ALTITUDE_M = 100.0

# JSBSim prints a banner and notes on stdout for every new FGFDMExec unless silenced.
jsbsim.FGJSBBase().debug_lvl = 0


@dataclass(frozen=True)
class ModelScales:
    """Multiplicative factors on the nominal mass and on all moments of inertia.

    Attributes
    ----------
    mass_scale : float
        Factor on the total mass (0.8 kg nominal), in (0, 3].
    inertia_scale : float
        Factor on Jx, Jy, Jz and Jxz, in (0, 3].
    """

    mass_scale: float = 1.0
    inertia_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_scale", "inertia_scale"):
            value = getattr(self, name)
            if not (0.0 < value <= 3.0):
                raise ValueError(f"{name} must be in (0, 3], got {value!r}")

    @property
    def nominal(self) -> bool:
        return self.mass_scale == 1.0 and self.inertia_scale == 1.0


def _scaled_model_xml(scales: ModelScales) -> bytes:
    """The aircraft file with ``emptywt`` and the inertia entries multiplied."""
    tree = ET.parse(MODEL_DIR / f"{MODEL_NAME}.xml")
    balance = tree.getroot().find("mass_balance")
    for tag, factor in (
        ("emptywt", scales.mass_scale),
        ("ixx", scales.inertia_scale),
        ("iyy", scales.inertia_scale),
        ("izz", scales.inertia_scale),
        ("ixz", scales.inertia_scale),
    ):
        element = balance.find(tag)
        element.text = f" {float(element.text) * factor:.9g} "
    return ET.tostring(tree.getroot(), encoding="utf-8", xml_declaration=True)


def load_fdm(scales: ModelScales = ModelScales(), dt_s: float = PLANT_DT_S) -> jsbsim.FGFDMExec:
    """A fresh ``FGFDMExec`` with the MH850 loaded, output disabled, at ``dt_s``.

    Parameters
    ----------
    scales : ModelScales
        Mass and inertia factors; nominal loads the repository file itself.
    dt_s : float
        Integration step, 0.01 s by default (the paper's plant rate).
    """
    fdm = jsbsim.FGFDMExec(str(AIRCRAFT_DIR), None)
    fdm.set_debug_level(0)
    fdm.disable_output()  # no JSBout*.csv in the working directory
    # before load_model: FCS components take their integration step at load time
    fdm.set_dt(dt_s)
    fdm.set_engine_path(str(MODEL_DIR / "Engines"))
    fdm.set_systems_path(str(MODEL_DIR / "Systems"))
    if scales.nominal:
        fdm.set_aircraft_path(str(AIRCRAFT_DIR))
        ok = fdm.load_model(MODEL_NAME)
    else:
        with tempfile.TemporaryDirectory(prefix="mh850-") as tmp:
            model_dir = Path(tmp) / MODEL_NAME
            model_dir.mkdir()
            (model_dir / f"{MODEL_NAME}.xml").write_bytes(_scaled_model_xml(scales))
            # JSBSim looks for <system file=...> next to the aircraft file first.
            os.symlink(MODEL_DIR / "Systems", model_dir / "Systems")
            fdm.set_aircraft_path(tmp)
            ok = fdm.load_model(MODEL_NAME)
    if not ok:
        raise RuntimeError(f"JSBSim could not load the {MODEL_NAME} model from {MODEL_DIR}")
    return fdm
