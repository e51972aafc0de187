"""The README is a user's guide and the manual in ``docs/`` holds no lab notebook wording.

- ``README.md`` has at most 250 lines and the quick start's two commands, verbatim (the
  second is the one ``.ci/run`` runs);
- no page under ``docs/`` nor the README says "this stop", "previous stop" or "loaded host"
  (any case), nor carries a commit hash, except on a results header: a line that starts
  with ``> `` inside the block ``scripts/docs_results.py`` writes (between its
  ``BEGIN`` and ``END`` markers);
- every page ``mkdocs.yml`` lists in its ``nav`` exists.

A commit hash is a word of 7 to 40 hexadecimal digits with at least one letter a-f and
one digit (so plain numbers such as 20190611 and words such as "decade" are not).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from docs_results import BEGIN, END, HEADER_PREFIX

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
QUICK_START = (
    "python3.11 -m venv .venv && . .venv/bin/activate && pip install -e . && "
    "python -m campaigns.run landslide --runs 20",
    "python3.11 -m venv .venv && . .venv/bin/activate && pip install -e '.[test]' && "
    "python -m pytest -q",
)
FORBIDDEN = ("this stop", "previous stop", "loaded host")
HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b", re.IGNORECASE)


def pages() -> list[Path]:
    return [README] + sorted((ROOT / "docs").rglob("*.md"))


def hashes_outside_results_headers(text: str) -> list[tuple[int, str]]:
    """(line number, hash) of every commit hash not on a results header line."""
    found, inside = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith(BEGIN):
            inside = True
        elif line.startswith(END):
            inside = False
        elif inside and line.startswith(HEADER_PREFIX):
            continue
        found += [(number, match) for match in HASH.findall(line)]
    return found


def test_the_readme_is_short_and_has_the_quick_start():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    for command in QUICK_START:
        assert command in text.splitlines(), command


def test_ci_runs_the_readmes_test_command():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "pip install -e '.[test]' && python -m pytest -q" in ci
    assert "mkdocs build --strict" in ci


@pytest.mark.parametrize("page", pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_notebook_wording_nor_commit_hashes(page):
    text = page.read_text(encoding="utf-8")
    lower = text.lower()
    for phrase in FORBIDDEN:
        assert phrase not in lower, f"{page.name}: {phrase!r}"
    assert hashes_outside_results_headers(text) == [], page.name


def test_the_hash_rule_tells_headers_from_text():
    inside = f"{BEGIN}\n{HEADER_PREFIX}commit: 1088418cff49e450cce4179ec6e8477894c8e0a0\n{END}\n"
    assert hashes_outside_results_headers(inside) == []
    assert hashes_outside_results_headers("before commit 6e58932, 20190611 samples") == [
        (1, "6e58932")]
    stray = f"{BEGIN}\n| table | 6e58932 |\n{END}\n{HEADER_PREFIX}commit 6e58932\n"
    assert [n for n, _ in hashes_outside_results_headers(stray)] == [2, 4]


def nav_pages(config: str) -> list[str]:
    """The pages of ``mkdocs.yml``'s ``nav`` (``- Title: page.md`` or ``- page.md`` lines
    after ``nav:``), read without a YAML library (the test extra has none)."""
    section = config[config.index("\nnav:"):]
    return re.findall(r"^\s+-\s+(?:[^:\n]+:\s+)?([\w./-]+\.md)\s*$", section, re.MULTILINE)


def test_every_page_of_the_nav_exists():
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = nav_pages(config)
    assert {"index.md", "configuration.md", "design.md", "results.md", "speed.md",
            "notebook.md"} <= set(nav)
    docs_dir = re.search(r"^docs_dir:\s*(\S+)", config, re.MULTILINE)
    docs = ROOT / (docs_dir.group(1) if docs_dir else "docs")
    missing = [page for page in nav if not (docs / page).is_file()]
    assert missing == []


@pytest.mark.parametrize("name", ["results.md", "speed.md"])
def test_the_measured_pages_have_one_generated_block(name):
    text = (ROOT / "docs" / name).read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    assert text.index(BEGIN) < text.index(END)
