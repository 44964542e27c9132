"""The follower challenge: a student's decide(frame_bgr, color) drives the simulated Burger through
seeded scenarios, scored by what the robot does (docs/en/challenge.md defines every metric).

    Challenge(name, Scenario, seed) --run_episode(decide)--> Episode(metrics, score, SimResult)

The commands pass through colorlab.policy's rules first, as on the robot: clamped to the Burger's
limits, a stop for NaN, a non-number or an exception (each counted as a bad command). PUBLIC are
the scenarios students see (ex6); the class challenge's hidden ones live with the grader.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..control import STOP, Command
from ..policy import SafePolicy
from .scene import Lighting
from .sim import Scenario, SimResult, simulate

__all__ = [
    "Challenge", "Episode", "OutOfTime", "PUBLIC", "REACH_M", "FACING_DEG", "episode_metrics",
    "run_episode", "score_of", "shorter",
]

REACH_M = (0.15, 0.6)
"""Reached: stopped with the ball's centre this far from the camera, m."""
FACING_DEG = 8.0
"""...and the ball within this many degrees of straight ahead."""
DURATION_S = 20.0

DIM = Lighting(ambient=0.22, sun=0.2, exposure=0.6)
GLARE = Lighting(sun=1.0, specular=0.9, exposure=1.35)


class OutOfTime(BaseException):
    """A decide that used up its episode's time (raised by the grader's sandboxed decide; a
    BaseException, so the policy's safety does not count it as the student's error)."""


@dataclass(frozen=True)
class Challenge:
    """One scenario of the challenge: what happens, the random seed of its frames, how long."""

    name: str
    scenario: Scenario
    seed: int = 0
    duration_s: float = DURATION_S
    goal: str = "reach"
    """'reach' (stop in front of the ball, facing it) or 'stay' (no ball to follow: end at rest,
    having driven less than 0.5 m)."""


@dataclass(frozen=True)
class Episode:
    """One run of one scenario: the metrics (a flat dict, the CSV's columns), its score, the run."""

    challenge: Challenge
    metrics: dict[str, Any]
    score: float
    result: SimResult | None = field(default=None, repr=False)


PUBLIC: tuple[Challenge, ...] = (
    Challenge("red ball ahead", Scenario("red", 1.0, 5.0), seed=1),
    Challenge("blue ball to the side", Scenario("blue", 1.1, 26.0), seed=2),
    Challenge("green ball in dim light", Scenario("green", 1.3, -12.0, lighting=DIM), seed=3),
    Challenge("red ball, orange ball beside it", Scenario("red", 1.2, -10.0, distractor=True,
                                                          distractor_color="orange"), seed=4),
    Challenge("no ball at all", Scenario("yellow", 1.0, 0.0, vanish_at_s=0.0), seed=5, goal="stay"),
)


def _rest(v: tuple[float, float]) -> bool:
    return abs(v[0]) < 0.005 and abs(v[1]) < 0.01


def episode_metrics(result: SimResult, challenge: Challenge, bad_commands: int = 0,
                    timed_out: bool = False) -> dict[str, Any]:
    """The challenge's metrics of one run (see docs/en/challenge.md):

    reached, time_to_stop_s (when the robot came to rest for good; None if it never did),
    path_m, oscillation_per_s (sign changes of the commanded angular.z per second), collided,
    bad_commands (NaN, non-numbers, errors, beyond the limits), final_distance_m, final_bearing_deg.
    """
    frames = [f for f in result.log if f.reason != "frame timeout"]
    p = result.path
    path_m = float(np.hypot(np.diff(p[:, 1]), np.diff(p[:, 2])).sum()) if len(p) > 1 else 0.0
    duration = float(p[-1, 0]) if len(p) else 0.0
    m = result.metrics
    at_rest = m.stopped
    stop_t = None
    if at_rest and frames:
        stop_t = frames[0].t
        for f in frames:
            if not _rest(f.velocity):
                stop_t = None
            elif stop_t is None:
                stop_t = f.t
    signs = [math.copysign(1, f.command.angular_z) for f in frames if f.command.angular_z != 0.0]
    changes = sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b)
    last = frames[-1] if frames else None
    dist = last.distance_m if last else math.nan
    bearing = last.bearing_deg if last else math.nan
    moving = result.scenario.target_velocity != (0.0, 0.0)
    if challenge.goal == "stay":
        reached = at_rest and path_m < 0.5 and not m.collided
    else:
        facing = not math.isnan(bearing) and abs(bearing) <= FACING_DEG
        near = not math.isnan(dist) and REACH_M[0] <= dist <= REACH_M[1]
        reached = facing and near and not m.collided and (at_rest or moving)
    return {
        "reached": bool(reached and not timed_out),
        "time_to_stop_s": None if stop_t is None else round(stop_t, 3),
        "path_m": round(path_m, 3),
        "oscillation_per_s": round(changes / duration, 3) if duration > 0 else 0.0,
        "collided": bool(m.collided),
        "bad_commands": int(bad_commands),
        "final_distance_m": None if math.isnan(dist) else round(dist, 3),
        "final_bearing_deg": None if math.isnan(bearing) else round(bearing, 2),
        "timed_out": bool(timed_out),
        "duration_s": round(duration, 3),
    }


def score_of(metrics: dict[str, Any], duration_s: float = DURATION_S) -> float:
    """0-100 for one episode: 0 unless reached (and no collision); then 60, plus up to 20 for
    stopping early, plus up to 20 for a steady heading, minus 2 a bad command (at most 20)."""
    if not metrics["reached"] or metrics["collided"] or metrics["timed_out"]:
        return 0.0
    t = metrics["time_to_stop_s"]
    quick = 1.0 - min(1.0, t / duration_s) if t is not None else 0.5
    steady = max(0.0, 1.0 - metrics["oscillation_per_s"] / 2.0)
    s = 60 + 20 * quick + 20 * steady - min(20, 2 * metrics["bad_commands"])
    return round(max(0.0, min(100.0, s)), 1)


def run_episode(decide: Callable[[np.ndarray, str], Any], challenge: Challenge, keep_frames: int = 0,
                **sim_kw: Any) -> Episode:
    """Run one scenario with `decide` driving (through colorlab.policy's checks, no time budget:
    the grader limits an episode's wall time instead). `sim_kw` go to simulate."""
    sc = challenge.scenario
    safe = SafePolicy(decide, sc.target_color, budget_s=math.inf)
    bad = {"n": 0, "timed_out": False}

    def policy(frame: np.ndarray) -> Command:
        try:
            v = safe.step(frame)
        except OutOfTime:             # the sandboxed decide ran out of the episode's time
            bad["timed_out"] = True
            return STOP
        bad["n"] += v.problem is not None
        return v.command

    kw = dict(duration_s=challenge.duration_s, seed=challenge.seed, keep_frames=keep_frames)
    kw.update(sim_kw)
    result = simulate(scenario=sc, policy=policy, **kw)
    metrics = episode_metrics(result, challenge, bad["n"], bad["timed_out"])
    return Episode(challenge, metrics, score_of(metrics, challenge.duration_s), result)


def shorter(challenges: Sequence[Challenge], duration_s: float) -> list[Challenge]:
    """The same scenarios, each at most `duration_s` long (for quick checks)."""
    return [replace(c, duration_s=min(c.duration_s, duration_s)) for c in challenges]
