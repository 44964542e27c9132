"""Input checks shared by every step: a clear ValueError instead of a silently wrong answer."""

from __future__ import annotations

import numpy as np

__all__ = ["check_bgr", "check_hsv", "check_mask"]


def _describe(a: object) -> str:
    if a is None:
        return "None"
    if isinstance(a, np.ndarray):
        return f"array of shape {a.shape} and dtype {a.dtype}"
    return f"{type(a).__name__}"


def check_bgr(frame: object, name: str = "frame") -> np.ndarray:
    """Return `frame` if it is an HxWx3 uint8 image, else raise ValueError saying what was expected."""
    if not isinstance(frame, np.ndarray):
        raise ValueError(f"{name}: expected a BGR image (HxWx3 uint8 numpy array), got {_describe(frame)}")
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(
            f"{name}: expected a 3-channel BGR image of shape (H, W, 3), got {_describe(frame)}"
            + (" (4 channels: convert BGRA with cv2.cvtColor(img, cv2.COLOR_BGRA2BGR))"
               if frame.ndim == 3 and frame.shape[2] == 4 else "")
        )
    if frame.dtype != np.uint8:
        raise ValueError(
            f"{name}: expected dtype uint8 (0-255), got {frame.dtype}; "
            "a float image in 0-1 must be scaled: (img * 255).astype(np.uint8)"
        )
    if frame.shape[0] == 0 or frame.shape[1] == 0:
        raise ValueError(f"{name}: the image is empty ({_describe(frame)})")
    return frame


def check_hsv(hsv: object, name: str = "hsv") -> np.ndarray:
    """Return `hsv` if it has an HSV image's shape and type (HxWx3 uint8), else raise ValueError.

    Hue values are not checked: above 179 they cannot come from cv2.cvtColor, and color_mask
    handles any byte by the same rule as cv2.inRange, so a test array of random bytes is masked
    correctly; a check would cost a pass over every pixel of every call.
    """
    return check_bgr(hsv, name)


def check_mask(mask: object, name: str = "mask") -> np.ndarray:
    """Return `mask` if it is a 2-D uint8 array, else raise ValueError."""
    if not isinstance(mask, np.ndarray):
        raise ValueError(f"{name}: expected a 2-D uint8 mask, got {_describe(mask)}")
    if mask.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D uint8 mask of shape (H, W), got {_describe(mask)}")
    if mask.dtype != np.uint8:
        raise ValueError(f"{name}: expected dtype uint8 (0 or 255), got {mask.dtype}")
    if mask.size == 0:
        raise ValueError(f"{name}: the mask is empty ({_describe(mask)})")
    return mask
