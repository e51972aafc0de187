"""scripts/switching_rpi.py: a gain's switching-model maximal RPI set in a widened box."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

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


@pytest.mark.parametrize("args, words", [
    (["--loop", "lateral", "--box-scale", "q=2"], "--box-scale"),
    (["--loop", "lateral", "--box-scale", "p=-1"], "positive"),
    (["--loop", "lateral", "--max-steps", "0"], "--max-steps"),
    (["--loop", "sideways"], "--loop"),
    (["--loop", "lateral", "--gain-json", "{missing}"], "cannot read"),
    (["--loop", "lateral", "--gain-json", "{nokey}"], "best_K"),
    (["--loop", "lateral", "--gain-json", "{shape}", "--max-steps", "1"], "needs"),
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
