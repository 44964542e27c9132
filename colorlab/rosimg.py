"""sensor_msgs/Image fields <-> numpy arrays, without importing ROS.

Works with anything that has encoding, height, width, step, data (and optionally is_bigendian):
an rclpy message, a rosbags message or a SimpleNamespace. Honors `step`, since rows may be padded
beyond width * channels, and the encoding: turtlebot3's camera.launch.py with format:=BGR888
publishes `rgb8`, and reading that as BGR swaps red and blue.
"""

from __future__ import annotations

import array
from typing import Any

import cv2
import numpy as np

from ._validate import check_bgr

__all__ = [
    "byte_array", "bytes_per_pixel", "COMPRESSED_FORMATS", "compressed_fields", "ENCODINGS",
    "image_from_compressed", "image_from_msg", "image_to_msg_fields", "MAX_PIXELS",
]

# encoding -> bytes per pixel, for every encoding image_from_msg decodes
_CHANNELS = {
    "bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4, "mono8": 1, "8UC1": 1, "8UC3": 3,
    "mono16": 2, "16UC1": 2,
    # ROS's yuv422 is UYVY byte order (U0 Y0 V0 Y1); yuv422_yuy2 / yuyv is Y0 U0 Y1 V0.
    "yuv422": 2, "uyvy": 2, "yuv422_yuy2": 2, "yuyv": 2,
}
ENCODINGS = tuple(_CHANNELS)
MAX_PIXELS = 40_000_000
"""Frames larger than this (about 7300 x 5500) are rejected as malformed rather than decoded."""


def bytes_per_pixel(encoding: str) -> int:
    """Bytes one pixel takes in an encoding this module reads; ValueError for others."""
    if encoding not in _CHANNELS:
        raise ValueError(f"unsupported image encoding {encoding!r}; supported: {', '.join(ENCODINGS)}")
    return _CHANNELS[encoding]


def _field(msg: Any, name: str) -> Any:
    if not hasattr(msg, name):
        raise ValueError(f"image message has no field {name!r}")
    return getattr(msg, name)


def image_from_msg(msg: Any) -> np.ndarray:
    """Decode an Image message to a BGR uint8 array of shape (height, width, 3).

    Raises ValueError naming the problem: unknown encoding, zero size, step too small, data
    shorter than step * height, or a frame larger than MAX_PIXELS.
    """
    enc = str(_field(msg, "encoding"))
    h, w, step = (int(_field(msg, n)) for n in ("height", "width", "step"))
    bpp = bytes_per_pixel(enc)
    if h <= 0 or w <= 0:
        raise ValueError(f"image has zero size ({w}x{h})")
    if h * w > MAX_PIXELS:
        raise ValueError(f"image of {w}x{h} is larger than {MAX_PIXELS} pixels; refusing it")
    if enc in ("yuv422", "uyvy", "yuv422_yuy2", "yuyv") and w % 2:
        raise ValueError(f"{enc} needs an even width, got {w}")
    if step < w * bpp:
        raise ValueError(f"step {step} is less than width*bytes_per_pixel = {w}*{bpp} for {enc}")
    data = _field(msg, "data")
    buf = np.frombuffer(memoryview(data).cast("B") if not isinstance(data, np.ndarray)
                        else np.ascontiguousarray(data, np.uint8).reshape(-1), np.uint8)
    if buf.size < step * h:
        raise ValueError(
            f"image data is {buf.size} bytes, expected step*height = {step}*{h} = {step * h}"
        )
    rows = buf[: step * h].reshape(h, step)[:, : w * bpp]
    px = rows.reshape(h, w, bpp)
    try:
        return _to_bgr(px, enc, bool(getattr(msg, "is_bigendian", 0)))
    except cv2.error as exc:       # an OpenCV that cannot convert this shape: a bad frame
        raise ValueError(f"OpenCV {cv2.__version__} cannot convert this {w}x{h} {enc} image: "
                         f"{str(exc).strip().splitlines()[-1]}") from exc


# OpenCV 4.5.4 (Ubuntu 22.04's) refuses RGB2BGR/BGR2RGB on a 1x1 image ("_step >= minstep"):
# images this small swap their channels by slicing instead (cvtColor is far faster on frames).
_TINY = 16


def _swap_rb(px: np.ndarray) -> np.ndarray:
    """RGB <-> BGR of a 3-channel image (cvtColor, or slicing for tiny images)."""
    if px.shape[0] * px.shape[1] < _TINY:
        return px[:, :, ::-1].copy()
    return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_RGB2BGR)


