"""Colors in HSV: ranges that may wrap through hue 0, the presets, and masks.

OpenCV stores hue of 8-bit images as 0-179 (degrees / 2) so that it fits in one byte. Red sits at
both ends of that scale, which is why a red range either has two bands or wraps through 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np

from ._validate import check_bgr, check_hsv

__all__ = [
    "color_mask", "ColorSpec", "HSV_LIMITS", "HSVRange", "HUE_MAX", "PRESETS", "resolve", "threshold",
    "to_hsv",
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
    return threshold(check_hsv(hsv), resolve(spec), hue_valid=False)


def threshold(hsv: np.ndarray, ranges: tuple[HSVRange, ...], hue_valid: bool = True) -> np.ndarray:
    """color_mask without the input checks, for callers that made `hsv` themselves.

    `hue_valid` promises every hue is 0-179 (true of any cv2.cvtColor output); it lets a red range
    be tested as "hue not in 11-169", one interval per channel, which the fast path needs.
    """
    mask = None
    for group in _plan(ranges, HUE_MAX if hue_valid else 255):
        part = _group_mask(hsv, group)
        mask = part if mask is None else cv2.bitwise_or(mask, part)
    assert mask is not None
    return mask


# How the pixel test runs. One cv2.inRange on a 3-channel image costs more than the colour
# conversion itself (OpenCV reduces the channels in a scalar loop), and so do extractChannel,
# split and a 3-channel LUT. What is cheap: inRange on the image seen as one long row of bytes,
# with per-byte bounds (each channel's own interval), which gives one 0/255 flag per channel;
# then BGR2GRAY, which weighs the three flags so that each of the eight combinations lands on its
# own grey level; then one exact-value test of that grey level. Any channel whose selected set is
# one interval, or the complement of one (red's hue: not 11-169; s >= 100: not 0-99), can be
# tested that way; anything else (two separate hue bands) takes the hue-table path.


@dataclass(frozen=True)
class _Group:
    """Ranges sharing s/v bounds: their hue table, and the per-channel intervals if they exist."""

    sv_lo: np.ndarray
    sv_hi: np.ndarray
    hue_lut: np.ndarray
    lo: tuple[int, int, int] | None = None
    """Per-channel interval (h, s, v) where the flag is 255, for the fast path; None: hue table."""
    hi: tuple[int, int, int] | None = None
    want: int = 0
    """The grey level of the flag combination that means "selected"."""


def _interval(selected: np.ndarray) -> tuple[int, int] | None:
    """(first, last) when the True entries form one run, else None (empty gives (1, 0))."""
    idx = np.flatnonzero(selected)
    if idx.size == 0:
        return 1, 0
    if idx[-1] - idx[0] + 1 != idx.size:
        return None
    return int(idx[0]), int(idx[-1])


@lru_cache(maxsize=1)
def _flag_greys() -> tuple[int, ...]:
    """Grey level BGR2GRAY gives each combination of three 0/255 flags (bit c = channel c)."""
    px = np.array([[[255 * (f >> c & 1) for c in range(3)] for f in range(8)]], np.uint8)
    return tuple(int(g) for g in cv2.cvtColor(px, cv2.COLOR_BGR2GRAY)[0])


@lru_cache(maxsize=128)
def _plan(ranges: tuple[HSVRange, ...], hue_top: int = 255) -> list[_Group]:
    """Group ranges sharing s/v bounds; each group is one s/v test AND a 256-entry hue table.

    The table answers "is this hue selected?" for every byte value, wrap included, so red's two
    bands cost one pass instead of two, and the result equals OR-ing cv2.inRange over bands().
    Hues above `hue_top` are taken never to occur when choosing the fast path's intervals.
    """
    groups: dict[tuple, np.ndarray] = {}
    for rng in ranges:
        key = (rng.lower[1:], rng.upper[1:])
        lut = groups.setdefault(key, np.zeros(256, np.uint8))
        for lo, hi in rng.bands():
            lut[int(lo[0]): int(hi[0]) + 1] = 255
    greys = _flag_greys()
    out = []
    for (sv_lo, sv_hi), lut in groups.items():
        group = _Group(np.array((0, *sv_lo)), np.array((255, *sv_hi)), lut)
        sets = [lut[: hue_top + 1] > 0]
        for lo, hi in zip(sv_lo, sv_hi, strict=True):
            sets.append((np.arange(256) >= lo) & (np.arange(256) <= hi))
        # Per channel, a flag of 255 means "outside the selected set" when that complement is
        # one interval (then "selected" is flag 0, and all-zero flags are the cheapest test),
        # else "inside the selected set" when that is one interval.
        lo3, hi3, bits = [], [], 0
        for c, sel in enumerate(sets):
            run = _interval(~sel)
            if run is None:
                run = _interval(sel)
                bits |= 1 << c
            if run is None:
                break
            lo3.append(run[0])
            hi3.append(run[1])
        if len(lo3) == 3 and len(set(greys)) == 8:
            group = replace(group, lo=tuple(lo3), hi=tuple(hi3), want=greys[bits])
        out.append(group)
    return out


@lru_cache(maxsize=8)
def _bounds(shape: tuple[int, int], lo: tuple[int, int, int], hi: tuple[int, int, int]):
    """Per-byte lower and upper bounds for an image of `shape` seen as (H, W*3) bytes."""
    h, w = shape
    out = tuple(np.ascontiguousarray(np.broadcast_to(np.array(b, np.uint8), (h, w, 3))).reshape(h, w * 3)
                for b in (lo, hi))
    for a in out:
        a.setflags(write=False)
    return out


def _group_mask(hsv: np.ndarray, g: _Group) -> np.ndarray:
    if g.lo is None or not hsv.flags.c_contiguous:
        hue = cv2.extractChannel(hsv, 0)
        return cv2.bitwise_and(cv2.inRange(hsv, g.sv_lo, g.sv_hi), cv2.LUT(hue, g.hue_lut))
    h, w = hsv.shape[:2]
    lo, hi = _bounds((h, w), g.lo, g.hi)
    flags = cv2.inRange(hsv.reshape(h, w * 3), lo, hi).reshape(h, w, 3)
    grey = cv2.cvtColor(flags, cv2.COLOR_BGR2GRAY)
    if g.want == 0:
        return cv2.threshold(grey, 0, 255, cv2.THRESH_BINARY_INV)[1]
    if g.want == 255:
        return cv2.threshold(grey, 254, 255, cv2.THRESH_BINARY)[1]
    return cv2.inRange(grey, g.want, g.want)
