"""Autograde a class of 40 generated submissions of one assignment; print notebooks per second.

    ./kit bench
    unshare -n sh -c 'ip link set lo up && .venv/bin/python benchmarks/grading_throughput.py'  # by hand

Submissions are the reference solution with small variations (some wrong), named like a real
class list, graded sandboxed (when bubblewrap works) with 1 and 2 parallel nbgrader processes.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import nbformat

from colorlab import grading

NAMES = ["ahn", "baek", "cho", "choi", "han", "hwang", "jang", "jeon", "jung", "kang", "kim", "ko",
         "kwon", "lee", "lim", "moon", "nam", "oh", "park", "ryu", "seo", "shin", "song", "yang",
         "yoo", "yoon", "bae", "do", "gu", "heo", "jin", "kwak", "min", "noh", "pyo", "ra", "sim",
         "tak", "won", "yeo"]


def main(n: int = 40, assignment: str = "ex4_control") -> int:
    with tempfile.TemporaryDirectory() as tmp:
        course = grading.course_at(Path(tmp) / "course")
        grading.release(course, [assignment])
        name = course.notebooks(assignment)[0]
        master = nbformat.read(grading.EXERCISES / assignment / f"{name}.ipynb", as_version=4)
        sol = {c.metadata["nbgrader"]["grade_id"]: "\n".join(
            ln for ln in c.source.splitlines() if "SOLUTION" not in ln)
            for c in master.cells if c.metadata.get("nbgrader", {}).get("solution")}
        up = Path(tmp) / "uploads"
        up.mkdir()
        for i in range(n):
            nb = nbformat.read(course.root / "release" / assignment / f"{name}.ipynb", as_version=4)
            for c in nb.cells:
                gid = c.metadata.get("nbgrader", {}).get("grade_id")
                if c.metadata.get("nbgrader", {}).get("solution"):
                    c.source = sol[gid] if i % 5 else sol[gid].replace("-gain", "gain")
            nbformat.write(nb, up / f"{NAMES[i % len(NAMES)]}{i:02d}.ipynb")
        grading.collect(course, up, assignment)
        print(f"{n} submissions of {assignment}, sandbox {'on' if grading.sandbox_available() else 'off'}")
        for jobs in (1, 2):
            t0 = time.monotonic()
            results = grading.autograde(course, assignment, jobs=jobs, progress=lambda m: None)
            wall = time.monotonic() - t0
            full = sum(r.score == r.max_score for r in results)
            print(f"  {jobs} nbgrader process(es): {wall:6.1f} s, {n / wall:.2f} notebooks/s "
                  f"({full} full marks, {n - full} partial)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
