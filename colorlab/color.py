"""Colors in HSV: ranges that may wrap through hue 0, the presets, and masks.

OpenCV stores hue of 8-bit images as 0-179 (degrees / 2) so that it fits in one byte. Red sits at
both ends of that scale, which is why a red range either has two bands or wraps through 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from ._validate import check_bgr, check_hsv

__all__ = [
    "color_mask", "ColorSpec", "HSV_LIMITS", "HSVRange", "HUE_MAX", "PRESETS", "resolve", "to_hsv",
]

HUE_MAX = 179
"""Largest hue OpenCV produces for 8-bit images (0-179). 180 is accepted as an upper bound, as
the lecture writes it, and selects exactly what 179 selects."""

HSV_LIMITS = (HUE_MAX + 1, 255, 255)
"""The largest h, s, v a range may name (h 180 as the lecture writes it; s and v 0-255)."""


def _triple(value: Sequence[int], what: str) -> tuple[int, int, int]:
    try:
        items = [v for v in value]
    except TypeError:
        raise ValueError(f"{what}: expected three numbers (h, s, v), got {value!r}") from None
    if len(items) != 3:
        raise ValueError(f"{what}: expected three numbers (h, s, v), got {value!r}")
    out = []
    for v, label, top in zip(items, "hsv", HSV_LIMITS, strict=True):
        if isinstance(v, bool) or not float(v).is_integer():
            raise ValueError(f"{what}: {label}={v!r} must be a whole number")
        iv = int(v)
        if not 0 <= iv <= top:
            hint = " (OpenCV hue is 0-179 for 8-bit images)" if label == "h" else ""
            raise ValueError(f"{what}: {label}={iv} is outside 0-{top}{hint}")
        out.append(iv)
    return out[0], out[1], out[2]


@dataclass(frozen=True)
class HSVRange:
    """An inclusive HSV box. A low hue above the high hue wraps through 0 (e.g. red 170 -> 10).

    >>> HSVRange((170, 100, 80), (10, 255, 255)).wraps
    True
    """

    lower: tuple[int, int, int]
    upper: tuple[int, int, int]

    def __post_init__(self) -> None:
        lo = _triple(self.lower, "HSVRange lower")
        hi = _triple(self.upper, "HSVRange upper")
        if lo[1] > hi[1] or lo[2] > hi[2]:
            raise ValueError(
                f"HSVRange: lower s, v must not exceed upper s, v (got lower={lo}, upper={hi}); "
                "only hue may wrap"
            )
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @property
    def wraps(self) -> bool:
        """True when the hue interval passes through 0 (low hue above high hue)."""
        return self.lower[0] > self.upper[0]

    def bands(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The non-wrapping (lower, upper) arrays for cv2.inRange that together cover this range."""
        lo, hi = self.lower, self.upper
        if not self.wraps:
            return [(np.array(lo), np.array(hi))]
        return [
            (np.array(lo), np.array((HUE_MAX, hi[1], hi[2]))),
            (np.array((0, lo[1], lo[2])), np.array(hi)),
        ]

    def contains(self, h: int, s: int, v: int) -> bool:
        """Whether one HSV pixel lies in the range (same rule as color_mask)."""
        lo, hi = self.lower, self.upper
        if not (lo[1] <= s <= hi[1] and lo[2] <= v <= hi[2]):
            return False
        if self.wraps:
            return h >= lo[0] or h <= hi[0]
        return lo[0] <= h <= hi[0]

    def __str__(self) -> str:
        return f"HSVRange(lower={self.lower}, upper={self.upper})"


# The lecture's four colors, with its exact numbers; orange and purple are the kit's own, chosen to
# sit between the lecture's red/yellow and blue/red bands.
PRESETS: dict[str, tuple[HSVRange, ...]] = {
    "red": (HSVRange((0, 100, 80), (10, 255, 255)), HSVRange((170, 100, 80), (180, 255, 255))),
    "green": (HSVRange((40, 80, 80), (85, 255, 255)),),
    "blue": (HSVRange((95, 80, 80), (130, 255, 255)),),
    "yellow": (HSVRange((20, 100, 100), (35, 255, 255)),),
    "orange": (HSVRange((11, 120, 100), (19, 255, 255)),),
    "purple": (HSVRange((135, 60, 60), (165, 255, 255)),),
}

ColorSpec = str | HSVRange | Iterable[HSVRange]


def resolve(spec: ColorSpec) -> tuple[HSVRange, ...]:
    """Turn a preset name, one HSVRange or several into a tuple of HSVRange."""
    if isinstance(spec, str):
        key = spec.strip().lower()
        if key not in PRESETS:
            raise ValueError(
                f"unknown color {spec!r}; known presets: {', '.join(PRESETS)} "
                "(or pass an HSVRange)"
            )
        return PRESETS[key]
    if isinstance(spec, HSVRange):
        return (spec,)
    try:
        ranges = tuple(spec)
    except TypeError:
        raise ValueError(
            f"color spec must be a preset name, an HSVRange or several, got {type(spec).__name__}"
        ) from None
    if not ranges or not all(isinstance(r, HSVRange) for r in ranges):
        raise ValueError("color spec: expected one or more HSVRange objects")
    return ranges


def to_hsv(bgr: np.ndarray) -> np.ndarray:
    """Convert a BGR uint8 image to HSV (hue 0-179, saturation and value 0-255).

    >>> to_hsv(np.array([[[0, 0, 255]]], np.uint8))[0, 0].tolist()   # pure red in BGR
    [0, 255, 255]
    """
    return cv2.cvtColor(check_bgr(bgr), cv2.COLOR_BGR2HSV)


def color_mask(hsv: np.ndarray, spec: ColorSpec) -> np.ndarray:
    """A uint8 mask, 255 where the HSV pixel is inside any of the spec's ranges, else 0.

    >>> hsv = np.array([[[178, 200, 200], [2, 200, 200], [90, 200, 200]]], np.uint8)
    >>> color_mask(hsv, "red").tolist()
    [[255, 255, 0]]
    """
    hsv = check_hsv(hsv)
    mask = None
    hue = None
    for sv_lo, sv_hi, hue_lut in _plan(resolve(spec)):
        if hue is None:
            hue = cv2.extractChannel(hsv, 0)
        part = cv2.bitwise_and(cv2.inRange(hsv, sv_lo, sv_hi), cv2.LUT(hue, hue_lut))
        mask = part if mask is None else cv2.bitwise_or(mask, part)
    assert mask is not None
    return mask


@lru_cache(maxsize=128)
def _plan(ranges: tuple[HSVRange, ...]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Group ranges sharing s/v bounds; each group is one s/v inRange AND a 256-entry hue table.

    The table answers "is this hue selected?" for every byte value, wrap included, so red's two
    bands cost one pass instead of two, and the result equals OR-ing cv2.inRange over bands().
    """
    groups: dict[tuple, np.ndarray] = {}
    for rng in ranges:
        key = (rng.lower[1:], rng.upper[1:])
        lut = groups.setdefault(key, np.zeros(256, np.uint8))
        for lo, hi in rng.bands():
            lut[int(lo[0]): int(hi[0]) + 1] = 255
    return [
        (np.array((0, *sv_lo)), np.array((255, *sv_hi)), lut)
        for (sv_lo, sv_hi), lut in groups.items()
    ]
