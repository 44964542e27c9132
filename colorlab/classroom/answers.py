"""Checking answers: strict comparisons for graded exercises, and 'check my work' for students.

The asserts refuse look-alikes (an object whose == always says True, a float mask, a list) with
a message that says what was expected, and accept any correct implementation within tolerance.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from numbers import Real
from pathlib import Path

import numpy as np


def assert_mask(result: object, expected: np.ndarray, name: str = "mask") -> None:
    """`result` must be a uint8 ndarray of expected's shape, holding only 0 and 255, equal to it."""
    if not isinstance(result, np.ndarray):
        raise AssertionError(f"{name}: expected a numpy array, got {type(result).__name__}")
    if result.dtype != np.uint8:
        raise AssertionError(f"{name}: expected dtype uint8, got {result.dtype}")
    if result.shape != expected.shape:
        raise AssertionError(f"{name}: expected shape {expected.shape}, got {result.shape}")
    values = set(np.unique(result).tolist())
    if not values <= {0, 255}:
        raise AssertionError(f"{name}: a mask holds only 0 and 255, found {sorted(values)[:6]}")
    wrong = int(np.count_nonzero(result != expected))
    if wrong:
        raise AssertionError(f"{name}: {wrong} of {result.size} pixels differ from the expected mask")


def assert_number(result: object, expected: float, tol: float = 1e-9, name: str = "value") -> None:
    """`result` must be a real, finite number (not a bool) within tol of expected."""
    if isinstance(result, bool) or not isinstance(result, (Real, np.integer, np.floating)):
        raise AssertionError(f"{name}: expected a number, got {type(result).__name__}")
    value = float(result)
    if not math.isfinite(value):
        raise AssertionError(f"{name}: expected a finite number, got {value}")
    if abs(value - expected) > tol:
        raise AssertionError(f"{name}: expected {expected} (within {tol}), got {value}")


def assert_none(result: object, name: str = "result") -> None:
    if result is not None:
        raise AssertionError(f"{name}: expected None, got {result!r}")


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
