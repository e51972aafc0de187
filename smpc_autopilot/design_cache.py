"""The design cache on disk: where it lives, what its key hashes, how a design is written
and read back.

A design is stored as ``<cache_dir>/<key>.npz``: every loop's arrays under
``<loop>.<name>``, the trim schedule's under ``trim_schedule.<name>``, and a JSON ``meta``
with the key, the settings, the records' ``info`` (:meth:`LoopDesignInfo.to_dict
<smpc_autopilot.loop_design.LoopDesignInfo.to_dict>`) and each loop's names and sizes. The
key (:func:`smpc_autopilot.design.design_smpc`) includes :func:`source_hash`, a hash of
every module of the offline design (:data:`OFFLINE_MODULES`), so that a change to any of
them recomputes the design.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .loop_design import DesignInfo, LoopDesign, LoopDesignInfo, SMPCDesign
from .settings import SMPCSettings
from .trim_schedule import TrimSchedule

__all__ = ["OFFLINE_MODULES", "DESIGN_ARRAYS", "default_cache_dir", "source_hash",
           "save_design", "load_design"]

#: The modules (file names in this package) whose source the cache key hashes: every one
#: that holds code of the offline design or of its records and cache.
OFFLINE_MODULES = ("settings.py", "uncertainty.py", "gain.py", "cost.py", "sampling.py",
                   "tightening.py", "reduction.py", "design.py", "trim_schedule.py",
                   "loop_design.py", "loop_problem.py", "constraint_rows.py", "feasibility.py",
                   "design_cache.py", "blocking.py")
#: The arrays of a :class:`LoopDesign` the cache stores.
DESIGN_ARRAYS = ("K", "P", "P_expected", "S", "G_v", "G_t", "G_x", "G_ax", "h", "v_lo", "v_hi",
                 "dx_domain", "x_trim", "u_trim", "u_min", "u_max", "state_box",
                 "spectral_radii", "A_grid", "B_grid", "lyap_vertex_max", "G_u")


def default_cache_dir() -> Path:
    """The per-user design cache: ``$MH850_CACHE_DIR`` if set, else
    ``$XDG_CACHE_HOME/mh850/smpc``, else ``~/.cache/mh850/smpc``."""
    explicit = os.environ.get("MH850_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mh850" / "smpc"


def source_hash() -> str:
    """SHA-256 of the names and sources of :data:`OFFLINE_MODULES`."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in OFFLINE_MODULES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()


def save_design(path: Path, design: SMPCDesign) -> None:
    """Write ``design`` to ``path`` atomically (a temporary file renamed)."""
    arrays = {}
    meta = {"key": design.key, "settings": design.settings.to_dict(),
            "info": design.info.to_dict()}
    for loop in (design.longitudinal, design.lateral):
        for name in DESIGN_ARRAYS:
            arrays[f"{loop.name}.{name}"] = np.asarray(getattr(loop, name))
        meta[loop.name] = {"states": list(loop.states), "inputs": list(loop.inputs),
                           "dt_s": loop.dt_s, "horizon_steps": loop.horizon_steps,
                           "info": loop.info.to_dict()}
    if design.trim_schedule is not None:
        arrays["trim_schedule.airspeed_mps"] = design.trim_schedule.airspeed_mps
        arrays["trim_schedule.x_long"] = design.trim_schedule.x_long
        arrays["trim_schedule.u_long"] = design.trim_schedule.u_long
    arrays["meta"] = np.array(json.dumps(meta))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez(tmp, **arrays)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load_design(path: Path, settings: SMPCSettings, key: str) -> SMPCDesign:
    """The design :func:`save_design` wrote to ``path`` (``cache_hit`` True)."""
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        loops = []
        for name in ("longitudinal", "lateral"):
            lm = meta[name]
            kw = {a: data[f"{name}.{a}"] for a in DESIGN_ARRAYS}
            loops.append(LoopDesign(name=name, states=tuple(lm["states"]),
                                    inputs=tuple(lm["inputs"]), dt_s=lm["dt_s"],
                                    horizon_steps=lm["horizon_steps"],
                                    info=LoopDesignInfo.from_dict(lm["info"]), **kw))
        schedule = None
        if "trim_schedule.airspeed_mps" in data:
            schedule = TrimSchedule(data["trim_schedule.airspeed_mps"],
                                    data["trim_schedule.x_long"], data["trim_schedule.u_long"])
    return SMPCDesign(settings=settings, longitudinal=loops[0], lateral=loops[1],
                      cache_path=path, cache_hit=True, key=key,
                      info=DesignInfo.from_dict(meta["info"]), trim_schedule=schedule)
