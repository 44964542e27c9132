"""Sample images with ground truth, image files, and frames from ROS 2 bags.

Images are always returned as BGR uint8, upright: a JPEG's EXIF orientation tag is read and
applied here, explicitly, rather than left to whichever OpenCV version is installed (cv2.imread
applies it by default; IMREAD_IGNORE_ORIENTATION does not). Annotations are in that upright frame.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..config import CAMERA_TOPIC
from ..rosimg import image_from_msg, image_to_msg_fields

__all__ = [
    "apply_orientation", "exif_orientation", "frames_from_bag", "load_annotations", "load_samples",
    "read_image", "Sample", "samples_dir", "write_bag",
]


def samples_dir() -> Path:
    """sample_images/ of this checkout, or $COLORLAB_SAMPLES."""
    env = os.environ.get("COLORLAB_SAMPLES")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "sample_images"


# --- image files --------------------------------------------------------------------------------

def exif_orientation(data: bytes) -> int:
    """The EXIF orientation (1-8) of JPEG bytes; 1 (upright) when there is none or it is unreadable."""
    if data[:2] != b"\xff\xd8":
        return 1
    i = 2
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return 1
        marker, size = data[i + 1], struct.unpack(">H", data[i + 2:i + 4])[0]
        if marker == 0xE1 and data[i + 4:i + 10] == b"Exif\x00\x00":
            tiff = data[i + 10:i + 2 + size]
            if len(tiff) < 8 or tiff[:2] not in (b"II", b"MM"):
                return 1
            end = "<" if tiff[:2] == b"II" else ">"
            (ifd,) = struct.unpack(end + "I", tiff[4:8])
            if ifd + 2 > len(tiff):
                return 1
            (count,) = struct.unpack(end + "H", tiff[ifd:ifd + 2])
            for k in range(count):
                e = ifd + 2 + 12 * k
                if e + 12 > len(tiff):
                    return 1
                tag, _typ, _n = struct.unpack(end + "HHI", tiff[e:e + 8])
                if tag == 0x0112:
                    (value,) = struct.unpack(end + "H", tiff[e + 8:e + 10])
                    return value if 1 <= value <= 8 else 1
            return 1
        if marker in (0xDA, 0xD9):      # start of scan / end of image: no more metadata
            return 1
        i += 2 + size
    return 1


def apply_orientation(img: np.ndarray, orientation: int) -> np.ndarray:
    """Turn a decoded image (pixels as stored) upright for an EXIF orientation value."""
    ops = {
        1: lambda a: a,
        2: lambda a: cv2.flip(a, 1),
        3: lambda a: cv2.rotate(a, cv2.ROTATE_180),
        4: lambda a: cv2.flip(a, 0),
        5: lambda a: cv2.flip(cv2.rotate(a, cv2.ROTATE_90_CLOCKWISE), 1),
        6: lambda a: cv2.rotate(a, cv2.ROTATE_90_CLOCKWISE),
        7: lambda a: cv2.flip(cv2.rotate(a, cv2.ROTATE_90_COUNTERCLOCKWISE), 1),
        8: lambda a: cv2.rotate(a, cv2.ROTATE_90_COUNTERCLOCKWISE),
    }
    return ops.get(orientation, ops[1])(img)


def read_image(path: str | Path, orient: bool = True) -> np.ndarray:
    """Read an image file as upright BGR uint8. Raises ValueError for a missing or corrupt file.

    `orient=False` gives the pixels as stored, ignoring the EXIF orientation tag.
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: no such image file")
    data = p.read_bytes()
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION)
    if img is None:
        raise ValueError(f"{p}: not an image OpenCV can read (corrupt, truncated or unsupported)")
    return apply_orientation(img, exif_orientation(data)) if orient else img


# --- sample images ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Sample:
    """One annotated image: `.image` (BGR, upright), `.annotation` (see sample_images/README.md)."""

    name: str
    path: Path
    annotation: dict[str, Any] = field(repr=False)

    @property
    def image(self) -> np.ndarray:
        return read_image(self.path)

    @property
    def tags(self) -> list[str]:
        return list(self.annotation.get("tags", []))

    @property
    def source(self) -> str:
        return self.annotation["source"]

    @property
    def target_color(self) -> str | None:
        return self.annotation.get("target_color")

    @property
    def targets(self) -> list[dict[str, Any]]:
        """Visible annotated objects of the target color (what a follower of it should find)."""
        return [o for o in self.annotation["objects"]
                if o.get("color") == self.target_color and o.get("role", "target") == "target"
                and o.get("bbox")]

    @property
    def mask(self) -> np.ndarray | None:
        """The exact mask of the target (synthetic samples), else None."""
        rel = self.annotation.get("mask")
        if not rel:
            return None
        m = cv2.imread(str(self.path.parent / rel), cv2.IMREAD_GRAYSCALE)
        if m is None:
            raise ValueError(f"{self.path.parent / rel}: missing or corrupt mask file")
        return m