def _to_bgr(px: np.ndarray, enc: str, big_endian: bool) -> np.ndarray:
    """The (h, w, bytes_per_pixel) pixels of an image in `enc` as a BGR uint8 array."""
    if enc in ("bgr8", "8UC3"):
        return px.copy()
    if enc == "rgb8":
        return _swap_rb(px)
    if enc == "bgra8":
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_BGRA2BGR)
    if enc == "rgba8":
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_RGBA2BGR)
    if enc in ("mono8", "8UC1"):
        return cv2.cvtColor(np.ascontiguousarray(px[:, :, 0]), cv2.COLOR_GRAY2BGR)
    if enc in ("mono16", "16UC1"):
        mono = np.ascontiguousarray(px).view(">u2" if big_endian else "<u2")[:, :, 0]
        return cv2.cvtColor((mono >> 8).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    code = cv2.COLOR_YUV2BGR_UYVY if enc in ("yuv422", "uyvy") else cv2.COLOR_YUV2BGR_YUY2
    return cv2.cvtColor(np.ascontiguousarray(px), code)


def _bgr_to_yuv422(bgr: np.ndarray, uyvy: bool) -> np.ndarray:
    """BT.601 limited-range YUV 4:2:2, the inverse of OpenCV's YUV2BGR_UYVY/YUY2."""
    if bgr.shape[1] % 2:
        raise ValueError(f"YUV 4:2:2 needs an even width, got {bgr.shape[1]}")
    b, g, r = (bgr[:, :, i].astype(np.float64) for i in range(3))
    y = 16 + 0.257 * r + 0.504 * g + 0.098 * b
    u = 128 - 0.148 * r - 0.291 * g + 0.439 * b
    v = 128 + 0.439 * r - 0.368 * g - 0.071 * b
    u2 = (u[:, 0::2] + u[:, 1::2]) / 2
    v2 = (v[:, 0::2] + v[:, 1::2]) / 2
    out = np.empty((bgr.shape[0], bgr.shape[1], 2), np.float64)
    y_i, c_i = (1, 0) if uyvy else (0, 1)
    out[:, :, y_i] = y
    out[:, 0::2, c_i] = u2
    out[:, 1::2, c_i] = v2
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def image_to_msg_fields(img: np.ndarray, encoding: str = "bgr8", padding: int = 0) -> dict[str, Any]:
    """The fields of an Image message holding `img` (BGR, or 2-D for mono encodings).

    `padding` extra bytes end every row (step = width*bpp + padding), as some drivers do.
    Assign the result with `for k, v in fields.items(): setattr(msg, k, v)`. `data` is an
    array.array of bytes (see `byte_array`): Humble's message classes take it without a check.
    """
    bytes_per_pixel(encoding)                # refuses an unknown encoding
    if padding < 0:
        raise ValueError(f"padding must be >= 0, got {padding}")
    mono = encoding in ("mono8", "8UC1", "mono16", "16UC1")
    if mono and isinstance(img, np.ndarray) and img.ndim == 2:
        if img.dtype != np.uint8 or img.size == 0:
            raise ValueError(f"{encoding}: expected a non-empty 2-D uint8 image, got dtype {img.dtype}")
        gray = img
    else:
        bgr = check_bgr(img, "img")
        gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY) if mono else None
    if encoding in ("mono8", "8UC1"):
        px = gray[:, :, None]
    elif encoding in ("mono16", "16UC1"):
        px = (gray.astype("<u2") * 257).view(np.uint8).reshape(gray.shape[0], gray.shape[1], 2)
    elif encoding in ("bgr8", "8UC3"):
        px = bgr
    elif encoding == "rgb8":
        px = _swap_rb(bgr)
    elif encoding == "bgra8":
        px = cv2.cvtColor(bgr, cv2.COLOR_BGR2BGRA)
    elif encoding == "rgba8":
        px = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGBA)
    else:
        px = _bgr_to_yuv422(bgr, uyvy=encoding in ("yuv422", "uyvy"))
    h, w = px.shape[:2]
    row = px.reshape(h, -1)
    if padding:
        row = np.hstack([row, np.zeros((h, padding), np.uint8)])
    return {
        "height": h,
        "width": w,
        "encoding": encoding,
        "is_bigendian": 0,
        "step": int(row.shape[1]),
        "data": byte_array(row),
    }


