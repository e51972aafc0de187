"""The online QP of one loop and its solver backends (one module per backend, as qpsolvers
keeps ``piqp_.py``, ``daqp_.py``), found through a registry."""

from .interface import UNCONSTRAINED_OPTIMAL, QPBackend, QPSolution
from .loop_qp import LoopQP, QPData
from .multiplier_bound import estimate_multiplier_bound
from .piqp_ import PIQP_EPS_ABS
from .registry import (available_backends, make_backend, register_backend,
                       registered_backend, unregister_backend)
from .soft import SoftLoopQP

__all__ = ["QPSolution", "QPData", "QPBackend", "LoopQP", "SoftLoopQP", "make_backend",
           "register_backend", "unregister_backend", "registered_backend",
           "available_backends", "estimate_multiplier_bound", "UNCONSTRAINED_OPTIMAL",
           "PIQP_EPS_ABS"]
