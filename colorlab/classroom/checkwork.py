"""'Check my work': a student runs an exercise's visible tests and reads pass/fail per cell."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CellResult", "check_my_work", "check_notebook"]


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
    NotebookClient(nb, timeout=timeout, allow_errors=True, kernel_name="python3",
                   resources={"metadata": {"path": str(p.parent.resolve())}}).execute()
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


def check_my_work(path: str | Path) -> list[CellResult] | None:
    """Print pass/fail for each visible test of this notebook (save it first!)."""
    if os.environ.get("NBGRADER_EXECUTION"):       # inside the grader: nothing to do
        return None
    results = check_notebook(path)
    for r in results:
        print(f"{'PASS' if r.passed else 'FAIL'}  {r.grade_id:<28} {r.points:g} pt  "
              + ("" if r.passed else r.message))
    got = sum(r.points for r in results if r.passed)
    print(f"visible tests: {sum(r.passed for r in results)} of {len(results)} passed "
          f"({got:g} of {sum(r.points for r in results):g} points; hidden tests are graded later)")
    return results
