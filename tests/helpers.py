"""Test helpers: frames with colored shapes whose right answer is known, the install space."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

# BGR colors well inside each lecture preset (checked in test_color), plus near misses.
BGR = {
    "red": (30, 30, 220),
    "green": (40, 200, 40),
    "blue": (220, 80, 20),
    "yellow": (20, 220, 230),
    "orange": (0, 120, 255),
    "purple": (200, 40, 150),
}


def frame_with(shapes=(), size=(480, 640), background=(90, 90, 90), noise=0, seed=0):
    """A BGR frame with filled shapes: each ('circle', color, cx, cy, r) or ('rect', color, x, y, w, h)."""
    h, w = size
    img = np.empty((h, w, 3), np.uint8)
    img[:] = background
    for kind, color, *geom in shapes:
        bgr = BGR.get(color, color)
        if kind == "circle":
            cx, cy, r = geom
            cv2.circle(img, (int(cx), int(cy)), int(r), bgr, -1)
        else:
            x, y, ww, hh = geom
            cv2.rectangle(img, (int(x), int(y)), (int(x + ww - 1), int(y + hh - 1)), bgr, -1)
    if noise:
        rng = np.random.default_rng(seed)
        img = np.clip(img.astype(np.int16) + rng.integers(-noise, noise + 1, img.shape), 0, 255)
        img = img.astype(np.uint8)
    return img


def site_packages(ws: Path) -> Path:
    found = list((ws / "install" / "color_follower" / "lib").glob("python3*/site-packages"))
    assert len(found) == 1
    return found[0]


def master_lines(marker: str, assignment: str = "*") -> list[str]:
    """Lines between a master's BEGIN/END `marker` (SOLUTION or HIDDEN TESTS), longer than 25
    characters: what must never reach a student (the bundle, the site)."""
    import json

    out = []
    for nb in (Path(__file__).resolve().parents[1] / "exercises").glob(f"{assignment}/*.ipynb"):
        for cell in json.loads(nb.read_text())["cells"]:
            inside = False
            for line in "".join(cell["source"]).splitlines():
                if f"BEGIN {marker}" in line:
                    inside = True
                elif f"END {marker}" in line:
                    inside = False
                elif inside and len(line.strip()) > 25:
                    out.append(line.strip())
    return out