def byte_array(buf: Any) -> array.array:
    """Copy any bytes-like object (bytes, a contiguous ndarray...) into an array.array('B').

    What a `uint8[]` field of a ROS message (Image.data, CompressedImage.data) should be given:
    Humble's generated setter checks every element of anything else in Python (`if __debug__:`,
    about 0.1 s for one 640x480 frame), but keeps an array.array of type code 'B' as it is.

    >>> byte_array(b"\x01\x02")
    array('B', [1, 2])
    """
    out = array.array("B")
    out.frombytes(np.ascontiguousarray(buf) if isinstance(buf, np.ndarray) else buf)
    return out


# --- sensor_msgs/CompressedImage (what image_transport publishes on <image_topic>/compressed) ----
COMPRESSED_FORMATS = ("jpeg", "png")
_MAGIC = {b"\xff\xd8\xff": "jpeg", b"\x89PNG\r\n\x1a\n": "png"}


def _compressed_size(data: bytes, kind: str) -> tuple[int, int] | None:
    """(width, height) read from a JPEG or PNG header without decoding it; None if not found."""
    if kind == "png":
        if len(data) < 24 or data[12:16] != b"IHDR":
            return None
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    i = 2                                  # JPEG: walk the markers up to the first start-of-frame
    while i + 9 < len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:                 # fill byte
            i += 1
            continue
        length = int.from_bytes(data[i + 2:i + 4], "big")
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            return int.from_bytes(data[i + 7:i + 9], "big"), int.from_bytes(data[i + 5:i + 7], "big")
        if length < 2:
            return None
        i += 2 + length
    return None


def image_from_compressed(msg: Any) -> np.ndarray:
    """Decode a CompressedImage message (JPEG or PNG, as image_transport's `compressed` sends it)
    to a BGR uint8 array, with cv2.imdecode.

    `format` is image_transport's text, e.g. "rgb8; jpeg compressed bgr8", or just "jpeg".
    Raises ValueError naming the problem: not JPEG/PNG (compressedDepth and others), empty or
    truncated data, a header announcing more than MAX_PIXELS, or data OpenCV cannot decode.
    The size is read from the header first, so a tiny file cannot make the decoder allocate
    gigabytes.
    """
    fmt = str(_field(msg, "format")).lower()
    if "compresseddepth" in fmt or (fmt and not any(f in fmt for f in COMPRESSED_FORMATS)):
        raise ValueError(f"unsupported compressed format {fmt!r}; supported: jpeg, png "
                         "(image_transport's 'compressed', not 'compressedDepth')")
    data = bytes(memoryview(_field(msg, "data")).cast("B"))
    kind = next((k for magic, k in _MAGIC.items() if data.startswith(magic)), None)
    if kind is None:
        raise ValueError(f"compressed image data ({len(data)} bytes) is neither JPEG nor PNG")
    size = _compressed_size(data, kind)
    if size is None:
        raise ValueError(f"{kind} data of {len(data)} bytes has no readable image size (truncated?)")
    w, h = size
    if w <= 0 or h <= 0:
        raise ValueError(f"{kind} image has zero size ({w}x{h})")
    if w * h > MAX_PIXELS:
        raise ValueError(f"{kind} image of {w}x{h} is larger than {MAX_PIXELS} pixels; refusing it")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None or img.ndim != 3 or img.shape[:2] != (h, w):
        raise ValueError(f"could not decode the {kind} data ({len(data)} bytes, {w}x{h} announced)")
    return img


def compressed_fields(img: np.ndarray, fmt: str = "jpeg", quality: int = 90) -> dict[str, Any]:
    """The fields of a CompressedImage holding BGR `img` as image_transport would send it.

    Assign with `for k, v in fields.items(): setattr(msg, k, v)`.
    """
    bgr = check_bgr(img, "img")
    if fmt not in COMPRESSED_FORMATS:
        raise ValueError(f"unsupported compressed format {fmt!r}; supported: jpeg, png")
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality)] if fmt == "jpeg" else []
    ok, buf = cv2.imencode(".jpg" if fmt == "jpeg" else ".png", bgr, params)
    if not ok:
        raise ValueError(f"OpenCV could not encode a {bgr.shape[1]}x{bgr.shape[0]} image as {fmt}")
    return {"format": f"bgr8; {fmt} compressed bgr8", "data": byte_array(buf)}
