"""The lecture's image_callback, transcribed as a plain function. A baseline, not a step.

It exists only so tests can prove Follower matches the lecture decision for decision and so
`colorlab bench` can time the lecture's work. Nothing in the kit's data path calls it.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["lecture_callback", "LECTURE_RANGES"]

LECTURE_RANGES = {
    "red": [((0, 100, 80), (10, 255, 255)), ((170, 100, 80), (180, 255, 255))],
    "green": [((40, 80, 80), (85, 255, 255))],
    "blue": [((95, 80, 80), (130, 255, 255))],
    "yellow": [((20, 100, 100), (35, 255, 255))],
}


def lecture_callback(
    frame_bgr: np.ndarray,
    target_color: str = "red",
    linear_speed: float = 0.08,
    angular_gain: float = 0.004,
    min_area: float = 800,
    stop_area: float = 18000,
    max_angular_speed: float = 0.8,
    image_center_tolerance: int = 40,
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(linear.x, angular.z, debug_frame, mask) exactly as the lecture's node computes them."""
    frame = cv2.flip(frame_bgr, -1)
    height, width, _ = frame.shape
    image_center_x = width // 2
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    # The lecture falls back to red for unknown colors; the kit rejects them instead.
    bands = LECTURE_RANGES.get(target_color, LECTURE_RANGES["red"])
    mask = None
    for lo, hi in bands:
        m = cv2.inRange(hsv, np.array(lo), np.array(hi))
        mask = m if mask is None else cv2.bitwise_or(mask, m)
    kernel = np.ones((5, 5), np.uint8)
    mask = cv2.erode(mask, kernel, iterations=1)
    mask = cv2.dilate(mask, kernel, iterations=2)
    contours = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[-2]
    debug_frame = frame.copy()
    if len(contours) == 0:
        return 0.0, 0.0, debug_frame, mask
    largest = max(contours, key=cv2.contourArea)
    area = cv2.contourArea(largest)
    if area < min_area:
        return 0.0, 0.0, debug_frame, mask
    moments = cv2.moments(largest)
    if moments["m00"] == 0:
        return 0.0, 0.0, debug_frame, mask
    cx = int(moments["m10"] / moments["m00"])
    cy = int(moments["m01"] / moments["m00"])
    error_x = cx - image_center_x
    x, y, w, h = cv2.boundingRect(largest)
    cv2.rectangle(debug_frame, (x, y), (x + w, y + h), (0, 255, 0), 2)
    cv2.circle(debug_frame, (cx, cy), 8, (0, 0, 255), -1)
    cv2.line(debug_frame, (image_center_x, 0), (image_center_x, height), (255, 0, 0), 2)
    cv2.putText(debug_frame, f"area: {int(area)} error_x: {error_x}", (20, 40),
                cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 255, 255), 2)
    if abs(error_x) > image_center_tolerance:
        angular_z = -angular_gain * error_x
        angular_z = max(min(angular_z, max_angular_speed), -max_angular_speed)
    else:
        angular_z = 0.0
    linear_x = linear_speed if area < stop_area else 0.0
    return linear_x, angular_z, debug_frame, mask
