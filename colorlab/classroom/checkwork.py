"""'Check my work': a student runs an exercise's visible tests and reads pass/fail per cell.

It checks the file on disk (what will be handed in), so it first compares that file with what the
student ran in this kernel: work that was run but not saved is refused, naming the function, rather
than graded as the old stub. The messages follow the notebook's language and add a plain-word
hint for common mistakes (colorlab.classroom.hints).
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .hints import hint
from .lang import notebook_lang, tr

__all__ = ["NO_EXIT", "CellResult", "Report", "check_my_work", "check_notebook", "unsaved_functions"]


NO_EXIT = r'''
def __colorlab_no_exit():
    # quit()/exit() would stop the kernel's loop 0.1 s later, racing the next cell: while checking
    # or grading they stop the cell that calls them instead, every run alike (the grader flags it)
    class QuitWhileGrading(Exception):
        pass
    def refuse(*args, **kwargs):
        raise QuitWhileGrading("quit() and exit() stop this cell while grading, not the kernel")
    get_ipython().ask_exit = refuse
__colorlab_no_exit()
del __colorlab_no_exit
'''
"""Run first in a kernel that checks or grades a notebook: quit() and exit() stop only their cell."""


@dataclass(frozen=True)
class CellResult:
    grade_id: str
    points: float
    passed: bool
    message: str


def check_notebook(path: str | Path, timeout: int = 120) -> list[CellResult]:
    """Run a copy of the notebook and report every visible test cell: passed or why not.

    (nbgrader validate exits 0 even when tests fail, so its exit code says nothing.)
    """
    import nbformat
    from nbclient import NotebookClient

    p = Path(path)
    nb = nbformat.read(p, as_version=4)
    checked = [c for c in nb.cells if "check_my_work(" not in c.source]
    nb.cells = [nbformat.v4.new_code_cell(NO_EXIT), *checked]     # quit() stops its cell, not the check
    # the checking kernel's own stderr (ipykernel's "running over TCP" warning, ...) is not the
    # student's business: it would appear as a red box under the check cell
    NotebookClient(nb, timeout=timeout, allow_errors=True, kernel_name="python3",
                   resources={"metadata": {"path": str(p.parent.resolve())}}
                   ).execute(stderr=subprocess.DEVNULL)
    out = []
    for c in nb.cells:
        meta = c.get("metadata", {}).get("nbgrader", {})
        if not meta.get("grade") or c.cell_type != "code":
            continue
        errors = [o for o in c.get("outputs", []) if o.get("output_type") == "error"]
        stderr = [o for o in c.get("outputs", []) if o.get("name") == "stderr"]
        if errors:
            msg = f"{errors[0]['ename']}: {errors[0]['evalue']}".strip()
        elif stderr:
            msg = "wrote to stderr (the grader scores that 0): " + stderr[0]["text"][:200]
        else:
            msg = "passed"
        out.append(CellResult(meta.get("grade_id", "?"), float(meta.get("points", 0)),
                              not errors and not stderr, msg))
    return out


_DEF = re.compile(r"^def\s+(\w+)\s*\(", re.M)


def _normal(src: str) -> str:
    return "\n".join(line.rstrip() for line in src.strip().splitlines())


def unsaved_functions(path: str | Path, history: list[str]) -> list[str]:
    """Functions of the notebook's answer cells whose latest run in `history` (the kernel's inputs,
    oldest first) differs from the cell saved in the file: work that was run but not saved."""
    import nbformat

    nb = nbformat.read(Path(path), as_version=4)
    out = []
    for c in nb.cells:
        if c.cell_type != "code" or not c.get("metadata", {}).get("nbgrader", {}).get("solution"):
            continue
        saved = _normal(c.source)
        for name in _DEF.findall(c.source):
            ran = next((h for h in reversed(history) if re.search(rf"^def\s+{name}\s*\(", h, re.M)), None)
            if ran is not None and _normal(ran) != saved:
                out.append(name)
    return out


def _history() -> list[str]:
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - always there in a kernel
        return []
    ip = get_ipython()
    if ip is None:
        return []
    return [h for h in ip.history_manager.input_hist_raw if h]


class Report(list):
    """check_my_work's results: a list of CellResult that shows nothing of its own in a notebook
    (the printed lines are the report; no `Out[]` list under them)."""

    def _ipython_display_(self) -> None:
        return None


def check_my_work(path: str | Path, history: list[str] | None = None) -> Report | None:
    """Print pass/fail for each visible test of this notebook, with a hint for each failure.

    Refuses (returns None and says why) when a function was run in this kernel but the file on
    disk holds another version: save first (Ctrl-S), then check again.
    """
    if os.environ.get("NBGRADER_EXECUTION"):       # inside the grader: nothing to do
        return None
    p = Path(path)
    lang = notebook_lang(p) if p.exists() else "en"
    if not p.exists():
        print(tr("{path}: no such notebook here. Run check_my_work with this notebook's file name.",
                 lang, path=p))
        return None
    unsaved = unsaved_functions(p, _history() if history is None else history)
    if unsaved:
        names = ", ".join(unsaved)
        print(tr("NOT CHECKED: {names} in this kernel differs from the saved file {file}. The check (and "
                 "the grader) reads the saved file. Save the notebook (Ctrl-S, or File > Save Notebook), "
                 "then run this cell again.", lang, names=names, file=p.name))
        return None
    print(tr("Checking the saved {file} (what you hand in)...", lang, file=p.name))
    results = check_notebook(p)
    for r in results:
        mark = tr("PASS" if r.passed else "FAIL", lang)
        line = f"{mark:<4}  {r.grade_id:<28} {tr('{points:g} pt', lang, points=r.points)}  "
        if not r.passed:
            ename, _, evalue = r.message.partition(": ")
            line += f"{ename}: {tr(evalue, lang)}" if evalue else tr(r.message, lang)
            tip = hint(ename, evalue, lang)
            if tip:
                line += "\n      " + tr("hint: ", lang) + tip
        print(line)
    got = sum(r.points for r in results if r.passed)
    total = sum(r.points for r in results)
    passed = sum(r.passed for r in results)
    print(tr("visible tests: {passed} of {count} passed ({got:g} of {total:g} points; hidden tests are "
             "graded later)", lang, passed=passed, count=len(results), got=got, total=total))
    return Report(results)
