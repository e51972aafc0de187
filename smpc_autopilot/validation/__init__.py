"""Closed-loop checks of a loop design on its own linear models (no JSBSim): one long
trajectory of one loop (:func:`simulate_loop`) and the guarantee check of both loops
(:func:`linear_monte_carlo`, ``python scripts/validate_smpc.py``), with exact binomial bounds."""

from .binomial import clopper_pearson, clopper_pearson_upper
from .closed_loop import ClosedLoopResult, ClosedLoopSettings, simulate_loop
from .linear_check import linear_monte_carlo
from .notes import linear_check_notes
from .linear_check_settings import PREMISES, LinearCheckError, LinearCheckSettings
from .linear_plant import deviation_names, grid_points_per_axis, model_at

__all__ = ["ClosedLoopResult", "ClosedLoopSettings", "simulate_loop", "clopper_pearson",
           "clopper_pearson_upper", "model_at", "grid_points_per_axis", "deviation_names",
           "PREMISES", "LinearCheckSettings", "LinearCheckError", "linear_monte_carlo",
           "linear_check_notes"]
