"""Shared fixtures; plain helpers live in helpers.py."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "robot" / "color_follower"


def _colcon_build(tmp_path_factory, *extra: str) -> Path:
    ws = tmp_path_factory.mktemp("ws")
    (ws / "src").mkdir()
    (ws / "src" / "color_follower").symlink_to(PKG)
    colcon = Path(sys.executable).parent / "colcon"
    if not colcon.exists():
        pytest.skip("colcon is not installed in this environment")
    run = subprocess.run([str(colcon), "build", "--event-handlers", "console_cohesion-", *extra],
                         cwd=ws, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    return ws


@pytest.fixture(scope="session")
def workspace(tmp_path_factory):
    """A scratch colcon workspace with the package linked into src/, as the README says."""
    return _colcon_build(tmp_path_factory)


@pytest.fixture(scope="session")
def symlink_workspace(tmp_path_factory):
    """The same, built with --symlink-install, as the README tells instructors on the robot."""
    return _colcon_build(tmp_path_factory, "--symlink-install")