def load_annotations(root: str | Path | None = None) -> list[dict[str, Any]]:
    """The raw annotation records of sample_images/annotations.json."""
    base = Path(root) if root else samples_dir()
    path = base / "annotations.json"
    if not path.is_file():
        raise ValueError(f"{path}: no annotations file (is sample_images/ there?)")
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: corrupt annotations file: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("samples"), list):
        raise ValueError(f"{path}: expected an object with a 'samples' list")
    return doc["samples"]


def load_samples(color: str | Iterable[str] | None = None, tags: str | Iterable[str] | None = None,
                 source: str | None = None, root: str | Path | None = None) -> list[Sample]:
    """The annotated samples, optionally only of a target color, with all the given tags, or of
    one source ('synthetic' or 'real'). Images are read lazily through `.image`.

    >>> [s.annotation["distance_m"] for s in load_samples(tags="distance-series")][:3]
    [0.2, 0.25, 0.3]
    """
    base = Path(root) if root else samples_dir()
    colors = {color} if isinstance(color, str) else set(color) if color else None
    want = {tags} if isinstance(tags, str) else set(tags) if tags else set()
    if source not in (None, "synthetic", "real"):
        raise ValueError(f"source={source!r}: expected 'synthetic' or 'real'")
    out = []
    for rec in load_annotations(base):
        if colors and rec.get("target_color") not in colors:
            continue
        if not want <= set(rec.get("tags", [])):
            continue
        if source and rec.get("source") != source:
            continue
        path = base / rec["file"]
        if not path.is_file():
            raise ValueError(f"{path}: listed in annotations.json but missing")
        out.append(Sample(Path(rec["file"]).stem, path, rec))
    return out


# --- ROS 2 bags (the `bags` extra) --------------------------------------------------------------

def _rosbags():
    try:
        from rosbags.rosbag2 import Reader, StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("reading and writing bags needs the 'bags' extra: pip install rosbags") from None
    return Reader, Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


def frames_from_bag(path: str | Path, topic: str = CAMERA_TOPIC) -> Iterator[tuple[int, np.ndarray]]:
    """(timestamp ns, BGR frame) for every sensor_msgs/Image on `topic` of a ROS 2 bag
    (sqlite3 .db3 or .mcap), decoded by image_from_msg so encodings and padding are honoured."""
    Reader, _, _, store = _rosbags()
    p = Path(path)
    if not p.exists():
        raise ValueError(f"{p}: no such bag")
    try:
        reader = Reader(p)
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for broken bags
        raise ValueError(f"{p}: not a readable ROS 2 bag: {exc}") from None
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            topics = sorted({c.topic for c in reader.connections})
            raise ValueError(f"{p}: no topic {topic!r}; topics: {', '.join(topics) or 'none'}")
        for conn, stamp, raw in reader.messages(connections=conns):
            msg = store.deserialize_cdr(raw, conn.msgtype)
            yield stamp, image_from_msg(msg)
    finally:
        reader.close()


def write_bag(frames: Iterable[np.ndarray], path: str | Path, topic: str = CAMERA_TOPIC,
              rate_hz: float = 30.0, encoding: str = "rgb8", storage: str = "sqlite3",
              frame_id: str = "camera") -> int:
    """Write BGR frames as sensor_msgs/Image messages (rgb8 by default, like the robot's camera)
    into a new bag folder `path`. storage: 'sqlite3' (what Humble reads out of the box) or 'mcap'.
    Returns the number of messages written."""
    _, Writer, StoragePlugin, store = _rosbags()
    if storage not in ("sqlite3", "mcap"):
        raise ValueError(f"storage={storage!r}: expected 'sqlite3' or 'mcap'")
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    p = Path(path)
    if p.exists():
        raise ValueError(f"{p} exists already; bags are written into a new folder")
    Image = store.types["sensor_msgs/msg/Image"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    storage_id = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    n = 0
    # Metadata version 8 is the oldest rosbags writes; Humble's rosbag2 writes 5 (see README).
    with Writer(p, version=8, storage_plugin=storage_id) as writer:
        conn = writer.add_connection(topic, Image.__msgtype__, typestore=store)
        for i, frame in enumerate(frames):
            stamp = int(round(i * 1e9 / rate_hz))
            f = image_to_msg_fields(frame, encoding)
            msg = Image(
                header=Header(stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id=frame_id),
                height=f["height"], width=f["width"], encoding=f["encoding"],
                is_bigendian=f["is_bigendian"], step=f["step"],
                data=np.frombuffer(f["data"], np.uint8),
            )
            writer.write(conn, stamp, store.serialize_cdr(msg, Image.__msgtype__))
            n += 1
    return n
