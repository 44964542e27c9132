"""The follower: one camera frame in, one velocity command out, with the reason why.

    frame -> (downscale) -> to_hsv -> color_mask -> flip -> clean_mask -> largest contour
          -> moments -> steer / drive -> Step

With the default FollowerConfig every decision equals the lecture's image_callback.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import cv2
import numpy as np

from ._memory import keep_freed_memory
from ._validate import check_bgr
from .blobs import Blob, clean_region, contours_in, measure, pick_largest, square
from .color import threshold
from .config import FLIPS, FollowerConfig
from .control import STOP, Command, drive, steer

__all__ = ["Follower", "orient", "Reason", "Step"]


class Reason(str, Enum):
    """Why the follower commanded what it did."""

    NO_TARGET = "no target"
    TOO_SMALL = "too small"
    NO_CENTROID = "no centroid"   # m00 == 0: a contour with no area
    TRACKING = "tracking"
    ARRIVED = "arrived"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Step:
    """What one frame produced: the command, the chosen blob (or None), the mask and why."""

    command: Command
    reason: Reason
    blob: Blob | None
    mask: np.ndarray = field(repr=False)
    error_x: int | None
    source: np.ndarray = field(repr=False)
    """The frame as it arrived, before the flip."""
    flip: str = "both"
    candidate: Blob | None = None
    """The largest blob even when it was rejected (too small), for the debug view."""
    oriented: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def image(self) -> np.ndarray:
        """The frame as processed (after the flip), full resolution: what the overlay draws on.

        Computed on demand when the follower worked on a downscaled copy, so a node with nobody
        watching the debug image never pays for a full-resolution flip.
        """
        if self.oriented is None:
            object.__setattr__(self, "oriented", orient(self.source, self.flip))
        return self.oriented

    @property
    def area(self) -> float:
        b = self.blob or self.candidate
        return b.area if b is not None else 0.0


def orient(frame: np.ndarray, flip: str) -> np.ndarray:
    """The frame turned the way image_flip says: 'none' (the frame itself), 'horizontal',
    'vertical' or 'both' (the lecture's 180-degree turn). ValueError for any other name.

    >>> orient(np.arange(4, dtype=np.uint8).reshape(2, 2), "both").tolist()
    [[3, 2], [1, 0]]
    """
    try:
        code = FLIPS[flip]
    except (KeyError, TypeError):
        raise ValueError(f"unknown flip {flip!r}; use one of {', '.join(FLIPS)}") from None
    return frame if code is None else cv2.flip(frame, code)


class Follower:
    """Turns frames into commands. Holds only the arrive/hysteresis state between frames.

    >>> import numpy as np
    >>> frame = np.zeros((480, 640, 3), np.uint8); frame[200:300, 100:200] = (0, 0, 255)
    >>> step = Follower(FollowerConfig()).step(frame)   # red square, left of centre before the flip
    >>> str(step.reason), step.command.angular_z < 0    # after the 180-degree flip it is on the right
    ('tracking', True)
    """

    def __init__(self, config: FollowerConfig | None = None) -> None:
        self.config = config or FollowerConfig()
        self._arrived = False
        keep_freed_memory()       # a frame's temporaries are reused, not faulted in again

    @property
    def config(self) -> FollowerConfig:
        return self._config

    @config.setter
    def config(self, value: FollowerConfig) -> None:
        self._config = value.validate()
        self._ranges = value.hsv_ranges()     # once per config, not once per frame

    def reset(self) -> None:
        self._arrived = False

    def detect(self, frame_bgr: np.ndarray) -> tuple[np.ndarray | None, np.ndarray, np.ndarray | None, float]:
        """(oriented full frame or None if not made, cleaned mask, largest contour or None, scale).

        `scale` converts the mask's pixels back to the full frame's (1.0 at full resolution).
        The frame is checked once, here; the steps after it run unchecked on arrays they made.
        Not the frame but the mask is flipped: colour conversion and thresholding work pixel by
        pixel, so flipping before or after gives the same mask, and a one-channel mask (or just
        the window of it that holds the target) is a third or less of the bytes.
        """
        cfg = self._config
        frame = check_bgr(frame_bgr)
        work, scale = frame, 1.0
        if cfg.process_scale < 1.0:
            h, w = frame.shape[:2]
            size = (max(1, round(w * cfg.process_scale)), max(1, round(h * cfg.process_scale)))
            # Nearest-neighbour sampling: the cheapest resize by far, and the mask is cleaned
            # by morphology afterwards anyway, so averaging buys nothing measurable (colorlab bench).
            work = cv2.resize(frame, size, interpolation=cv2.INTER_NEAREST)
            scale = w / size[0]
        kernel = cfg.kernel_size if scale == 1.0 else max(1, int(cfg.kernel_size / scale + 0.5))
        mask = threshold(cv2.cvtColor(work, cv2.COLOR_BGR2HSV), self._ranges)
        mask, region = clean_region(mask, square(kernel), cfg.erode_iterations,
                                    cfg.dilate_iterations, FLIPS[cfg.image_flip])
        return None, mask, pick_largest(contours_in(mask, region)), scale

    def step(self, frame_bgr: np.ndarray) -> Step:
        """Process one BGR frame. Raises ValueError for a frame that is not HxWx3 uint8."""
        cfg = self._config
        image, mask, contour, scale = self.detect(frame_bgr)
        width = frame_bgr.shape[1]

        def stopped(reason: Reason, candidate: Blob | None = None) -> Step:
            return Step(STOP, reason, None, mask, None, frame_bgr, cfg.image_flip, candidate, image)

        if contour is None:
            return stopped(Reason.NO_TARGET)
        area = cv2.contourArea(contour) * scale * scale
        blob = measure(contour)
        if area < cfg.min_area:
            return stopped(Reason.TOO_SMALL, blob.scaled(scale) if blob else None)
        if blob is None:
            return stopped(Reason.NO_CENTROID)
        blob = blob.scaled(scale)
        error_x = blob.cx - width // 2
        angular = steer(error_x, cfg.angular_gain, cfg.image_center_tolerance,
                        cfg.max_angular_speed, cfg.turn_sign)
        linear = drive(area, cfg.stop_area, cfg.linear_speed, cfg.stop_hysteresis, self._arrived)
        self._arrived = linear == 0.0
        reason = Reason.ARRIVED if self._arrived else Reason.TRACKING
        return Step(Command(linear, angular), reason, blob, mask, error_x, frame_bgr, cfg.image_flip,
                    None, image)
