"""The layers of pyproject.toml's import-linter contract hold: every import, lazy ones included, points down."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_import_points_down_the_layers():
    command = shutil.which("lint-imports")
    if command is None:
        pytest.fail("lint-imports is not installed: install the test extra (pip install -e '.[test]')")
    result = subprocess.run([command, "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "1 kept, 0 broken" in result.stdout


def test_the_contract_catches_an_upward_import(tmp_path):
    """The same contract on a copy of the package with one upward import (robots -> sim) is broken."""
    package = tmp_path / "synergrasp"
    shutil.copytree(ROOT / "src" / "synergrasp", package, ignore=shutil.ignore_patterns("__pycache__", "models"))
    (package / "robots" / "upward.py").write_text("from synergrasp.sim import validate  # noqa: F401\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    result = subprocess.run([shutil.which("lint-imports") or "lint-imports", "--no-cache"], cwd=tmp_path,
                            capture_output=True, text=True, env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert result.returncode != 0
    assert "synergrasp.robots.upward -> synergrasp.sim.validate" in result.stdout
