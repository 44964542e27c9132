"""Answer checks: strict comparisons for the exercises' test cells.

The asserts refuse look-alikes (an object whose == always says True, a float mask, a list) with
a message that says what was expected, and accept any correct implementation within tolerance.
"""

from __future__ import annotations

import math
from numbers import Real

import cv2
import numpy as np


def assert_mask(result: object, expected: np.ndarray, name: str = "mask") -> None:
    """`result` must be a uint8 ndarray of expected's shape, holding only 0 and 255, equal to it."""
    if not isinstance(result, np.ndarray):
        raise AssertionError(f"{name}: expected a numpy array, got {type(result).__name__}")
    if result.dtype != np.uint8:
        raise AssertionError(f"{name}: expected dtype uint8, got {result.dtype}")
    if result.shape != expected.shape:
        raise AssertionError(f"{name}: expected shape {expected.shape}, got {result.shape}")
    values = set(np.unique(result).tolist())
    if not values <= {0, 255}:
        raise AssertionError(f"{name}: a mask holds only 0 and 255, found {sorted(values)[:6]}")
    wrong = int(np.count_nonzero(result != expected))
    if wrong:
        raise AssertionError(f"{name}: {wrong} of {result.size} pixels differ from the expected mask")


def assert_number(result: object, expected: float, tol: float = 1e-9, name: str = "value") -> None:
    """`result` must be a real, finite number (not a bool) within tol of expected."""
    if isinstance(result, bool) or not isinstance(result, (Real, np.integer, np.floating)):
        raise AssertionError(f"{name}: expected a number, got {type(result).__name__}")
    value = float(result)
    if not math.isfinite(value):
        raise AssertionError(f"{name}: expected a finite number, got {value}")
    if abs(value - expected) > tol:
        raise AssertionError(f"{name}: expected {expected} (within {tol}), got {value}")


def assert_none(result: object, name: str = "result") -> None:
    if result is not None:
        raise AssertionError(f"{name}: expected None, got {result!r}")


def _references(mask: np.ndarray, only: str = "") -> list[tuple[float, float, float]]:
    """The largest region measured two accepted ways: its outer contour (contourArea, contour
    moments) and its pixels (connected components). None when the method finds nothing."""
    refs: list[tuple[float, float, float]] = []
    contours = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[-2]
    if contours:
        c = max(contours, key=cv2.contourArea)
        m = cv2.moments(c)
        if m["m00"] > 0:
            refs.append((float(cv2.contourArea(c)), m["m10"] / m["m00"], m["m01"] / m["m00"]))
    if only == "contour":
        return refs
    n, labels, stats, cents = cv2.connectedComponentsWithStats((mask > 0).astype(np.uint8), connectivity=8)
    if n > 1:
        i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        refs.append((float(stats[i, cv2.CC_STAT_AREA]), float(cents[i][0]), float(cents[i][1])))
    return refs


def assert_blob(result: object, mask: np.ndarray, min_area: float = 0) -> None:
    """`result` must be the largest region of `mask` as (area, cx, cy), or None when there is none
    of at least min_area px. Two ways of measuring are accepted (contours and moments, or
    pixels as connected components count them): area within 8 % + 4 px, centroid within 1.5 px."""
    contour_ref = next(iter(_references(mask, "contour")), None)
    pool = [r for r in _references(mask) if r[0] >= min_area]
    none_ok = contour_ref is None or contour_ref[0] < min_area  # the lecture's answer is None

    if result is None:
        if none_ok:
            return
        raise AssertionError("expected (area, cx, cy), got None")
    if not isinstance(result, tuple) or len(result) != 3:
        raise AssertionError(f"expected (area, cx, cy) or None, got {type(result).__name__}")
    for v, nm in zip(result, ("area", "cx", "cy"), strict=True):
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float, np.integer, np.floating))
            or not math.isfinite(float(v))
        ):
            raise AssertionError(f"{nm}: expected a finite number, got {type(v).__name__}")
    if not pool:
        raise AssertionError(f"expected None (no region of at least {min_area} px), got {result!r}")
    area, cx, cy = (float(v) for v in result)
    for ra, rx, ry in pool:  # any accepted method: a line measured by its pixels included
        if abs(area - ra) <= 0.08 * ra + 4 and abs(cx - rx) <= 1.5 and abs(cy - ry) <= 1.5:
            return
    ra, rx, ry = pool[0]
    raise AssertionError(
        f"expected about ({ra:.0f}, {rx:.1f}, {ry:.1f}) (area within 8 %, "
        f"centroid within 1.5 px), got ({area:.1f}, {cx:.1f}, {cy:.1f})"
    )


__all__ = ["assert_blob", "assert_mask", "assert_none", "assert_number"]
