"""The class challenge: every student's decide through the hidden scenarios, in the grading sandbox.

    submissions --team_files--> team.py each --run_class--> episodes --leaderboard--> HTML + CSV

The simulator runs here, in the grader's process; only the student's decide runs in the sandbox
(sandbox.py's bubblewrap, a leased grader user, the same limits as an autograde kernel). Each frame
goes to it over a pipe and two numbers come back, so nothing the student's code does can change a
metric. An episode has the autograde cell's time (COLORLAB_CELL_TIMEOUT, 60 s): a decide still
running then is stopped, the robot stands still for the rest of that episode, and it scores 0.
The module is imported afresh for every episode, so no state carries from one scenario to the next.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from colorlab.world.challenge import DIM, GLARE, Challenge, Episode, OutOfTime, run_episode
from colorlab.world.scene import Lighting
from colorlab.world.sim import Scenario

__all__ = ["BASELINE", "HIDDEN", "SandboxedDecide", "StudentRun", "lecture_decide", "run_class",
           "run_student", "team_files"]

BASELINE = "lecture"
"""The row of the lecture's node (run here, unsandboxed: it is the kit's own code)."""

HIDDEN: tuple[Challenge, ...] = (
    Challenge("red, ahead", Scenario("red", 1.2, 8.0), seed=101),
    Challenge("green, to the right", Scenario("green", 1.2, -16.0), seed=102),
    Challenge("blue, to the left", Scenario("blue", 1.1, 18.0), seed=103),
    Challenge("yellow, ahead", Scenario("yellow", 1.3, -4.0), seed=104),
    Challenge("orange, to the left", Scenario("orange", 1.0, 22.0), seed=105),
    Challenge("purple, to the right", Scenario("purple", 1.0, -22.0), seed=106),
    Challenge("red, near", Scenario("red", 0.75, 3.0), seed=107),
    Challenge("blue, far", Scenario("blue", 2.5, 6.0), seed=108),
    Challenge("green, beside the view", Scenario("green", 1.0, 38.0), seed=109),
    Challenge("yellow, at the edge of the view", Scenario("yellow", 0.7, -29.0), seed=110),
    Challenge("red, dim light", Scenario("red", 1.4, 10.0, lighting=DIM), seed=111),
    Challenge("orange, glare", Scenario("orange", 1.2, -8.0, lighting=GLARE), seed=112),
    Challenge("red, orange ball nearby", Scenario("red", 1.2, 12.0, distractor=True,
                                                  distractor_color="orange"), seed=113),
    Challenge("yellow, orange ball nearby", Scenario("yellow", 1.1, -12.0, distractor=True,
                                                     distractor_color="orange"), seed=114),
    Challenge("blue, a smaller blue ball farther", Scenario("blue", 1.0, 6.0, distractor=True),
              seed=115),
    Challenge("green, hidden for a while", Scenario("green", 1.3, 5.0, occlusion_s=(1.0, 3.5)),
              seed=116),
    Challenge("red, rolling away", Scenario("red", 0.8, 0.0, target_velocity=(0.04, 0.0)),
              seed=117),
    Challenge("purple, rolling across", Scenario("purple", 1.2, 10.0, target_velocity=(0.0, -0.04)),
              seed=118),
    Challenge("red, light changes", Scenario("red", 1.5, -6.0, lighting_change_at_s=3.0,
                                             lighting_after=Lighting(ambient=0.3, sun=0.3, exposure=0.7)),
              seed=119),
    Challenge("blue, taken away", Scenario("blue", 1.5, 4.0, vanish_at_s=3.0), seed=120, goal="stay"),
    Challenge("no ball", Scenario("red", 1.0, 0.0, vanish_at_s=0.0), seed=121, goal="stay"),
    Challenge("no red ball, a blue one", Scenario("red", 1.0, 10.0, vanish_at_s=0.0, distractor=True,
                                                  distractor_color="blue"), seed=122, goal="stay"),
)

# Runs inside the sandbox (python -c): the student's module, fed frames over stdin.
WORKER = r"""
import importlib.util, json, os, sys
replies = os.fdopen(os.dup(1), "wb", buffering=0)
requests = os.fdopen(os.dup(0), "rb")
os.dup2(2, 1)                       # the student's prints go to the log, never into the replies
null = os.open(os.devnull, os.O_RDONLY); os.dup2(null, 0)
sys.stdout = sys.stderr
import numpy as np
def reply(obj):
    replies.write((json.dumps(obj) + "\n").encode())
