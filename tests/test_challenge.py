"""The follower challenge: metrics and scores of one episode, and a class run in the grading sandbox
(one short scenario: the full hidden set belongs to `colorlab challenge run` and its benchmark)."""

from __future__ import annotations

import csv
import json
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from colorlab.world.challenge import PUBLIC, Challenge, run_episode, score_of
from colorlab.world.sim import Scenario

ROOT = Path(__file__).resolve().parents[1]
EX5 = ROOT / "exercises" / "ex5_follower" / "follower.ipynb"
NEAR = Challenge("red, near", Scenario("red", 0.75, 3.0), seed=107, duration_s=10.0)


def lecture(frame, color):
    from colorlab.tools.lecture import lecture_callback
    linear, angular, _, _ = lecture_callback(frame, color)
    return linear, angular


def test_score_formula_with_exact_values():
    m = {"reached": True, "collided": False, "timed_out": False, "time_to_stop_s": 5.0,
         "oscillation_per_s": 0.5, "bad_commands": 3}
    assert score_of(m, 20.0) == 60 + 20 * 0.75 + 20 * 0.75 - 6 == 84.0
    assert score_of({**m, "bad_commands": 40}, 20.0) == 70.0                 # at most 20 off
    assert score_of({**m, "time_to_stop_s": None}, 20.0) == 60 + 10 + 15 - 6  # rolling: not at rest
    for spoil in ({"reached": False}, {"collided": True}, {"timed_out": True}):
        assert score_of({**m, **spoil}) == 0.0


def test_the_lecture_reaches_the_near_ball_and_a_robot_that_never_moves_does_not():
    ep = run_episode(lecture, NEAR)
    m = ep.metrics
    assert m["reached"] and not m["collided"] and m["bad_commands"] == 0
    assert 0.15 <= m["final_distance_m"] <= 0.6 and abs(m["final_bearing_deg"]) <= 8
    assert 0.3 < m["path_m"] < 0.5 and 3.0 < m["time_to_stop_s"] < 8.0
    assert m["oscillation_per_s"] == 0.0 and ep.score > 85
    still = run_episode(lambda f, c: (0.0, 0.0), NEAR)
    assert not still.metrics["reached"] and still.score == 0.0 and still.metrics["path_m"] == 0.0


def test_bad_commands_are_counted_and_stopped_and_no_ball_means_stay():
    calls = []

    def wild(frame, color):
        calls.append(1)
        return (float("nan"), 1.0) if len(calls) % 2 else (9.0, "left")

    ep = run_episode(wild, replace(NEAR, duration_s=2.0))
    assert ep.metrics["bad_commands"] == len(calls) and ep.metrics["path_m"] == 0.0
    no_ball = next(c for c in PUBLIC if c.goal == "stay")
    assert run_episode(lambda f, c: (0.0, 0.0), no_ball).metrics["reached"]
    spin = run_episode(lambda f, c: (0.1, 0.5), replace(no_ball, duration_s=6.0))
    assert not spin.metrics["reached"] and spin.metrics["path_m"] > 0.5


@pytest.fixture(scope="module")
def class_run(tmp_path_factory):
    """Five students and the lecture through one scenario, sandboxed when the sandbox works."""
    from colorlab_grading import challenge, sandbox

    tmp = tmp_path_factory.mktemp("challenge")
    subs = tmp / "submitted"
    (subs / "alice" / "ex5_follower").mkdir(parents=True)
    shutil.copy(EX5, subs / "alice" / "ex5_follower" / "follower.ipynb")
    (subs / "bob.py").write_text("def decide(frame, color):\n    raise ValueError('oops')\n")
    (subs / "carol.py").write_text("import time\ndef decide(frame, color):\n"
                                   "    while True:\n        time.sleep(0.05)\n")
    (subs / "dave.py").write_text("N = []\ndef decide(frame, color):\n    N.append(1)\n"
                                  "    return ('fast', 0) if len(N) % 2 else (float('nan'), 0)\n")
    (subs / "eve.py").write_text(
        "import os, socket\n"
        "def probe():\n"
        "    try:\n        socket.create_connection(('127.0.0.1', 22), timeout=1); net = 'yes'\n"
        "    except OSError:\n        net = 'no'\n"
        "    try:\n        open('/etc/colorlab-eve', 'w'); w = 'yes'\n"
        "    except OSError:\n        w = 'no'\n"
        f"    print('EVE', os.getuid(), net, w, os.path.exists({str(ROOT / 'exercises')!r}),\n"
        f"          os.path.exists({str(ROOT / 'grading')!r}), flush=True)\n"
        "probe()\n"
        "def decide(frame, color):\n    return 0.0, 0.0\n")
    (subs / "frank").mkdir()
    (subs / "frank" / "empty.txt").write_text("")
    teams = challenge.team_files(subs, "ex5_follower", tmp)
    caps = sandbox.check(2)
    runs = challenge.run_class(teams, [NEAR], jobs=2, sandbox=caps.ok, limit_s=6.0,
                               keep_frames=30, log_dir=tmp, stream=open(tmp / "progress.txt", "w"))
    return {r.student: r for r in runs}, runs, tmp, caps.ok


