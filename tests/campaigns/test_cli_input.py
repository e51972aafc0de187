"""Bad input to ``python -m campaigns.run``: one line on stderr, exit 2, nothing written."""

import subprocess
import sys

import pytest

from campaigns.run import main

pytestmark = pytest.mark.integration  # starts subprocesses


@pytest.mark.parametrize("argv,needle", [
    ([], "missing SCENARIO"),
    (["nowhere"], "expected one of landslide, paddy, urban"),
    (["missing.plan"], "no such mission file"),
    (["{plan}", "--runs", "0"], "runs"),
    (["{plan}", "--runs", "two"], "--runs"),
    (["{plan}", "--controller", "pid"], "--controller"),
    (["{plan}", "--guidance", "pid"], "--guidance"),
    (["{plan}", "--controller-dt", "0.015"], "controller-dt"),
    (["{plan}", "--uncertainty", "1.5"], "uncertainty"),
    (["{plan}", "--wind-max", "-1"], "wind-max"),
    (["{plan}", "--workers", "-2"], "--workers"),
    (["{plan}", "--max-sim-time", "-3"], "max-sim-time"),
    (["{plan}", "--seed", "-1"], "seed"),
    (["{plan}", "--frobnicate"], "unrecognized arguments"),
    (["{plan}", "--dask", "localhost"], "--dask"),
    (["{plan}", "--mavlink", "14550"], "--mavlink"),
    (["{plan}", "--mavlink", "udpout:127.0.0.1:14550", "--speedup", "0"], "--speedup"),
    (["{plan}", "--speedup", "4"], "give --mavlink"),
    (["{plan}", "--runs", "300", "--mavlink", "udpout:127.0.0.1:14550"], "at most 250 runs"),
    (["{plan}", "--runs", "3", "--mavlink", "udpin:0.0.0.0:65534"], "past 65535"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, needle):
    plan = tmp_path / "m.plan"
    plan.write_text("{}")
    out = tmp_path / "out"
    argv = [a.replace("{plan}", str(plan)) for a in argv] + ["--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("campaigns.run: error:"), err
    assert needle in err
    assert not out.exists()


def test_config_file_with_unknown_key(tmp_path, capsys):
    toml = tmp_path / "c.toml"
    toml.write_text('[campaign]\nscenario = "x"\nmission_path = "/m.plan"\ncolour = 1\n')
    assert main(["--config", str(toml), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'colour'" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_module_entry_point_exits_2_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "campaigns.run", "nowhere", "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()
