"""From a mask to one target: clean the mask, find the largest blob, measure it with moments."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ._validate import check_mask

__all__ = ["Blob", "clean_mask", "find_contours", "largest_blob", "largest_contour", "measure"]


@dataclass(frozen=True)
class Blob:
    """One connected region of a mask: contour area (pixels), centroid (cx, cy) and bbox (x, y, w, h)."""

    area: float
    cx: int
    cy: int
    bbox: tuple[int, int, int, int]
    contour: np.ndarray = field(repr=False, compare=False)

    def scaled(self, factor: float) -> Blob:
        """The same blob measured in an image `factor` times larger (for process_scale)."""
        if factor == 1.0:
            return self
        x, y, w, h = self.bbox
        return Blob(
            area=self.area * factor * factor,
            cx=int(self.cx * factor),
            cy=int(self.cy * factor),
            bbox=(int(x * factor), int(y * factor), int(round(w * factor)), int(round(h * factor))),
            contour=(self.contour * factor).astype(np.int32),
        )


def _int_param(value: int, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or int(value) != value or not low <= int(value) <= high:
        raise ValueError(f"{name} must be a whole number in {low}-{high}, got {value!r}")
    return int(value)


def clean_mask(mask: np.ndarray, kernel: int = 5, erode: int = 1, dilate: int = 2) -> np.ndarray:
    """Erode then dilate with a kernel x kernel square: specks vanish, the real object grows back.

    The lecture's defaults (5, 1, 2) dilate once more than they erode, so blobs end up slightly
    larger than the raw mask.

    >>> m = np.zeros((20, 20), np.uint8); m[5:15, 5:15] = 255; m[0, 0] = 255
    >>> int(clean_mask(m)[0, 0]), int(clean_mask(m)[10, 10])
    (0, 255)
    """
    mask = check_mask(mask)
    k = _int_param(kernel, "kernel", 1, 99)
    e = _int_param(erode, "erode", 0, 50)
    d = _int_param(dilate, "dilate", 0, 50)
    se = np.ones((k, k), np.uint8)
    out = cv2.erode(mask, se, iterations=e) if e else mask.copy()
    return cv2.dilate(out, se, iterations=d) if d else out


def find_contours(mask: np.ndarray) -> list[np.ndarray]:
    """Outer contours of the white regions (RETR_EXTERNAL: holes are ignored)."""
    mask = check_mask(mask)
    # findContours returns (image, contours, hierarchy) on OpenCV 3 and (contours, hierarchy) since 4.
    result = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    return list(result[-2])


def largest_contour(mask: np.ndarray) -> np.ndarray | None:
    """The contour with the largest area (the first one on ties, like Python's max), or None."""
    contours = find_contours(mask)
    if not contours:
        return None
    return max(contours, key=cv2.contourArea)


def measure(contour: np.ndarray) -> Blob | None:
    """Area, centroid and bbox of one contour; None when m00 is 0 (a line or a point has no centre)."""
    m = cv2.moments(contour)
    if m["m00"] == 0:
        return None
    # int() truncates like the lecture; both coordinates are non-negative, so it is a floor.
    cx = int(m["m10"] / m["m00"])
    cy = int(m["m01"] / m["m00"])
    x, y, w, h = cv2.boundingRect(contour)
    return Blob(float(cv2.contourArea(contour)), cx, cy, (int(x), int(y), int(w), int(h)), contour)


def largest_blob(mask: np.ndarray, min_area: float = 0.0) -> Blob | None:
    """The largest blob of the mask if its area is at least `min_area`, else None.

    >>> m = np.zeros((100, 100), np.uint8); m[10:30, 40:80] = 255
    >>> b = largest_blob(m); (b.cx, b.cy, b.bbox)
    (59, 19, (40, 10, 40, 20))
    """
    if not np.isfinite(min_area) or min_area < 0:
        raise ValueError(f"min_area must be a finite number >= 0, got {min_area!r}")
    contour = largest_contour(mask)
    if contour is None or cv2.contourArea(contour) < min_area:
        return None
    return measure(contour)