def test_class_run_scores_what_each_robot_did(class_run):
    by, runs, tmp, _ = class_run
    assert [r.student for r in runs][:2] in (["alice", "lecture"], ["lecture", "alice"])
    a, lec = by["alice"].episodes[0], by["lecture"].episodes[0]
    assert a.metrics == lec.metrics and a.score == lec.score > 85   # ex5's answer is the lecture's
    bob = by["bob"].episodes[0].metrics
    assert bob["bad_commands"] > 30 and not bob["reached"] and bob["path_m"] == 0.0
    carol = by["carol"].episodes[0]
    assert carol.metrics["timed_out"] and carol.score == 0.0 and carol.metrics["path_m"] == 0.0
    dave = by["dave"].episodes[0].metrics
    assert dave["bad_commands"] > 30 and dave["path_m"] == 0.0
    assert by["frank"].error and "expected one notebook, found none" in by["frank"].error
    assert runs[-1].student == "frank"
    progress = (tmp / "progress.txt").read_text()
    assert "7/7 episodes, 7/7 students" in progress


def test_student_code_runs_in_the_sandbox(class_run):
    by, _, tmp, sandboxed = class_run
    if not sandboxed:
        pytest.skip("no grading sandbox here (sandbox.check)")
    line = next(ln for ln in (tmp / "eve.log").read_text().splitlines() if ln.startswith("EVE"))
    _, uid, net, wrote, masters, grader = line.split()
    assert uid != "0" and net == "no" and wrote == "no" and masters == grader == "False"


def test_leaderboard_page_and_csvs_in_korean(class_run):
    from colorlab_grading import leaderboard

    _, runs, tmp, _ = class_run
    page = leaderboard.write(runs, tmp / "board", lang="ko")
    text = page.read_text()
    assert "<html lang='ko'>" in text and "추종 로봇 챌린지: 순위표" in text
    assert "강의의 노드 (기준)" in text and "실행하지 못함" in text
    assert text.count("data:image/png;base64,") == 2
    assert "animations/alice-best.html" in text and (tmp / "board/animations/alice-best.html").exists()
    rows = list(csv.DictReader(open(tmp / "board" / "leaderboard.csv", encoding="utf-8")))
    assert [r["student"] for r in rows] == [r.student for r in runs]
    assert rows[-1]["error"] and rows[0]["reached"] == "1"
    eps = list(csv.DictReader(open(tmp / "board" / "episodes.csv", encoding="utf-8")))
    assert len(eps) == 6 and {e["scenario"] for e in eps} == {"red, near"}
    assert json.loads(json.dumps(eps[0]))["collided"] == "False"


EX6 = ROOT / "exercises" / "ex6_challenge" / "challenge.ipynb"


def test_ex6_preview_scores_the_answer_and_resets_its_state_before_each_scenario(tmp_path):
    from colorlab.classroom.challenge import challenge_preview, preview_table, show_scenarios
    from colorlab.policy import load_policy
    from colorlab.tools.export import export

    team = export(EX6, tmp_path / "team.py", student="s").path
    decide = load_policy(team)
    state = decide.__globals__["STATE"]
    assert state == {"lost": 0, "last_turn": 0.5}
    lost = next(c for c in PUBLIC if c.goal == "stay")
    ahead = replace(PUBLIC[0], duration_s=12.0)
    eps = challenge_preview(decide, [lost, ahead], animate=False, display=False)
    assert decide.__globals__["STATE"]["lost"] == 0          # set back before 'ahead' ran
    assert eps[0].metrics["reached"] and eps[1].metrics["reached"]   # searched 5 s, then stayed
    assert eps[0].metrics["time_to_stop_s"] > 4.0
    table = preview_table(eps, "ko")
    assert "| 공이 없음 | 예 |" in table and "2개 중 2개 도달" in table
    show_scenarios(PUBLIC[:2], lang="ko")
    import matplotlib.pyplot as plt
    assert plt.get_fignums(), "show_scenarios drew nothing"
    plt.close("all")
