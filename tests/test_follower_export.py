"""`colorlab follower export`: a submission's answer cells as team.py, which the policy loader runs."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

from colorlab import Follower, FollowerConfig
from colorlab.policy import load_policy, sample_frames, startup_check
from colorlab.tools.cli import main

ROOT = Path(__file__).resolve().parents[1]
EX5 = ROOT / "exercises" / "ex5_follower" / "follower.ipynb"


def submitted(tmp_path: Path, student: str = "alice") -> Path:
    """The master notebook where nbgrader's collect puts a student's submission."""
    d = tmp_path / "course" / "submitted" / student / "ex5_follower"
    d.mkdir(parents=True)
    shutil.copy(EX5, d / "follower.ipynb")
    return d


def test_export_of_a_submission_is_the_answer_cells_under_a_header_and_drives_like_the_node(tmp_path, capsys):
    sub = submitted(tmp_path)
    out = tmp_path / "team.py"
    assert main(["follower", "export", str(sub), "-o", str(out)]) == 0
    sha = hashlib.sha256((sub / "follower.ipynb").read_bytes()).hexdigest()
    assert f"source sha256 {sha[:12]}" in capsys.readouterr().out
    text = out.read_text()
    assert f"STUDENT = 'alice'\nASSIGNMENT = 'ex5_follower'\nNOTEBOOK = 'follower.ipynb'\n" \
           f"SOURCE_SHA256 = '{sha}'\nGRADE_IDS = ('decide',)" in text
    # only the answer cell: none of the locked cells (tests, grading rules, check my work)
    assert "# --- answer cell 'decide' ---\ndef decide(frame_bgr, color):" in text
    for locked in ("assert_number", "check_my_work", "simulate(", "How this exercise is graded"):
        assert locked not in text
    decide = load_policy(out)
    follower = Follower(FollowerConfig())
    for name, cmd, _ in startup_check(decide, "red"):
        frame = dict(sample_frames("red"))[name]
        assert cmd == follower.step(frame).command, name
        follower.reset()


def test_export_names_the_student_given_and_comments_out_magics(tmp_path):
    nb = json.loads(EX5.read_text())
    cell = next(c for c in nb["cells"] if c["metadata"].get("nbgrader", {}).get("grade_id") == "decide")
    cell["source"] = "%matplotlib inline\n" + "".join(cell["source"]) + "\n!ls\n"
    path = tmp_path / "mine.ipynb"
    path.write_text(json.dumps(nb))
    assert main(["follower", "export", str(path), "-o", str(tmp_path / "t.py"), "--student", "bob"]) == 0
    text = (tmp_path / "t.py").read_text()
    assert "STUDENT = 'bob'" in text and "ASSIGNMENT = '" + tmp_path.name + "'" in text
    assert "# %matplotlib inline\n" in text and "\n# !ls\n" in text
    assert load_policy(tmp_path / "t.py")(sample_frames()[4][1], "red") == (0.0, 0.0)


@pytest.mark.parametrize("change,why", [
    (lambda c: c.update(source="x = 1\n"), "define no function decide"),
    (lambda c: c.update(source="def decide(:\n"), "not valid Python: line"),
    (lambda c: c["metadata"]["nbgrader"].update(solution=False), "no answer cells"),
])
def test_export_refuses_with_the_reason(tmp_path, capsys, change, why):
    nb = json.loads(EX5.read_text())
    change(next(c for c in nb["cells"] if c["metadata"].get("nbgrader", {}).get("grade_id") == "decide"))
    path = tmp_path / "bad.ipynb"
    path.write_text(json.dumps(nb))
    assert main(["follower", "export", str(path), "-o", str(tmp_path / "t.py")]) == 2
    assert why in capsys.readouterr().err and not (tmp_path / "t.py").exists()
