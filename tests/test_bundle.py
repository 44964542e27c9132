"""The student bundle (`colorlab bundle`): everything a student needs, nothing they must not see.

Built with the real nbgrader release, opened as a zip, searched for every marker and every line
of the masters' solutions and hidden tests; then a student's `grade check` runs from inside it.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from helpers import master_lines

from colorlab.tools import bundle
from colorlab.tools.lessons import lesson_notebooks

ROOT = Path(__file__).resolve().parents[1]
RELEASED = ["ex1_hsv_masks", "ex4_control"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    pytest.importorskip("nbgrader")
    out = tmp_path_factory.mktemp("b") / "colorlab-student"
    run = subprocess.run(
        [sys.executable, "-m", "colorlab.tools.cli", "bundle", str(out), "--assignments", ",".join(RELEASED)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    return out, out.with_suffix(".zip")


def test_bundle_has_what_a_student_needs(built):
    out, zpath = built
    names = set(zipfile.ZipFile(zpath).namelist())
    top = "colorlab-student/"
    for nb in lesson_notebooks("en"):
        assert f"{top}lessons/en/{nb.name}" in names
    for a in RELEASED:
        assert any(n.startswith(f"{top}assignments/{a}/") and n.endswith(".ipynb") for n in names)
    assert not any(n.startswith(f"{top}assignments/ex5_follower") for n in names)  # not released
    for mod in ("__init__.py", "color.py", "classroom/checkwork.py", "world/scene.py", "tools/cli.py"):
        assert f"{top}colorlab/{mod}" in names
    assert f"{top}sample_images/annotations.json" in names
    assert f"{top}pyproject.toml" in names
    # lessons go out without outputs
    for nb in (out / "lessons" / "en").glob("*.ipynb"):
        cells = json.loads(nb.read_text())["cells"]
        assert all(c.get("outputs", []) == [] for c in cells if c["cell_type"] == "code")


def test_bundle_leaks_nothing(built):
    out, zpath = built
    z = zipfile.ZipFile(zpath)
    every = RELEASED + ["ex2_morphology", "ex3_contours", "ex5_follower"]
    hidden = [line for a in every for line in master_lines("HIDDEN TESTS", a)]
    solutions = [line for a in every for line in master_lines("SOLUTION", a)]
    # (since issue 12 most hidden checks live in the grader, grading/colorlab_grading/, which the
    # bundle leaves out whole; the masters keep a few hidden lines)
    assert hidden and len(solutions) > 10
    for name in z.namelist():
        parts = Path(name).parts
        assert not {"exercises", "grading", "colorlab_grading", "tests", "robot"} & set(parts), name
        assert not any(p.startswith("gradebook") for p in parts), name
        text = z.read(name).decode("utf-8", "replace")
        for word in ("BEGIN SOLUTION", "END SOLUTION", "BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "gradebook"):
            assert word.lower() not in text.lower(), (name, word)
        for line in hidden:  # hidden tests: nowhere
            assert line not in text, (name, line)
        if "/assignments/" in name:  # solutions: not in what students fill in
            for line in solutions:  # (the library itself is the reference:
                assert line not in text, (name, line)  # its lines may match a solution's)
        # the grader's name appears only where colorlab names it (a lazy import, an old path,
        # a docstring); none of the grader's code is here
        if "colorlab_grading" in text:
            assert name.endswith(
                ("colorlab/_compat.py", "colorlab/tools/cli.py", "colorlab/tools/__init__.py")
            ), name
            assert "def autograde" not in text and "Gradebook(" not in text
    assert bundle.check_forbidden(out) == []


def test_check_forbidden_catches_a_leak(built, tmp_path):
    out, _ = built
    leaky = tmp_path / "leaky"
    (leaky / "assignments" / "x").mkdir(parents=True)
    (leaky / "assignments" / "x" / "a.ipynb").write_text('{"source": "### BEGIN HIDDEN TESTS"}')
    (leaky / "gradebook.db").write_text("")
    problems = bundle.check_forbidden(leaky)
    assert any("a.ipynb" in p and "HIDDEN" in p for p in problems)
    assert any("gradebook.db" in p for p in problems)


def test_a_student_checks_work_from_the_bundle(built):
    out, _ = built
    code = (
        "import sys; sys.path.insert(0, '.'); import colorlab\n"
        "assert colorlab.__file__.startswith(sys.argv[1])\n"
        "from colorlab.tools import cli\n"
        "sys.exit(cli.main(['grade', 'check', 'assignments/ex4_control/control.ipynb']))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code, str(out)], cwd=out, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 1, run.stdout + run.stderr  # the released stub fails its tests
    assert "visible tests: 0 of 4 passed (0 of 5 points" in run.stdout, run.stdout
