import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "design_smpc.py"


def run(*args, cwd):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


@pytest.mark.parametrize("args,word", [
    (("--epsilon", "1.5"), "epsilon"), (("--epsilon", "0"), "epsilon"),
    (("--horizon", "0"), "horizon_steps"), (("--horizon", "x"), "horizon"),
    (("--delta", "-1"), "delta"), (("--reduction", "magic"), "reduction"),
    (("--search-gain", "-1"), "search-gain"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, word):
    r = run(*args, "--cache-dir", str(tmp_path / "c"), cwd=tmp_path)
    assert r.returncode == 2 and word in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "c").exists()


def test_q_not_positive_definite_from_toml(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[smpc]\nq_long_diag = [1.0, 0.0, 1.0, 1.0, 1.0]\n")
    r = run("--settings", str(p), cwd=tmp_path)
    assert r.returncode == 2 and "positive definite" in r.stderr


def test_json_record_and_cache_hit(tmp_path):
    args = ("--horizon", "3", "--samples", "300", "--cache-dir", str(tmp_path / "c"), "--json")
    r1 = run(*args, cwd=tmp_path)
    assert r1.returncode == 0, r1.stderr
    d1 = json.loads(r1.stdout)
    for loop in ("longitudinal", "lateral"):
        rec = d1[loop]
        for key in ("samples_per_constraint", "constraints_sampled", "constraints_after_reduction",
                    "design_time_s", "K", "spectral_radius_max"):
            assert key in rec
        assert rec["samples_per_constraint"] == 300 and rec["spectral_radius_max"] < 1
        assert rec["constraints_after_reduction"] < rec["constraints_sampled"]
    assert len(d1["longitudinal"]["K"]) == 2 and len(d1["longitudinal"]["K"][0]) == 5
    assert not d1["cache_hit"] and Path(d1["cache"]).exists()
    r2 = run(*args, cwd=tmp_path)
    d2 = json.loads(r2.stdout)
    assert d2["cache_hit"] and d2["cache"] == d1["cache"]
    # read, not recomputed: the same design to the bit
    assert d2["longitudinal"]["K"] == d1["longitudinal"]["K"]


def test_gain_search_never_reports_worse_than_the_design_gain(small_design):
    """``--search-gain``: the search starts at the design's K, so its best reach is at most
    that K's, and the best K is a gain of the loop's shape."""
    import design_smpc

    found = design_smpc._gain_search(small_design.lateral, 1, max_iterations=60)
    assert found["best_reach"] <= found["reach_of_design_K"]
    assert len(found["best_K"]) == 1 and len(found["best_K"][0]) == 4


def test_gain_search_checks_the_switching_invariant_set_when_the_reach_fits():
    """A scalar family x+ = a x + u + w, a in {0.8, 1.0}: the search reaches 0.1 / 0.9 of
    the box, and with K = -0.9 the maximal RPI set under switching is the interval
    |x| <= 1 itself, nonempty."""
    from types import SimpleNamespace

    import numpy as np

    import design_smpc

    loop = SimpleNamespace(A_grid=np.array([[[0.8]], [[1.0]]]), B_grid=np.ones((2, 1, 1)),
                           K=np.array([[-0.3]]), info={"noise_halfwidth_used": [0.1]},
                           state_box=np.array([1.0]), u_min=np.array([-10.0]),
                           u_max=np.array([10.0]), u_trim=np.array([0.0]))
    found = design_smpc._gain_search(loop, 2)
    assert found["best_reach"] == pytest.approx(0.1 / 0.9, rel=1e-3)
    assert found["maximal_rpi_with_best_K"] == {"converged": True, "empty": False,
                                                "steps": found["maximal_rpi_with_best_K"]["steps"]}
