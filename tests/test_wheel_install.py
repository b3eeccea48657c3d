"""A normal install works: build the wheel, install it into a fresh virtual environment, and run it from a
folder outside the checkout (the model, presets and panel specs must come with the package)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _run(argv: list[str], cwd: Path, timeout_s: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout_s)


@pytest.mark.slow
def test_the_wheel_installs_into_a_fresh_venv_and_runs_outside_the_checkout(tmp_path):
    source = tmp_path / "source"  # a copy: setuptools writes build/ and *.egg-info next to the sources
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "build", "dist", "*.egg-info", "__pycache__", "out", "artifacts"
        ),
    )
    built = _run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path / "dist"), str(source)], tmp_path
    )
    assert built.returncode == 0, built.stderr
    wheel = next((tmp_path / "dist").glob("a1studio-*.whl"))
    venv = tmp_path / "venv"
    assert _run([sys.executable, "-m", "venv", str(venv)], tmp_path).returncode == 0
    installed = _run([str(venv / "bin" / "pip"), "install", "-q", str(wheel)], tmp_path)
    assert installed.returncode == 0, installed.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = _run([str(venv / "bin" / "python"), "-c", "import a1studio; print(a1studio.__file__)"], elsewhere)
    assert str(venv) in where.stdout and str(ROOT) not in where.stdout, where.stdout  # not the checkout
    scenario = _run(
        [str(venv / "bin" / "a1studio"), "scenario", "--duration", "1", "--world", "realistic", "--json"], elsewhere
    )  # the world files come with the package too
    assert scenario.returncode == 0, scenario.stderr
    result = json.loads(scenario.stdout)
    assert result["fell"] is False and result["simulated_s"] == 1.0
    serve = _run([str(venv / "bin" / "a1studio"), "serve", "--help"], elsewhere)
    assert serve.returncode == 0 and "--preset" in serve.stdout, serve.stderr
