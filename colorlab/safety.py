"""Safety rules shared by the node and the simulator: a robot keeps its last /cmd_vel until told
otherwise, so silence from the camera must turn into an explicit stop."""

from __future__ import annotations

import math

from .control import STOP, Command

__all__ = ["FrameWatchdog", "truncate_like_turtlebot3"]


class FrameWatchdog:
    """Says when no frame has arrived for longer than `timeout` seconds.

    Time is passed in (seconds, any monotonic clock), so the same rule runs on a ROS timer and in
    the simulator's clock.

    >>> w = FrameWatchdog(0.5); w.frame(10.0)
    >>> w.expired(10.4), w.expired(10.6)
    (False, True)
    """

    def __init__(self, timeout: float, start: float | None = None) -> None:
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise ValueError(f"frame timeout must be a positive number of seconds, got {timeout!r}")
        self.timeout = float(timeout)
        self.last: float | None = start

    def frame(self, now: float) -> None:
        """Record that a frame arrived at `now`."""
        self.last = now

    def expired(self, now: float) -> bool:
        """True when no frame arrived within the timeout (or none ever arrived since `start`)."""
        return self.last is None or now - self.last > self.timeout


def truncate_like_turtlebot3(cmd: Command, step: float = 0.01) -> Command:
    """The command as turtlebot3_node applies it: each component truncated toward zero to 0.01."""
    def t(v: float) -> float:
        return math.trunc(round(v / step, 9)) * step

    return Command(t(cmd.linear_x), t(cmd.angular_z)) if not cmd.is_stop else STOP
