"""Packaging: every third-party module the code and tests import is a declared dependency."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _requirement_names(requirements: list[str]) -> set[str]:
    return {re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0].strip().lower().replace("_", "-") for r in requirements}


def _optional_imports(tree: ast.AST) -> set[ast.AST]:
    """Imports inside `try: ... except ImportError`: optional by design (e.g. the robot's SDK binding)."""
    optional: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            isinstance(h.type, ast.Name) and h.type.id in ("ImportError", "ModuleNotFoundError") for h in node.handlers
        ):
            optional.update(n for stmt in node.body for n in ast.walk(stmt))
    return optional


def _imported_top_level(paths: list[Path]) -> set[str]:
    names: set[str] = set()
    for path in paths:
        tree = ast.parse(path.read_text(), str(path))
        optional = _optional_imports(tree)
        for node in ast.walk(tree):
            if node in optional:
                continue
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def _third_party(modules: set[str]) -> dict[str, set[str]]:
    """{module: distributions providing it} for modules that are neither stdlib nor ours."""
    local = {"a1studio"} | {p.stem for p in (ROOT / "tests").glob("*.py")}
    providers = importlib.metadata.packages_distributions()
    out = {}
    for module in modules - local - set(sys.stdlib_module_names):
        out[module] = {d.lower().replace("_", "-") for d in providers.get(module, [module])}
    return out


def test_every_imported_package_is_declared():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    runtime = _requirement_names(project["dependencies"])
    test_extra = _requirement_names(project["optional-dependencies"]["test"])
    product = _third_party(_imported_top_level(list((ROOT / "a1studio").rglob("*.py"))))
    for module, dists in product.items():
        assert dists & runtime, f"a1studio imports {module!r} ({', '.join(dists)}): not in [project] dependencies"
    test_code = _third_party(_imported_top_level(list((ROOT / "tests").glob("*.py"))))
    for module, dists in test_code.items():
        assert dists & (runtime | test_extra), f"tests import {module!r} ({', '.join(dists)}): not declared"


def test_the_robot_side_of_the_link_imports_no_mujoco():
    """The bridge for the real A1 runs on the robot's computer, where MuJoCo need not be installed."""
    code = (
        "import sys, a1studio.link.bridge, a1studio.link.hardware, a1studio.link.safety, a1studio.sim_extras; "
        "print('mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
