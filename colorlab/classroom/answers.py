"""Answer checks: strict comparisons for the exercises' test cells.

The asserts refuse look-alikes (an object whose == always says True, a float mask, a list) with
a message that says what was expected, and accept any correct implementation within tolerance.
"""

from __future__ import annotations

import math
from numbers import Real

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


__all__ = ["assert_mask", "assert_none", "assert_number"]
