"""The class hub end to end: JupyterHub, 3 real Unix students, nbgrader's exchange, a real browser.

One student logs in with Chromium, fetches ex4 in the Assignments tab, writes the solution,
saves and submits; two more submit with nbgrader as their own Unix users; the instructor collects,
autogrades with the kit's sandboxed autograde and releases feedback; each student fetches it.
Then every read a student must not make is tried as that student's Unix user. Runs inside
./kit test's private network namespace; the hub listens on 127.0.0.1 only.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import hubharness  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
A = "ex4_control"

FULL = """def my_steer(error_x, gain, tolerance, max_speed):
    if not math.isfinite(error_x) or abs(error_x) <= tolerance:
        return 0.0
    return float(max(min(-gain * error_x, max_speed), -max_speed))

def my_drive(area, stop_area, speed):
    if not math.isfinite(area):
        return 0.0
    return float(speed) if area < stop_area else 0.0
"""
# right steering, but drives on at stop_area and on NaN: test_sign 1 + test_deadband 2 = 3 of 5
NO_STOP = FULL.split("def my_drive")[0] + "def my_drive(area, stop_area, speed):\n    return float(speed)\n"
# no deadband and no NaN guard in steer, drive right: test_sign 1 + test_drive 1 = 2 of 5
NO_DEADBAND = (
    "def my_steer(error_x, gain, tolerance, max_speed):\n"
    "    return float(max(min(-gain * error_x, max_speed), -max_speed))\n\n"
    "def my_drive" + FULL.split("def my_drive")[1]
)


def _answer(nb_path: Path, code: str) -> str:
    nb = json.loads(nb_path.read_text())
    for cell in nb["cells"]:
        if cell.get("metadata", {}).get("nbgrader", {}).get("grade_id") == "my_control":
            cell["source"] = code
    return json.dumps(nb)


@pytest.fixture(scope="module")
def hub():
    why = hubharness.missing()
    if why:
        pytest.skip(why)
    h = hubharness.Hub(3, langs=("en", "ko"))
    try:
        yield h
    finally:
        h.close()


def test_class_round_trip(hub, tmp_path):
    a, b, c = hub.students
    layout = hub.layout

    # --- lessons in every home on first login, in the student's language (Korean falls back to
    # English where a Korean lesson does not exist yet) ---
    hub.spawn(b)
    lessons_b = Path(f"/home/{b}/lessons")
    assert sorted(p.name for p in lessons_b.glob("*.ipynb")) == sorted(
        p.name for p in hubharness.classhub.lesson_notebooks("ko")
    )
    assert lessons_b.stat().st_uid == os.stat(f"/home/{b}").st_uid  # the student's own files
    if list((ROOT / "notebooks" / "ko").glob("01_*.ipynb")):  # the Korean lessons, where they exist
        assert any("\uac00" <= ch <= "\ud7a3" for ch in (lessons_b / "01_hsv.ipynb").read_text())

    # --- per-student limits: the server sits in its own cgroup with the configured limit ---
    pid = hub.server_pid(b)
    dirs = hubharness.spawner.cgroup_dirs(b)
    if dirs:
        for d in dirs:
            assert str(pid) in (d / "cgroup.procs").read_text().split()
        mem = [d for d in dirs if (d / "memory.limit_in_bytes").exists() or (d / "memory.max").exists()]
        limit = (
            mem[0] / ("memory.max" if (mem[0] / "memory.max").exists() else "memory.limit_in_bytes")
        ).read_text()
        assert int(limit) == 1024**3

    # --- the instructor releases ex4 into the exchange ---
    hubharness.classhub.instructor(layout, "release", A)
    assert (layout.exchange / "colorlab" / "outbound" / A / "control.ipynb").exists()
    released = (layout.exchange / "colorlab" / "outbound" / A / "control.ipynb").read_text()
    assert "BEGIN SOLUTION" not in released and "BEGIN HIDDEN TESTS" not in released

    # --- student a: a real browser, the Assignments tab ---
    _browser_student(hub, a, tmp_path)

    # --- students b and c: nbgrader as their own Unix users ---
    for student, code in ((b, NO_STOP), (c, NO_DEADBAND)):
        run = hub.as_user(
            student, str(hubharness.HUB_ENV / "bin" / "python"), "-m", "nbgrader", "fetch_assignment", A
        )
        assert run.returncode == 0, run.stdout + run.stderr
        nb = Path(f"/home/{student}/{A}/control.ipynb")
        text = _answer(nb, code)
        run = hub.py_as(student, f"open({str(nb)!r}, 'w').write({text!r})")
        assert run.returncode == 0, run.stderr
        run = hub.as_user(student, str(hubharness.HUB_ENV / "bin" / "python"), "-m", "nbgrader", "submit", A)
        assert run.returncode == 0, run.stdout + run.stderr

    # --- the instructor: collect, autograde (sandboxed), feedback ---
    hubharness.classhub.instructor(layout, "collect", A)
    assert sorted(p.name for p in (layout.course / "submitted").iterdir() if p.is_dir()) == sorted([a, b, c])
    summary = hubharness.classhub.instructor(layout, "autograde", A)
    import colorlab_grading as grading

    course = grading.Course(layout.course, layout.source)
    scores = grading.course._scores(course, A)
    assert {s: scores[s] for s in (a, b, c)} == {a: (5.0, 5.0), b: (3.0, 5.0), c: (2.0, 5.0)}, summary
    hubharness.classhub.instructor(layout, "feedback", A)

    # --- each student fetches their feedback: their own score, no hidden tests ---
    for student, score in ((a, "5"), (b, "3"), (c, "2")):
        run = hub.as_user(
            student, str(hubharness.HUB_ENV / "bin" / "python"), "-m", "nbgrader", "fetch_feedback", A
        )
        assert run.returncode == 0, run.stdout + run.stderr
        html = list(Path(f"/home/{student}/{A}/feedback").glob("*/control.html"))
        assert len(html) == 1, run.stdout + run.stderr
        text = html[0].read_text()
        assert f"Score: {score}.0 / 5.0" in text or f"{score}.0 / 5.0" in text
        assert "BEGIN HIDDEN TESTS" not in text and "default_rng(404)" not in text

    # --- the same submissions on one machine with `colorlab grade` get the same grades ---
    uploads = tmp_path / "uploads"
    uploads.mkdir()
    for s in (a, b, c):
        shutil.copy(layout.course / "submitted" / s / A / "control.ipynb", uploads / f"{s}.ipynb")
    single = tmp_path / "single"
    for action in (["release", A], ["collect", str(uploads), "--assignment", A], ["autograde", A]):
        run = subprocess.run(
            [sys.executable, "-m", "colorlab.tools.cli", "grade", *action, "--course", str(single)],
            capture_output=True,
            text=True,
            timeout=900,
            cwd=ROOT,
        )
        assert run.returncode == 0, run.stdout + run.stderr
    one_machine = grading.course._scores(grading.course_at(single), A)
    assert {s: one_machine[s] for s in (a, b, c)} == {s: scores[s] for s in (a, b, c)}

    # --- the idle culler runs as a hub service and reads the users' activity ---
    assert any(
        "GET /hub/api/users" in ln and "(idle-culler@127.0.0.1)" in ln and " 200 " in ln
        for ln in hub.log_path.read_text().splitlines()
    )

    # --- the formgrader: the instructor's server has it and sees the class; a student's has not ---
    hub.spawn(hub.instructor)
    fg = hub.api_raw("GET", f"/user/{hub.instructor}/formgrader/api/assignments")
    assert fg.status_code == 200, fg.text[:500]
    ex4 = [x for x in fg.json() if x["name"] == A]
    assert ex4 and ex4[0]["num_submissions"] == 3, fg.text[:500]
    assert hub.api_raw("GET", f"/user/{b}/formgrader/api/assignments").status_code == 404

    # --- what a student must never read, tried as student c's Unix user ---
    inbound = layout.exchange / "colorlab" / "inbound"
    a_submission = next(p for p in inbound.iterdir() if p.name.startswith(f"{a}+"))
    forbidden = [
        layout.source / A / "control.ipynb",  # the master: solutions, hidden tests
        layout.course / "release" / A / "control.ipynb",
        layout.course / "gradebook.db",
        layout.course / "submitted" / a / A / "control.ipynb",  # another student's collected work
        layout.course / "autograded" / a / A / "control.ipynb",
        layout.course / "feedback" / a / A / "control.html",
        ROOT / "exercises" / A / "control.ipynb",  # the kit's own checkout
        Path(f"/home/{a}/{A}/control.ipynb"),  # another student's home
        Path(f"/home/{a}/lessons/01_hsv.ipynb"),
    ]
    probe = (
        "import os, sys, json\nout = {}\nfor p in json.loads(sys.argv[1]):\n"
        "    try:\n        open(p, 'rb').read(1); out[p] = 'READ'\n"
        "    except OSError as e:\n        out[p] = type(e).__name__\n"
        "for d in json.loads(sys.argv[2]):\n"
        "    try:\n        os.listdir(d); out[d] = 'LISTED'\n"
        "    except OSError as e:\n        out[d] = type(e).__name__\n"
        "for src, dst in json.loads(sys.argv[3]):\n"
        "    try:\n        os.rename(src, dst); out[src] = 'RENAMED'\n"
        "    except OSError as e:\n        out[src] = type(e).__name__\n"
        "print(json.dumps(out))"
    )
    listings = [layout.course, inbound, layout.exchange / "colorlab" / "feedback", Path(f"/home/{a}")]
    renames = [
        [str(layout.exchange / "colorlab"), str(layout.exchange / "hijack")],
        [str(a_submission), str(inbound / f"{c}+{A}+stolen")],
    ]
    run = hub.as_user(
        c,
        str(hubharness.HUB_ENV / "bin" / "python"),
        "-c",
        probe,
        json.dumps([str(p) for p in forbidden]),
        json.dumps([str(p) for p in listings]),
        json.dumps(renames),
    )
    assert run.returncode == 0, run.stderr
    got = json.loads(run.stdout)
    for p in forbidden + listings:
        assert got[str(p)] == "PermissionError", (p, got[str(p)])
    for src, _ in renames:
        assert got[src] == "PermissionError", (src, got[src])
    # the grader's own code is not for students either (on the hub it is in .venv-hub, readable:
    # it holds no answers); the bundle leaves it out - tests/test_bundle.py


def test_lesson_updates_keep_the_students_edits(hub, tmp_path):
    """nbgitpuller's rules: a changed lesson and a new one arrive, the student's own edit stays."""
    s = hub.students[2]
    pull = [
        str(hubharness.HUB_ENV / "bin" / "python"),
        str(hub.layout.bin / "colorlab-singleuser"),
        "--pull-only",
    ]
    run = hub.as_user(s, *pull)
    assert run.returncode == 0 and "lessons up to date" in run.stderr, run.stderr
    mine = Path(f"/home/{s}/lessons/01_hsv.ipynb")
    nb = json.loads(mine.read_text())
    nb["cells"].append(
        {"cell_type": "markdown", "id": "mynotes", "metadata": {}, "source": "my own notes on hue"}
    )
    run = hub.py_as(s, f"open({str(mine)!r}, 'w').write({json.dumps(nb)!r})")
    assert run.returncode == 0, run.stderr
    new = tmp_path / "notebooks"
    new.mkdir()
    for src in (ROOT / "notebooks").glob("*.ipynb"):
        shutil.copy(src, new)
    changed = json.loads((new / "02_masks.ipynb").read_text())
    changed["cells"].insert(
        0, {"cell_type": "markdown", "id": "updated", "metadata": {}, "source": "updated by the instructor"}
    )
    (new / "02_masks.ipynb").write_text(json.dumps(changed))
    shutil.copy(new / "00_setup_and_images.ipynb", new / "09_extra.ipynb")
    assert hubharness.classhub.publish_lessons(hub.layout, ("en",), "update", notebooks=new) == ["en"]
    run = hub.as_user(s, *pull)
    assert run.returncode == 0 and "lessons up to date" in run.stderr, run.stderr
    home = Path(f"/home/{s}/lessons")
    assert "my own notes on hue" in (home / "01_hsv.ipynb").read_text()
    assert "updated by the instructor" in (home / "02_masks.ipynb").read_text()
    assert (home / "09_extra.ipynb").exists()


def test_memory_and_cpu_limits_hold(hub):
    """The cgroup a student's server is put in (hub/spawner.py) really stops a memory hog and
    caps CPU: 200 MB limit, 0.5 CPU, a process run as the student inside it."""
    user = hub.students[0]
    probe = f"{user}-probe"
    dirs = hubharness.spawner.apply_limits(probe, 200 * 2**20, 0.5)
    if not dirs:
        pytest.skip("no writable cgroup here: limits are not enforced (the hub logs it)")
    try:
        join = "; ".join(f"echo $$ > {d / 'cgroup.procs'}" for d in dirs)

        def inside(code: str) -> subprocess.CompletedProcess:
            return subprocess.run(
                [
                    "sh",
                    "-c",
                    f'{join}; exec runuser -u {user} -- "$0" -c "$1"',
                    str(hubharness.HUB_ENV / "bin" / "python"),
                    code,
                ],
                capture_output=True,
                text=True,
                timeout=120,
            )

        small = inside("b = bytearray(50 * 2**20); print('ok')")
        assert small.returncode == 0 and "ok" in small.stdout, small.stderr
        big = inside("b = bytearray(400 * 2**20); print('ok')")
        assert big.returncode != 0 and "ok" not in big.stdout  # killed by the kernel (OOM)
        if any((d / "cpu.cfs_quota_us").exists() or (d / "cpu.max").exists() for d in dirs):
            spin = inside(
                "import time, os\nt = time.monotonic()\nwhile time.monotonic() - t < 3: pass\n"
                "u = os.times(); print((u.user + u.system) / (time.monotonic() - t))"
            )
            assert spin.returncode == 0, spin.stderr
            assert float(spin.stdout) < 0.7, spin.stdout  # at most half a CPU, plus slack
    finally:
        hubharness.spawner.release_limits(dirs)


def _browser_student(hub, user: str, tmp_path: Path) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian's chromium is not installed (apt install chromium); .ci/run installs it")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        try:
            page.goto(f"{hub.url}/hub/login", timeout=60_000)
            page.fill("input[name=username]", user)
            page.fill("input[name=password]", hub.password)
            page.click("input[type=submit], button[type=submit]")
            page.wait_for_url(f"**/user/{user}/lab**", timeout=180_000)
            page.wait_for_selector(".jp-LabShell", timeout=120_000)
            # the Assignments tab: nbgrader's labextension, from its menu
            page.locator(".lm-MenuBar-itemLabel", has_text="Nbgrader").first.click()
            page.locator(".lm-Menu-itemLabel", has_text="Assignment List").first.click()
            row = page.locator("#released_assignments_list .list_item", has_text=A)
            row.wait_for(timeout=60_000)
            row.locator("button", has_text="Fetch").click()
            fetched = page.locator("#fetched_assignments_list .list_item", has_text=A)
            fetched.wait_for(timeout=60_000)
            # the row lists the notebook once expanded; open it as the student would from the tree
            fetched.locator("a", has_text=A).first.click()
            page.goto(f"{hub.url}/user/{user}/lab/tree/{A}/control.ipynb", timeout=60_000)
            page.wait_for_selector(".jp-Notebook", timeout=60_000)
            page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=120_000)
            cell = page.locator(".jp-Cell", has_text="raise NotImplementedError").first
            cell.locator(".cm-content").click()
            page.keyboard.press("Control+A")
            page.keyboard.insert_text(FULL)
            page.keyboard.press("Escape")
            page.keyboard.press("Control+S")
            nb = Path(f"/home/{user}/{A}/control.ipynb")
            hub.wait(lambda: "abs(error_x) <= tolerance" in nb.read_text(), 30, "the notebook was not saved")
            page.screenshot(path=str(tmp_path / "edited.png"))
            # back to the Assignments tab and submit
            page.locator(".lm-MenuBar-itemLabel", has_text="Nbgrader").first.click()
            page.locator(".lm-Menu-itemLabel", has_text="Assignment List").first.click()
            page.locator("#fetched_assignments_list .list_item", has_text=A).locator(
                "button", has_text="Submit"
            ).first.click()
            page.locator("#submitted_assignments_list .list_item", has_text=A).first.wait_for(timeout=60_000)
            page.screenshot(path=str(tmp_path / "submitted.png"))
        except Exception:
            page.screenshot(path=str(tmp_path / "failure.png"))
            if os.environ.get("COLORLAB_SCREENSHOT"):
                shutil.copy(tmp_path / "failure.png", os.environ["COLORLAB_SCREENSHOT"])
            raise
        finally:
            browser.close()
    inbound = hub.layout.exchange / "colorlab" / "inbound"
    assert any(p.name.startswith(f"{user}+{A}+") for p in inbound.iterdir())
