"""From a mask to one target: clean the mask, find the largest blob, measure it with moments."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np

from ._validate import check_mask

__all__ = [
    "Blob", "clean_mask", "clean_region", "contours_in", "find_contours", "largest_blob",
    "largest_contour", "measure", "pick_largest", "Region", "square",
]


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
    return clean_region(mask, square(k), e, d)[0]


@lru_cache(maxsize=32)
def square(k: int) -> np.ndarray:
    """The k x k structuring element of ones (read-only, shared)."""
    se = np.ones((k, k), np.uint8)
    se.setflags(write=False)
    return se


Region = tuple[int, int, int, int]
"""(x0, y0, x1, y1): a window of a mask outside which every pixel is 0."""


def _morph(mask: np.ndarray, se: np.ndarray, erode: int, dilate: int) -> np.ndarray:
    out = cv2.erode(mask, se, iterations=erode) if erode else mask.copy()
    return cv2.dilate(out, se, iterations=dilate) if dilate else out


def _mirror(r: Region, width: int, height: int, code: int) -> Region:
    x0, y0, x1, y1 = r
    if code in (1, -1):
        x0, x1 = width - x1, width - x0
    if code in (0, -1):
        y0, y1 = height - y1, height - y0
    return x0, y0, x1, y1


def clean_region(mask: np.ndarray, se: np.ndarray, erode: int, dilate: int,
                 flip: int | None = None) -> tuple[np.ndarray, Region | None]:
    """clean_mask without the checks, working only near the white pixels; optionally flipped.

    Returns the cleaned mask (turned by cv2.flip code `flip` if given) and the window holding
    all its white pixels (None when it is all black). Erosion and dilation of all-black pixels
    stay black, so morphology on a window padded by more than the kernel's reach gives exactly
    the full-frame result; and with an odd kernel, which is symmetric about its centre, it
    commutes with flips, so only the small window needs turning, not the frame.
    """
    height, width = mask.shape
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return np.zeros_like(mask), None
    k = max(se.shape)
    if flip is not None and k % 2 == 0:
        return clean_region(cv2.flip(mask, flip), se, erode, dilate)
    pad = k * (erode + dilate) + 1
    r = (max(0, x - pad), max(0, y - pad), min(width, x + w + pad), min(height, y + h + pad))
    x0, y0, x1, y1 = r
    if (x1 - x0) * (y1 - y0) > 0.6 * width * height:
        out = _morph(mask, se, erode, dilate)
        return (out, (0, 0, width, height)) if flip is None else (cv2.flip(out, flip), (0, 0, width, height))
    part = _morph(mask[y0:y1, x0:x1], se, erode, dilate)
    if flip is not None:
        part = cv2.flip(part, flip)
        x0, y0, x1, y1 = r = _mirror(r, width, height, flip)
    out = np.zeros_like(mask)
    out[y0:y1, x0:x1] = part
    return out, r


def find_contours(mask: np.ndarray) -> list[np.ndarray]:
    """Outer contours of the white regions (RETR_EXTERNAL: holes are ignored)."""
    mask = check_mask(mask)
    return contours_in(mask, (0, 0, mask.shape[1], mask.shape[0]))


def contours_in(mask: np.ndarray, region: Region | None) -> list[np.ndarray]:
    """find_contours without the checks, looking only inside `region` (all black outside it).

    The same contours, in the same order, as on the whole mask: findContours treats the image
    edge as black, and a region's edge is black by its definition.
    """
    if region is None:
        return []
    x0, y0, x1, y1 = region
    # findContours returns (image, contours, hierarchy) on OpenCV 3 and (contours, hierarchy) since 4.
    result = cv2.findContours(mask[y0:y1, x0:x1], cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE,
                              offset=(x0, y0))
    return list(result[-2])


def largest_contour(mask: np.ndarray) -> np.ndarray | None:
    """The contour with the largest area (the first one on ties, like Python's max), or None."""
    return pick_largest(find_contours(mask))


def pick_largest(contours: list[np.ndarray]) -> np.ndarray | None:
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
