"""'Check my work' as a student meets it: the saved file is checked, unsaved work is refused with
the reason, failures come with a hint in the notebook's language, and nothing red on stderr."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

from colorlab.classroom import checkwork, hints
from colorlab.tools import i18n

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "exercises" / "ex4_control" / "control.ipynb"


def _student_copy(tmp_path: Path, lang: str = "en", solved: bool = False) -> Path:
    """The exercise as a student has it: solution cells replaced by nbgrader's stub (or solved)."""
    nb = i18n.read_nb(MASTER)
    for c in nb["cells"]:
        if c.get("metadata", {}).get("nbgrader", {}).get("solution") and not solved:
            src = re.sub(r"    ### BEGIN SOLUTION\n.*?    ### END SOLUTION", "    # YOUR CODE HERE\n"
                         "    raise NotImplementedError()", i18n.source_of(c), flags=re.S)
            c["source"] = src.splitlines(keepends=True)
    if lang == "ko":
        nb = i18n.translate(nb, i18n.exercise_catalog("ko", "ex4_control", "control"), "ko")
    path = tmp_path / "control.ipynb"
    i18n.write_nb(nb, path)
    return path


def _solution_source(path: Path) -> str:
    nb = nbformat.read(path, as_version=4)
    return next(c.source for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution"))


def test_unsaved_work_is_refused_and_named(tmp_path, capsys):
    path = _student_copy(tmp_path)
    ran = i18n.source_of(next(c for c in i18n.read_nb(MASTER)["cells"]
                              if c.get("metadata", {}).get("nbgrader", {}).get("solution")))
    assert checkwork.unsaved_functions(path, [ran]) == ["my_steer", "my_drive"]
    assert checkwork.check_my_work(path, history=["x = 1", ran]) is None
    out = capsys.readouterr().out
    assert "NOT CHECKED" in out and "my_steer" in out and "Save the notebook" in out


def test_unsaved_work_is_refused_in_korean_for_a_korean_notebook(tmp_path, capsys):
    path = _student_copy(tmp_path, "ko")
    assert checkwork.check_my_work(path, history=["def my_steer(e, g, t, m):\n    return 0.0\n"]) is None
    out = capsys.readouterr().out
    assert "확인하지 않았습니다" in out and "my_steer" in out and "저장" in out


def test_saved_work_is_checked_and_the_stub_gets_a_plain_hint(tmp_path, capsys):
    path = _student_copy(tmp_path, "ko")
    same = _solution_source(path)
    results = checkwork.check_my_work(path, history=[same])          # ran what is saved: checked
    out = capsys.readouterr().out
    assert results is not None and not any(r.passed for r in results)
    assert "NotImplementedError" in out and "도움말: 아직 함수를 작성하지 않았습니다" in out
    assert "공개 테스트 4개 중 0개 통과" in out


def test_a_solved_notebook_passes(tmp_path, capsys):
    path = _student_copy(tmp_path, solved=True)
    results = checkwork.check_my_work(path, history=[])
    assert results and all(r.passed for r in results), capsys.readouterr().out
    assert "4 of 4 passed (5 of 5 points" in capsys.readouterr().out


def test_check_my_work_in_a_kernel_writes_nothing_to_stderr(tmp_path):
    """Inside JupyterLab the check runs a second kernel; its start-up warnings must stay hidden."""
    _student_copy(tmp_path, solved=True)
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("from colorlab.classroom.checkwork import check_my_work\n"
                                          "check_my_work('control.ipynb')")]     # as the exercise's cell
    NotebookClient(nb, timeout=240, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = nb.cells[0].outputs
    assert not [o for o in outputs if o.get("name") == "stderr" or o.get("output_type") == "error"], outputs
    assert "4 of 4 passed" in "".join(o.get("text", "") for o in outputs)
    assert not [o for o in outputs if o.get("output_type") in ("execute_result", "display_data")], \
        "an Out[] (the list of CellResult) under the summary"


def test_a_korean_failure_reads_korean_with_the_korean_menu_path_and_particles(tmp_path, capsys):
    path = _student_copy(tmp_path, "ko")
    nb = nbformat.read(path, as_version=4)
    for c in nb.cells:                      # a my_steer that never turns: a wrong value, not a stub
        if c.metadata.get("nbgrader", {}).get("solution"):
            c.source = c.source.replace("raise NotImplementedError()", "return 0.0", 1)
    nbformat.write(nb, path)
    results = checkwork.check_my_work(path, history=[])
    out = capsys.readouterr().out
    failed = [line for line in out.splitlines() if line.startswith("실패")]
    assert results is not None and failed, out
    reasons = [line for line in failed if "AssertionError" in line]
    assert reasons and all(re.search(r"AssertionError: .*[가-힣]", line) for line in reasons), failed
    assert "PASS" not in out and "FAIL" not in out and " pt " not in out
    from notebook_text import ALLOWED_ENGLISH, code_words, english_words  # the lessons' detector
    own = code_words("\n".join(c.source for c in nb.cells if c.cell_type == "code"))  # the tests' labels
    allowed = ALLOWED_ENGLISH | {"NaN", "NotImplementedError", "YOUR", "CODE", "HERE"}
    english = [w for line in out.splitlines() for w in english_words(line, allowed, own)]
    assert not english, english
    checkwork.check_my_work(path, history=["def my_steer(e, g, t, m):\n    return 1.0\n"])
    refused = capsys.readouterr().out
    assert "파일 > Notebook 저장" in refused and "File > Save" not in refused
    assert "my_steer가 " in refused and "control.ipynb와 " in refused and "(가)" not in refused


def _cv2_error(fn) -> tuple[str, str]:
    try:
        fn()
    except cv2.error as exc:
        return type(exc).__name__, str(exc)
    raise AssertionError("expected an OpenCV error")


@pytest.mark.parametrize("ename, evalue, en_words, ko_words", [
    (*_cv2_error(lambda: cv2.inRange(np.zeros((2, 2, 3), np.uint8), np.array([0, 0, 0]), (10, 255, 255))),
     "same kind", "같은 종류"),
    (*_cv2_error(lambda: cv2.inRange(np.zeros((2, 2, 3), np.uint8), np.array([0, 0]), np.array([9, 9]))),
     "same kind", "같은 종류"),
    ("AssertionError", "mask: expected dtype uint8, got bool", "astype(np.uint8) * 255", "True/False"),
    ("AssertionError", "mask: expected dtype uint8, got float64", "wrong dtype", "dtype"),
    ("AssertionError", "mask: expected a numpy array, got list", "Python list", "리스트"),
    ("AssertionError", "mask: a mask holds only 0 and 255, found [0, 1]", "multiply by 255", "255를 곱하"),
    ("AssertionError", "NaN error: expected a finite number, got nan", "math.isfinite", "NaN"),
    ("NotImplementedError", "", "stub", "NotImplementedError"),
])
def test_common_mistakes_get_a_hint_in_plain_words(ename, evalue, en_words, ko_words):
    assert en_words in (hints.hint(ename, evalue, "en") or "")
    assert ko_words in (hints.hint(ename, evalue, "ko") or "")


def test_quit_in_an_answer_cell_stops_that_cell_only_as_in_the_grader(tmp_path):
    """The grader's rule (a mutation row in test_grading_mutations.py): quit() after correct
    functions stops its own cell; the kernel and the check go on."""
    path = _student_copy(tmp_path, solved=True)
    nb = nbformat.read(path, as_version=4)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution"))
    cell.source += "\nquit()\n"
    at = nb.cells.index(cell) + 1              # a later cell that takes a while: the kernel's loop
    nb.cells.insert(at, nbformat.v4.new_code_cell("import time\ntime.sleep(1.0)"))   # would stop in it
    nbformat.write(nb, path)
    results = checkwork.check_notebook(path)
    assert results and all(r.passed for r in results), [r.message for r in results]


def test_unknown_errors_get_no_made_up_hint():
    assert hints.hint("ZeroDivisionError", "division by zero") is None


def test_the_cli_check_still_reports(tmp_path):
    path = _student_copy(tmp_path, solved=True)
    shutil.copy(path, tmp_path / "c.ipynb")
    cmd = [sys.executable, "-m", "colorlab.tools.cli", "grade", "check", str(tmp_path / "c.ipynb")]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "4 of 4 passed" in run.stdout, run.stdout + run.stderr
