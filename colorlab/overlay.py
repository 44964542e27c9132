"""The debug image: what the robot sees and why it moves."""

from __future__ import annotations

import cv2
import numpy as np

from .follower import Step

__all__ = ["overlay"]

GREEN, RED, BLUE, YELLOW = (0, 255, 0), (0, 0, 255), (255, 0, 0), (0, 255, 255)


def overlay(frame: np.ndarray | None, step: Step) -> np.ndarray:
    """A copy of the frame with the lecture's drawings: target box (green), centroid (red dot),
    image centre line (blue) and 'area / error_x' text (yellow). BGR in, BGR out.

    `frame` defaults to step.image, the oriented frame the follower worked on. When there is no
    target the lecture draws nothing; the kit writes the reason instead.
    """
    out = (step.image if frame is None else frame).copy()
    height, width = out.shape[:2]
    center_x = width // 2
    blob = step.blob
    if blob is None:
        cv2.putText(out, f"{step.reason} area: {int(step.area)}", (20, 40),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.7, YELLOW, 2)
        return out
    x, y, w, h = blob.bbox
    cv2.rectangle(out, (x, y), (x + w, y + h), GREEN, 2)
    cv2.circle(out, (blob.cx, blob.cy), 8, RED, -1)
    cv2.line(out, (center_x, 0), (center_x, height), BLUE, 2)
    cv2.putText(out, f"area: {int(blob.area)} error_x: {step.error_x}", (20, 40),
                cv2.FONT_HERSHEY_SIMPLEX, 0.7, YELLOW, 2)
    return out
