"""Turning toward the target (P-control with a deadband) and driving until it looks big enough."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["clamp", "Command", "drive", "MAX_ANGULAR_Z", "MAX_LINEAR_X", "steer", "STOP"]

MAX_LINEAR_X = 0.22
"""TurtleBot3 Burger's top linear speed, m/s."""
MAX_ANGULAR_Z = 2.84
"""TurtleBot3 Burger's top angular speed, rad/s."""


def _finite(value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return 0.0
    return v if math.isfinite(v) else 0.0


def clamp(value: float, limit: float) -> float:
    """`value` limited to [-limit, limit]; NaN or infinity becomes 0.0 (stopping is the safe side)."""
    v = _finite(value)
    return max(min(v, limit), -limit)


@dataclass(frozen=True)
class Command:
    """A velocity command, always finite and inside the Burger's limits (clamped on creation).

    >>> Command(1.0, float("nan"))
    Command(linear_x=0.22, angular_z=0.0)
    """

    linear_x: float = 0.0
    angular_z: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "linear_x", clamp(self.linear_x, MAX_LINEAR_X))
        object.__setattr__(self, "angular_z", clamp(self.angular_z, MAX_ANGULAR_Z))

    @property
    def is_stop(self) -> bool:
        return self.linear_x == 0.0 and self.angular_z == 0.0


STOP = Command(0.0, 0.0)


def steer(
    error_x: float,
    gain: float,
    tolerance: float,
    max_speed: float,
    sign: int = 1,
) -> float:
    """angular.z for a target `error_x` pixels right of centre: -sign * gain * error_x.

    ROS turns counter-clockwise for positive angular.z, and image x grows to the right, so a
    target on the right (error_x > 0) needs a negative turn: hence the minus. Inside the
    deadband (|error_x| <= tolerance) the robot does not turn; outside, the result is saturated
    at max_speed (and the Burger's 2.84 rad/s).

    >>> steer(100, 0.004, 40, 0.8)
    -0.4
    >>> steer(30, 0.004, 40, 0.8)
    0.0
    """
    e = _finite(error_x)
    if abs(e) <= _finite(tolerance):
        return 0.0
    limit = min(abs(_finite(max_speed)), MAX_ANGULAR_Z)
    # (-sign * gain) first: with sign=1 this is the lecture's -gain * error_x, bit for bit.
    return clamp((-sign * _finite(gain)) * e, limit)


def drive(
    area: float,
    stop_area: float,
    speed: float,
    hysteresis: float = 0.0,
    arrived: bool = False,
) -> float:
    """linear.x: `speed` while the target's area is below stop_area, else 0.

    With hysteresis h > 0 a robot that has `arrived` only sets off again once the area falls
    below stop_area * (1 - h), so noise at the edge does not make it lurch back and forth.

    >>> drive(17999, 18000, 0.08), drive(18000, 18000, 0.08)
    (0.08, 0.0)
    """
    try:
        a = float(area)
    except (TypeError, ValueError):
        return 0.0
    if not math.isfinite(a):
        return 0.0  # an unmeasurable area must never mean "far away, keep driving"
    threshold = _finite(stop_area)
    if arrived and hysteresis > 0:
        threshold *= 1.0 - _finite(hysteresis)
    return clamp(speed, MAX_LINEAR_X) if a < threshold else 0.0
