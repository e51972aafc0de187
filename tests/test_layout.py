"""The tree's layering, read from the source: imports run one way and never in a circle.

``aircraft`` <- ``guidance``, ``smpc_autopilot`` <- ``campaigns``: a package never imports
one that sits above it, whether at module level or inside a function; inside the packages
no module imports, directly or through others, itself (module-level imports only, as Python
executes them at import time).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("aircraft", "guidance", "smpc_autopilot", "campaigns")
#: What each package may import of the project (itself always).
ALLOWED = {"aircraft": set(), "guidance": {"aircraft"}, "smpc_autopilot": {"aircraft"},
           "campaigns": {"aircraft", "guidance", "smpc_autopilot"}}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, module_level_only: bool, modules: frozenset = frozenset()) -> set[str]:
    """Project modules ``path`` imports (relative imports resolved). ``from pkg import sub``
    counts as an import of ``pkg.sub`` when that is one of ``modules``, else of ``pkg``."""
    tree = ast.parse(path.read_text())
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    nodes = tree.body if module_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1] + ([base] if base
                                                                            else []))
            subs = {f"{base}.{alias.name}" for alias in node.names} & modules
            found |= subs if subs else {base}
    return {name for name in found if name.split(".")[0] in PACKAGES}


def sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def test_the_packages_exist_and_have_modules():
    names = {module_name(p) for p in sources()}
    for pkg in PACKAGES:
        assert pkg in names
    assert {"campaigns.sil.loop", "campaigns.compare.cli", "campaigns.experiments.guarantee",
            "campaigns.telemetry.link", "campaigns.cli"} <= names


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_package_imports_one_above_it(path):
    own = module_name(path).split(".")[0]
    above = {name for name in imports(path, module_level_only=False)
             if name.split(".")[0] not in ALLOWED[own] | {own}}
    assert not above, f"{path.relative_to(ROOT)} imports {sorted(above)}"


def test_no_import_cycle():
    modules = {module_name(p): p for p in sources()}
    names = frozenset(modules)
    graph = {name: {m for m in imports(path, True, names) if m in modules} - {name}
             for name, path in modules.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(name: str) -> None:
        state[name] = 1
        stack.append(name)
        for nxt in sorted(graph[name]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)
