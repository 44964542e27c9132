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
from .lang import notebook_lang, say

__all__ = ["CellResult", "check_my_work", "check_notebook", "unsaved_functions"]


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
    nb.cells = [c for c in nb.cells if "check_my_work(" not in c.source]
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


def check_my_work(path: str | Path, history: list[str] | None = None) -> list[CellResult] | None:
    """Print pass/fail for each visible test of this notebook, with a hint for each failure.

    Refuses (returns None and says why) when a function was run in this kernel but the file on
    disk holds another version: save first (Ctrl-S), then check again.
    """
    if os.environ.get("NBGRADER_EXECUTION"):       # inside the grader: nothing to do
        return None
    p = Path(path)
    lang = notebook_lang(p) if p.exists() else "en"
    if not p.exists():
        print(say(f"{p}: no such notebook here. Run check_my_work with this notebook's file name.",
                  f"{p}: 이 폴더에 그런 노트북이 없습니다. 지금 노트북의 "
                  "파일 이름으로 check_my_work를 실행하십시오.",
                  lang))
        return None
    unsaved = unsaved_functions(p, _history() if history is None else history)
    if unsaved:
        names = ", ".join(unsaved)
        print(say(f"NOT CHECKED: {names} in this kernel differs from the saved file {p.name}. "
                  "The check (and the grader) reads the saved file. Save the notebook (Ctrl-S, or "
                  "File > Save Notebook), then run this cell again.",
                  f"확인하지 않았습니다: 이 커널에서 실행한 {names}이(가) 저장된 파일 {p.name}과 다릅니다. "
                  "확인과 채점은 저장된 파일을 읽습니다. 노트북을 저장한 "
                  "뒤(Ctrl-S 또는 File > Save Notebook) "
                  "이 셀을 다시 실행하십시오.", lang))
        return None
    print(say(f"Checking the saved {p.name} (what you hand in)...",
              f"저장된 {p.name}(제출할 파일)을 확인합니다...", lang))
    results = check_notebook(p)
    for r in results:
        line = f"{'PASS' if r.passed else 'FAIL'}  {r.grade_id:<28} {r.points:g} pt  "
        if not r.passed:
            line += r.message
            ename, _, evalue = r.message.partition(": ")
            tip = hint(ename, evalue, lang)
            if tip:
                line += "\n      " + say("hint: ", "도움말: ", lang) + tip
        print(line)
    got = sum(r.points for r in results if r.passed)
    total = sum(r.points for r in results)
    passed = sum(r.passed for r in results)
    print(say(f"visible tests: {passed} of {len(results)} passed ({got:g} of {total:g} points; "
              "hidden tests are graded later)",
              f"공개 테스트 {len(results)}개 중 {passed}개 통과 ({total:g}점 중 {got:g}점, "
              "숨은 테스트는 나중에 채점합니다)", lang))
    return results