def number(v):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        return {"bad": repr(v)[:60]}
    return float(v)
def encode(out):
    if hasattr(out, "linear_x") and hasattr(out, "angular_z"):
        out = (out.linear_x, out.angular_z)
    if isinstance(out, np.ndarray) and out.ndim == 1:
        out = list(out)
    if isinstance(out, (tuple, list)):
        return [number(v) for v in out]
    return {"bad": repr(out)[:60]}
module = None
n = 0
while True:
    line = requests.readline()
    if not line:
        break
    req = json.loads(line)
    try:
        if req["op"] == "load":
            n += 1
            spec = importlib.util.spec_from_file_location(f"team{n}", "team.py")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            if not callable(getattr(module, "decide", None)):
                raise AttributeError("team.py defines no function decide(frame_bgr, color)")
            reply({"ok": True})
        else:
            h, w = req["shape"]
            frame = np.frombuffer(requests.read(h * w * 3), np.uint8).reshape(h, w, 3).copy()
            reply({"out": encode(module.decide(frame, req["color"]))})
    except BaseException as exc:
        reply({"error": f"{type(exc).__name__}: {exc}"[:300]})
"""


class SandboxedDecide:
    """A student's team.py in its own process (sandboxed when `uid` is given): call it as decide.

    `begin(limit_s)` re-imports the module and starts an episode's clock; a call after the limit
    raises OutOfTime (and the process is stopped). An exception in decide comes back as a
    RuntimeError with the student's message; what it returns comes back as numbers or strings.
    """

    def __init__(self, team_py: Path, uid: int | None = None, log: Path | None = None) -> None:
        from . import sandbox as sb

        self.team_py, self.uid, self.sb = Path(team_py), uid, sb
        base = sb.runtime_base() if uid is not None else None
        self.tmp = Path(tempfile.mkdtemp(prefix="challenge-", dir=base))
        self.log = open(log or os.devnull, "ab")
        self.proc: subprocess.Popen | None = None
        self.deadline = math.inf
        self.dead: str | None = None
        self.load_error: str | None = None

    def _start(self) -> None:
        scratch, runtime = self.tmp / "scratch", self.tmp / "rt"
        shutil.rmtree(scratch, ignore_errors=True)
        scratch.mkdir(parents=True)
        runtime.mkdir(exist_ok=True)
        shutil.copy(self.team_py, scratch / "team.py")
        os.chmod(scratch / "team.py", 0o644)
        if self.uid is not None:
            os.chmod(self.tmp, 0o755)
            os.chown(scratch, self.uid, -1)
            bwrap = shutil.which("bwrap")
            assert bwrap
            argv = [bwrap, *self.sb.bwrap_args(scratch, runtime), *self.sb.as_user(self.uid),
                    self.sb.PYTHON, "-c", WORKER]
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=self.log, preexec_fn=self.sb._limit)
        else:
            self.proc = subprocess.Popen([sys.executable, "-c", WORKER], cwd=scratch,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log)
        self.dead = None

    def _ask(self, request: dict, payload: bytes = b"") -> dict:
        proc = self.proc
        assert proc is not None and proc.stdin is not None and proc.stdout is not None
        try:
            proc.stdin.write((json.dumps(request) + "\n").encode() + payload)
            proc.stdin.flush()
        except (BrokenPipeError, OSError):
            return self._died("the student's process ended")
        fd = proc.stdout.fileno()
        line = b""
        while not line.endswith(b"\n"):
            left = self.deadline - time.monotonic()
            if left <= 0:
                self.stop()
                self.dead = "out of time"
                raise OutOfTime()
            ready, _, _ = select.select([fd], [], [], min(left, 1.0))
            if ready:
                chunk = os.read(fd, 65536)
                if not chunk:
                    return self._died("the student's process ended")
                line += chunk
        return json.loads(line)

    def _died(self, why: str) -> dict:
        self.dead = why
        self.stop()
        return {"error": why}

    def begin(self, limit_s: float) -> str | None:
        """Start an episode: (re)start the process if needed and import team.py afresh; the
        import's error, if any (then every call of this episode raises it)."""
        self.deadline = time.monotonic() + limit_s
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        try:
            got = self._ask({"op": "load"})
        except OutOfTime:
            return "out of time importing team.py"
        self.load_error = got.get("error")
        return self.load_error

    def __call__(self, frame: np.ndarray, color: str) -> Any:
        if self.dead == "out of time":
            raise OutOfTime()
        if self.dead or self.load_error:
            raise RuntimeError(self.dead or self.load_error)
        f = np.ascontiguousarray(frame, np.uint8)
        got = self._ask({"op": "decide", "shape": [f.shape[0], f.shape[1]], "color": color}, f.tobytes())
        if "error" in got:
            raise RuntimeError(got["error"])
        out = got["out"]
        if isinstance(out, dict):
            return out.get("bad", "?")
        return tuple(v.get("bad", "?") if isinstance(v, dict) else v for v in out)

    def stop(self) -> None:
        """Stop the process (and, sandboxed, everything the grader user still runs)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(timeout=10)
        if self.uid is not None:
            self.sb.empty_user(self.uid)

    def close(self) -> None:
        self.stop()
        for s in (self.proc.stdin, self.proc.stdout) if self.proc else ():
            with contextlib.suppress(OSError):
                s.close()
        self.log.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


def lecture_decide(frame_bgr: np.ndarray, color: str) -> tuple[float, float]:
    """The lecture's node's decision (colorlab.tools.lecture): the baseline row."""
    from colorlab.tools.lecture import lecture_callback

    linear, angular, _, _ = lecture_callback(frame_bgr, color)
    return linear, angular


@dataclass
class StudentRun:
    """One student's (or the baseline's) episodes, and the best and worst kept with their frames."""

    student: str
    episodes: list[Episode] = field(default_factory=list)
    error: str | None = None
    best: Episode | None = None
    worst: Episode | None = None

    @property
    def score(self) -> float:
        return round(sum(e.score for e in self.episodes) / len(self.episodes), 1) if self.episodes else 0.0

    @property
    def reached(self) -> int:
        return sum(bool(e.metrics["reached"]) for e in self.episodes)

    def keep(self, ep: Episode) -> None:
        """Add an episode; keep frames only for the best and the worst so far."""
        self.episodes.append(replace(ep, result=None))
        if self.best is None or ep.score > self.best.score:
            self.best = ep
        if self.worst is None or ep.score < self.worst.score:
            self.worst = ep


def team_files(folder: str | Path, assignment: str, work: Path) -> dict[str, Path | str]:
    """student -> team.py (exported into `work` from a notebook when needed), or the reason none.

    Takes nbgrader's (and the class hub's) submitted/<student>/<assignment>/*.ipynb, a folder of
    <student>/<notebook>.ipynb or <student>/team.py, or <student>.py files."""
    from colorlab.tools.export import export, find_notebook

    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"{root}: no such folder of submissions")
    out: dict[str, Path | str] = {}
    for p in sorted(root.iterdir()):
        if p.name.startswith("."):
            continue
        if p.is_file() and p.suffix == ".py":
            out[p.stem] = p
            continue
        if not p.is_dir():
            continue
        if (p / "team.py").is_file():
            out[p.name] = p / "team.py"
            continue
        where = p / assignment if (p / assignment).is_dir() else p
        try:
            done = export(find_notebook(where), work / f"{p.name}.py", student=p.name,
                          assignment=assignment)
            out[p.name] = done.path
        except ValueError as exc:
            out[p.name] = str(exc)
    return out


def run_student(name: str, decide: Callable | SandboxedDecide, challenges: Sequence[Challenge],
                limit_s: float, keep_frames: int = 15, tick: Callable[[], None] = lambda: None,
                **sim_kw: Any) -> StudentRun:
    """Every challenge for one decide; a SandboxedDecide is re-imported before each."""
    run = StudentRun(name)
    for ch in challenges:
        if isinstance(decide, SandboxedDecide):
            decide.begin(limit_s)
        run.keep(run_episode(decide, ch, keep_frames=keep_frames, **sim_kw))
        tick()
    return run


class Progress:
    """A one-line progress bar on stderr (a line per student when stderr is not a terminal)."""

    def __init__(self, total: int, students: int, stream=sys.stderr) -> None:
        self.total, self.students, self.stream = total, students, stream
        self.done = self.students_done = 0
        self.t0 = time.monotonic()
        self.lock = threading.Lock()
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def episode(self) -> None:
        with self.lock:
            self.done += 1
            if self.tty:
                self._draw("\r")

    def student(self, name: str) -> None:
        with self.lock:
            self.students_done += 1
            self._draw("\r" if self.tty else "", f" {name}" if not self.tty else "")
            if not self.tty or self.students_done == self.students:
                self.stream.write("\n")

    def _draw(self, start: str, tail: str = "") -> None:
        frac = self.done / max(1, self.total)
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        el = time.monotonic() - self.t0
        eta = el / frac - el if frac > 0 else 0.0
        self.stream.write(f"{start}[{bar}] {self.done}/{self.total} episodes, {self.students_done}/"
                          f"{self.students} students, {el:.0f} s, about {eta:.0f} s to go{tail}")
        self.stream.flush()


def run_class(teams: dict[str, Path | str], challenges: Sequence[Challenge] = HIDDEN,
              jobs: int = 2, sandbox: bool | None = None, limit_s: float | None = None,
              keep_frames: int = 15, baseline: bool = True, log_dir: Path | None = None,
              stream=sys.stderr, **sim_kw: Any) -> list[StudentRun]:
    """Run every team (and the lecture's baseline) through the challenges; one StudentRun each,
    best score first. sandbox None: when sandbox.check() passes; True: refuse without it."""
    from . import sandbox as sb

    limit = limit_s or float(os.environ.get("COLORLAB_CELL_TIMEOUT", "60"))
    caps = sb.check(max(1, jobs)) if sandbox is not False else None
    if sandbox is True and caps is not None and not caps.ok:
        raise RuntimeError("sandbox on: refusing to run student code, this machine cannot give it: "
                           + "; ".join(caps.missing))
    use_sandbox = bool(caps and caps.ok)
    names = ([BASELINE] if baseline else []) + list(teams)
    progress = Progress(len(names) * len(challenges), len(names), stream)
    if not use_sandbox:
        stream.write("warning: no sandbox here (sandbox.check): student code runs unisolated\n")

    def one(name: str) -> StudentRun:
        if name == BASELINE and baseline:
            run = run_student(name, lecture_decide, challenges, limit, keep_frames, progress.episode,
                              **sim_kw)
            progress.student(name)
            return run
        team = teams[name]
        if isinstance(team, str):
            for _ in challenges:
                progress.episode()
            progress.student(name)
            return StudentRun(name, error=team)
        with contextlib.ExitStack() as stack:
            uid = stack.enter_context(sb.lease()) if use_sandbox else None
            proxy = SandboxedDecide(team, uid, (log_dir / f"{name}.log") if log_dir else None)
            stack.callback(proxy.close)
            run = run_student(name, proxy, challenges, limit, keep_frames, progress.episode, **sim_kw)
        progress.student(name)
        return run

    with ThreadPoolExecutor(max(1, jobs), thread_name_prefix="colorlab-challenge") as pool:
        runs = list(pool.map(one, names))
    return sorted(runs, key=lambda r: (r.error is not None, -r.score, r.student))

