"""scripts/docs_results.py: generated blocks with command, seed and commit headers."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import docs_results

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "docs_results.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=120)


def _docs(tmp_path: Path) -> Path:
    docs = tmp_path / "docs"
    docs.mkdir()
    for name in ("results.md", "speed.md"):
        (docs / name).write_text(f"# {name}\n\nprose\n\n{docs_results.BEGIN}\nold\n"
                                 f"{docs_results.END}\n\nmore prose\n")
    return docs


def test_the_command_is_rebuilt_from_campaign_toml(tmp_path):
    folder = tmp_path / "ref"
    shutil.copytree(REPO / "tests" / "reference" / "paddy", folder,
                    ignore=shutil.ignore_patterns("runs"))
    command = docs_results.campaign_command(folder)
    assert command.startswith("python -m campaigns.run ")
    assert "--seed 7" in command and "--runs 2" in command


def test_the_speed_block_has_its_header_and_keeps_the_prose(tmp_path):
    docs = _docs(tmp_path)
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"plant": {"plant_over_bare": 1.1},
                                 "sil": {"scenario": "urban", "sim_time_s": 30.0,
                                         "real_time_factor": 400.0},
                                 "smpc": {"online": {"piqp": {"median_ms": 0.01,
                                                              "p99_ms": 1.2}}},
                                 "machine": {"cpu_count": 2, "python": "3.11.7"}}))
    out = _run("--benchmark", bench, "--docs", docs)
    assert out.returncode == 0, out.stderr
    text = (docs / "speed.md").read_text()
    assert text.startswith("# speed.md\n\nprose\n") and text.endswith("\n\nmore prose\n")
    assert "old" not in text and (docs / "results.md").read_text().count("old") == 1
    block = text[text.index(docs_results.BEGIN):text.index(docs_results.END)]
    headers = [line for line in block.splitlines() if line.startswith("> ")]
    assert len(headers) == 3
    assert "`python scripts/benchmark.py --scaling-runs 0 --json`" in headers[0]
    assert "seed 0" in headers[0]
    assert "commit:" in headers[1] and "docs_results.py --benchmark" in headers[2]
    assert "| `plant.plant_over_bare` |" in block and "| 1.1 |" in block
    assert "| `sil.real_time_factor` |" in block and "| 400 |" in block
    assert "not measured" in block  # figures the file does not hold are said so


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    docs = _docs(tmp_path)
    out = _run("--campaigns", tmp_path / "missing", "--docs", docs)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "campaign.toml" in out.stderr
    (docs / "speed.md").write_text("no markers\n")
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"machine": {}}))
    out = _run("--benchmark", bench, "--docs", docs)
    assert out.returncode == 2 and "expected one" in out.stderr
    assert _run("--docs", docs).returncode == 2


def test_the_benchmark_command_is_read_off_its_json():
    whole = {"plant": {"steps": 20000}, "smpc": {}, "machine": {},
             "sil": {"mission_completed": True,
                     "scaling": {"runs": 20, "sim_time_s_per_run": 60.0,
                                 "speedup_2_workers_each_pair": [1.8, 1.9, 1.7]}}}
    assert docs_results.benchmark_command(whole) == (
        "python scripts/benchmark.py --scaling-runs 20 --scaling-sim-time 60 "
        "--scaling-repeats 3 --json")
    one_core = {"plant": {"steps": 2000}, "machine": {},
                "sil": {"mission_completed": False, "sim_time_s": 60.0,
                        "scaling": {"skipped": "one core"}}}
    assert docs_results.benchmark_command(one_core) == (
        "taskset -c 0 python scripts/benchmark.py --only plant --only sil --steps 2000 "
        "--sil-sim-time 60 --json")
