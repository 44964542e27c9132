"""Replaying a recorded bag through the Follower: what would the robot have commanded?"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from ..classroom.lang import tr
from ..config import CAMERA_TOPIC, FollowerConfig
from ..follower import Follower
from ..world.data import frames_from_bag

__all__ = ["plot", "replay", "ReplayRow", "summary"]


@dataclass(frozen=True)
class ReplayRow:
    t: float
    """Seconds from the bag's first frame."""
    reason: str
    area: float
    error_x: int | None
    linear_x: float
    angular_z: float


def replay(path: str | Path, config: FollowerConfig | None = None,
           topic: str = CAMERA_TOPIC) -> list[ReplayRow]:
    """Run the Follower over every frame of `topic` in the bag, in order."""
    follower = Follower(config or FollowerConfig())
    rows: list[ReplayRow] = []
    t0 = None
    for stamp, frame in frames_from_bag(path, topic):
        t0 = stamp if t0 is None else t0
        step = follower.step(frame)
        rows.append(ReplayRow((stamp - t0) / 1e9, str(step.reason), step.area, step.error_x,
                              step.command.linear_x, step.command.angular_z))
    if not rows:
        raise ValueError(f"{path}: no frames on {topic}")
    return rows


def summary(rows: list[ReplayRow]) -> str:
    """One line: how many frames, how often each reason, the range of angular.z (in the
    notebook's language)."""
    reasons = Counter(r.reason for r in rows)
    turning = [r.angular_z for r in rows if r.angular_z]
    return (tr("{n} frames over {t:.1f} s", n=len(rows), t=rows[-1].t) + "; "
            + ", ".join(f"{tr(k)}: {v}" for k, v in reasons.most_common())
            + (tr("; angular.z from {lo:+.2f} to {hi:+.2f} rad/s", lo=min(turning), hi=max(turning))
               if turning else ""))


def plot(rows: list[ReplayRow], ax=None):
    """Commanded linear.x and angular.z against bag time."""
    import matplotlib.pyplot as plt

    from ..classroom.plots import korean_font

    korean_font()                   # the title and axis speak the notebook's language
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3))
    t = [r.t for r in rows]
    ax.step(t, [r.angular_z for r in rows], where="post", label="angular.z (rad/s)")
    ax.step(t, [r.linear_x for r in rows], where="post", label="linear.x (m/s)")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set_xlabel(tr("bag time (s)"))
    ax.set_title(tr("what the robot would have commanded"))
    ax.legend(fontsize="small")
    return ax
