"""The `kit` script itself: its help, and the hint it gives when Python cannot make a venv."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_help_lists_the_two_commands_and_says_which_they_are():
    run = subprocess.run(["bash", str(ROOT / "kit")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    first, lab, test, *rest = run.stdout.splitlines()
    assert "two commands" in first
    assert lab.split()[:2] == ["./kit", "lab"] and test.split()[:2] == ["./kit", "test"]
    assert any(line.split()[:2] == ["./kit", "bench"] for line in rest)


def test_a_python_without_ensurepip_gets_the_apt_hint(tmp_path):
    """Debian's python3 has `venv` but not `ensurepip` until python3-venv is installed: `python -m
    venv` then fails half-way. kit must say what to install before it tries."""
    block = tmp_path / "block"
    block.mkdir()
    (block / "ensurepip.py").write_text("raise ImportError('No module named ensurepip')\n")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name in ("python3", "python3.10", "python3.11", "python3.12"):
        fake = bin_dir / name
        fake.write_text(f'#!/bin/sh\nPYTHONPATH="{block}" exec "{sys.executable}" "$@"\n')
        fake.chmod(0o755)
    # a copy of kit in a scratch folder: were the check to pass, it would build a venv there, not here
    checkout = tmp_path / "checkout"
    checkout.mkdir()
    shutil.copy(ROOT / "kit", checkout / "kit")
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "HOME": str(tmp_path)}
    run = subprocess.run(["bash", str(checkout / "kit"), "lab"], cwd=checkout, env=env,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 1, run.stderr
    assert "apt install python3-venv" in run.stderr
    assert not (checkout / ".venv").exists()
    # the same fake pythons with ensurepip back: the check passes (kit goes on to need pyproject.toml)
    for fake in bin_dir.iterdir():
        fake.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    run = subprocess.run(["bash", str(checkout / "kit"), "nothing"], cwd=checkout, env=env,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "python3-venv" not in run.stderr


def test_the_robot_floor_needs_a_python_3_10_and_kit_finds_pyenv_s(tmp_path):
    """`robot_python` (the robot-floor venv's interpreter): COLORLAB_PYTHON310, python3.10 on PATH,
    else pyenv's 3.10; nothing found, `./kit test` says it skips that run."""
    text = (ROOT / "kit").read_text()
    fn = text[text.index("robot_python() {"):text.index("\n}\n", text.index("robot_python() {")) + 3]
    probe = fn + 'robot_python || echo "none"\n'
    empty = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "PYENV_ROOT": str(tmp_path / "pyenv")}
    run = subprocess.run(["bash", "-c", probe], env=empty, capture_output=True, text=True, timeout=30)
    found = run.stdout.strip()
    if found != "none":                        # a system python3.10 on /usr/bin
        assert found.endswith("python3.10"), found
    else:
        assert "skipping the robot-floor run" in text and "no Python 3.10 here" in text
    three_ten = sorted(Path.home().glob(".pyenv/versions/3.10*/bin/python3.10"))
    if three_ten:
        env = dict(empty, PYENV_ROOT=str(Path.home() / ".pyenv"))
        run = subprocess.run(["bash", "-c", probe], env=env, capture_output=True, text=True, timeout=30)
        assert run.stdout.strip().endswith("python3.10"), run.stdout
    if found == "none" and sys.version_info[:2] != (3, 10):   # a Python that is not 3.10: refused
        wrong = dict(empty, COLORLAB_PYTHON310=sys.executable)
        run = subprocess.run(["bash", "-c", probe], env=wrong, capture_output=True, text=True, timeout=30)
        assert run.stdout.strip() == "none"
