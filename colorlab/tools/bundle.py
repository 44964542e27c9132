"""The student bundle: what to hand a class instead of this repository.

Lessons (every language present), the released assignments (nbgrader's student versions: no
solutions, no hidden tests), the colorlab library and the sample images, with a pyproject that
installs colorlab alone. Left out: exercises/ (the masters), grading/ (the grader, its config,
gradebook and submissions), tests/, robot/, benchmarks/. `check_forbidden` proves it.
"""

from __future__ import annotations

import re
import shutil
import zipfile
from pathlib import Path

from .lessons import languages_present, lesson_notebooks

__all__ = ["FORBIDDEN", "build", "check_forbidden"]

ROOT = Path(__file__).resolve().parents[2]

# Text that exists only in the instructor's masters or the grader.
FORBIDDEN = ("BEGIN SOLUTION", "END SOLUTION", "BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "gradebook")
# colorlab names its grader in three places (a lazy import in the CLI, an old import path, a
# docstring); the bundle carries those names, never the grader itself.
GRADER = "colorlab_grading"

PYPROJECT = """\
[build-system]
requires = ["setuptools>=77"]
build-backend = "setuptools.build_meta"

[project]
name = "colorlab"
version = "{version}"
description = "colorlab for students: lessons, released assignments, the library"
requires-python = ">=3.10"
dependencies = ["numpy>=1.21", "opencv-python-headless>=4.5.4"]

[project.optional-dependencies]
lab = {lab}

[tool.setuptools]
packages = ["colorlab", "colorlab.world", "colorlab.classroom", "colorlab.tools"]
"""

README = """\
colorlab for students
=====================

    python3 -m venv .venv
    .venv/bin/pip install -c constraints.txt ".[lab]"
    .venv/bin/jupyter lab

lessons/<language>/   the lessons, in teaching order
assignments/<name>/   the exercises to hand in (your instructor says how)
sample_images/        the pictures the lessons use
"""


def _strip_outputs(src: Path, dest: Path) -> None:
    import json

    nb = json.loads(src.read_text(encoding="utf-8"))
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "code":
            cell["outputs"], cell["execution_count"] = [], None
    dest.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


def _lab_extra() -> str:
    text = (ROOT / "pyproject.toml").read_text()
    m = re.search(r"^lab = (\[.*?\])", text, re.M | re.S)      # one line or several
    if not m:
        raise ValueError("pyproject.toml has no 'lab' extra to give the bundle")
    return m.group(1)


def build(out: str | Path, release: str | Path | None, notebooks: Path = ROOT / "notebooks") -> Path:
    """Write the bundle folder `out` and `out`.zip; `release` is nbgrader's release/ folder
    (from `colorlab grade release`), or None for lessons only. Returns the zip's path."""
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    (out / "lessons").mkdir(parents=True)
    for lang in languages_present(notebooks):
        (out / "lessons" / lang).mkdir()
        for nb in lesson_notebooks(lang, notebooks):
            _strip_outputs(nb, out / "lessons" / lang / nb.name)
    if release is not None:
        for assignment in sorted(p for p in Path(release).iterdir() if p.is_dir()):
            shutil.copytree(
                assignment,
                out / "assignments" / assignment.name,
                ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"),
            )
    # the library, less this builder (an instructor's tool, and it names the markers it looks for)
    shutil.copytree(
        ROOT / "colorlab",
        out / "colorlab",
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "bundle.py"),
    )
    shutil.copytree(
        ROOT / "sample_images", out / "sample_images", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    version = re.search(r'^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M).group(1)
    (out / "pyproject.toml").write_text(PYPROJECT.format(version=version, lab=_lab_extra()))
    shutil.copy(ROOT / "requirements" / "constraints.txt", out / "constraints.txt")
    (out / "README.txt").write_text(README)
    problems = check_forbidden(out)
    if problems:
        raise RuntimeError("the bundle would leak: " + "; ".join(problems))
    zpath = out.with_suffix(".zip")
    with zipfile.ZipFile(zpath, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(out.rglob("*")):
            if f.is_file():
                z.write(f, Path(out.name) / f.relative_to(out))
    return zpath


def check_forbidden(folder: str | Path) -> list[str]:
    """Every file of the bundle that holds a master's, the grader's or the gradebook's content."""
    problems = []
    for f in sorted(Path(folder).rglob("*")):
        rel = f.relative_to(folder)
        if any(
            part in ("exercises", "grading", GRADER) or part.startswith("gradebook") for part in rel.parts
        ):
            problems.append(f"{rel}: not for students")
            continue
        if not f.is_file():
            continue
        text = f.read_bytes().decode("utf-8", "replace")
        for word in FORBIDDEN:
            if word.lower() in text.lower():
                problems.append(f"{rel}: contains {word!r}")
    return problems
