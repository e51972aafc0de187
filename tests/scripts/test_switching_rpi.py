"""scripts/switching_rpi.py: a gain's switching-model maximal RPI set in a widened box."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "switching_rpi.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def test_the_design_gain_one_step_in_and_a_given_gain_in_a_widened_box(tmp_path):
    out = _run("--loop", "lateral", "--max-steps", "1", "--json")
    assert out.returncode == 0, out.stderr
    design = json.loads(out.stdout)
    # the design's lateral K cannot hold the noise inside the box even per fixed model
    assert design["fixed_model_reach"] > 1.0 and design["gain"] == "design"
    assert not design["converged"] and design["steps"] == 1 and design["rows"] > 8
    # the same K handed in as a gain search's best, with p widened: the reach only shrinks
    gain = tmp_path / "gain.json"
    gain.write_text(json.dumps({"lateral": {"terminal_rpi": {"gain_search": {
        "best_K": design["K"]}}}}))
    out = _run("--loop", "lateral", "--gain-json", gain, "--box-scale", "p=2",
               "--max-steps", "1", "--json")
    assert out.returncode == 0, out.stderr
    widened = json.loads(out.stdout)
    assert widened["box"]["p"] == pytest.approx(2 * design["box"]["p"])
    assert widened["box"]["v"] == design["box"]["v"]
    assert widened["fixed_model_reach"] <= design["fixed_model_reach"]


def test_the_ellipsoid_certificate_of_the_lateral_loop():
    """With K designed by the LMI, a robustly invariant ellipsoid exists once the lateral
    box is widened (a sufficient certificate: sampled on its surface it holds); with the
    design's own K none fits the aileron's margin at any widening; widening only p and r,
    a state kept at its box must hold too."""
    out = _run("--loop", "lateral", "--ellipsoid", "--lmi-gain", "--json")
    assert out.returncode == 0, out.stderr
    lmi = json.loads(out.stdout)
    assert lmi["found"] and lmi["gain"] == "LMI" and lmi["widened"] == ["v", "p", "r", "phi"]
    assert lmi["scale"] > 1.0                      # not within Table III's box
    assert lmi["sampled_violation"] <= 1e-6 and lmi["lmi_min_eigenvalue"] >= 0.0
    assert max(lmi["half_width_over_box"].values()) == pytest.approx(lmi["scale"], rel=1e-4)
    out = _run("--loop", "lateral", "--ellipsoid", "--json")
    assert out.returncode == 0, out.stderr
    design = json.loads(out.stdout)
    assert not design["found"] and design["scale"] is None and design["gain"] == "design"
    assert design["fixed_model_reach"] > 1.0
    out = _run("--loop", "lateral", "--ellipsoid", "--lmi-gain", "--widen", "p,r")
    assert out.returncode == 0, out.stderr
    assert "lateral, LMI K" in out.stdout and "p, r" in out.stdout


@pytest.mark.parametrize("args, words", [
    (["--loop", "lateral", "--box-scale", "q=2"], "--box-scale"),
    (["--loop", "lateral", "--box-scale", "p=-1"], "positive"),
    (["--loop", "lateral", "--max-steps", "0"], "--max-steps"),
    (["--loop", "sideways"], "--loop"),
    (["--loop", "lateral", "--gain-json", "{missing}"], "cannot read"),
    (["--loop", "lateral", "--gain-json", "{nokey}"], "best_K"),
    (["--loop", "lateral", "--gain-json", "{shape}", "--max-steps", "1"], "needs"),
    (["--loop", "lateral", "--lmi-gain"], "--ellipsoid"),
    (["--loop", "lateral", "--widen", "p"], "--ellipsoid"),
    (["--loop", "lateral", "--ellipsoid", "--widen", "q"], "--widen"),
    (["--loop", "lateral", "--ellipsoid", "--max-steps", "3"], "--max-steps"),
    (["--loop", "lateral", "--ellipsoid", "--lmi-gain", "--gain-json", "{nokey}"],
     "--gain-json"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words):
    (tmp_path / "nokey.json").write_text("{}")
    (tmp_path / "shape.json").write_text(json.dumps(
        {"lateral": {"terminal_rpi": {"gain_search": {"best_K": [[1.0, 2.0]]}}}}))
    args = [a.format(missing=tmp_path / "none.json", nokey=tmp_path / "nokey.json",
                     shape=tmp_path / "shape.json") for a in args]
    out = _run(*args)
    assert out.returncode == 2, out.stderr
    assert out.stdout == "" and len(out.stderr.strip().splitlines()) == 1
    assert words in out.stderr and "Traceback" not in out.stderr
