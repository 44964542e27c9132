"""Regenerate the synthetic half of sample_images/ bit for bit from the seeds below.

    .venv/bin/python sample_images/generate.py          # rewrite images, masks, annotations
    .venv/bin/python sample_images/generate.py --check  # exit 1 if any file would change

Real photos (real/) and their annotations (real/annotations.json) are kept as they are and merged
into annotations.json. The JPEG bytes depend on the encoder of the pinned OpenCV.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from colorlab.world.data import write_bag
from colorlab.world.scene import Camera, Lighting, Obj, Scene, ball_scene, place, render

HERE = Path(__file__).resolve().parent
JPEG_QUALITY = 90
DISTANCES = [0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 1.75, 2.0]


def at(d: float, b: float) -> tuple[float, float]:
    return place(d, b)


def ball(color: str, d: float, b: float, r: float = 0.05, role: str = "target", shape: str = "ball",
         **kw) -> Obj:
    x, y = at(d, b)
    return Obj(shape, color, x, y, r, role=role, **kw)


def clutter(seed: int, n: int, avoid: str, clear_of: float | None = None) -> tuple[Obj, ...]:
    """n colored boxes and cylinders around the room, none of the target's color, and none
    within 8 degrees of bearing `clear_of` (so the target stays in sight)."""
    rng = np.random.default_rng(seed)
    colors = [c for c in ("red", "green", "blue", "yellow", "orange", "purple") if c != avoid]
    out = []
    while len(out) < n:
        d, b = float(rng.uniform(0.9, 2.6)), float(rng.uniform(-30, 30))
        if clear_of is not None and abs(b - clear_of) < 8:
            continue
        shape = str(rng.choice(["cube", "cylinder"]))
        out.append(ball(str(rng.choice(colors)), d, b, float(rng.uniform(0.03, 0.08)),
                        role="clutter", shape=shape, yaw_deg=float(rng.uniform(0, 90))))
    return tuple(out)


def sample_set() -> list[dict]:
    """Every synthetic sample: name, tags, target color, scene (seeded)."""
    S: list[dict] = []

    def add(name, tags, color, scene, **extra):
        S.append({"name": name, "tags": tags, "target_color": color,
                  "scene": replace(scene, seed=len(S) + 1000), **extra})

    colors = ["red", "green", "blue", "yellow", "orange", "purple"]
    floors = ["wood", "carpet", "tiles", "concrete"]
    for i, c in enumerate(colors):
        add(f"basic_{c}", ["basic"], c, Scene((ball(c, 1.0, 0.0),), floor=floors[i % 4]))
    for d in DISTANCES:
        add(f"distance_{int(round(d * 100)):03d}cm", ["distance-series"], "red",
            Scene((ball("red", d, 0.0),), floor="wood"), distance_m=d)
    for i, b in enumerate([-27, -15, -5, 8, 18, 27]):
        c = ["green", "blue"][i % 2]
        add(f"bearing_{c}_{b:+d}deg", ["bearing"], c, Scene((ball(c, 1.3, b),), floor="tiles"))
    for i, (shape, c) in enumerate([("cube", "red"), ("cylinder", "yellow"), ("cone", "orange"),
                                    ("cube", "purple"), ("cylinder", "blue")]):
        add(f"shape_{shape}_{c}", ["shape"], c,
            Scene((ball(c, 1.1, -12 + 6 * i, 0.06, shape=shape, yaw_deg=25 * i),), floor=floors[i % 4]))
    lights = {
        "dim": Lighting(ambient=0.3, sun=0.35, exposure=0.7),
        "bright": Lighting(exposure=1.45),
        "warm": Lighting(white_balance=0.8),
        "cool": Lighting(white_balance=-0.8),
        "backlit": Lighting(sun_azimuth_deg=0, sun_elevation_deg=25, ambient=0.35),
    }
    for i, (k, light) in enumerate(lights.items()):
        for c in ("red", "yellow"):
            add(f"light_{k}_{c}", ["lighting", k], c,
                Scene((ball(c, 0.9, -10 + 5 * i),), floor=floors[i % 4], lighting=light))
    for c in ("red", "blue", "green"):
        add(f"glare_{c}", ["glare"], c, Scene((ball(c, 0.6, 5.0, 0.07, shininess=12),),
            lighting=Lighting(specular=1.6, sun_azimuth_deg=170, sun_elevation_deg=25)))
    for c in ("red", "green"):
        add(f"shadow_{c}", ["shadow"], c, Scene((ball(c, 0.8, 0.0, 0.07),),
            lighting=Lighting(sun=1.0, ambient=0.3, sun_azimuth_deg=200, sun_elevation_deg=30)))
    for i, c in enumerate(["red", "green", "blue", "yellow"]):
        add(f"clutter_{c}", ["clutter"], c,
            Scene((ball(c, 1.0 + 0.2 * i, 10 - 7 * i), *clutter(50 + i, 6, avoid=c, clear_of=10 - 7 * i)),
                  floor=floors[i]))
    for i, c in enumerate(["red", "blue", "yellow"]):
        add(f"distractor_same_{c}", ["distractor", "same-color"], c,
            Scene((ball(c, 0.9, -8.0 + 4 * i, 0.06), ball(c, 1.8, 18.0 - 6 * i, 0.04, role="distractor"))))
    add("distractor_orange_next_to_red", ["distractor", "near-hue"], "red",
        Scene((ball("red", 1.0, -6.0), ball("orange", 1.0, 6.0, 0.06, role="distractor"))))
    add("distractor_red_next_to_orange", ["distractor", "near-hue"], "orange",
        Scene((ball("orange", 0.8, 10.0), ball("red", 0.9, -5.0, 0.06, role="distractor"))))
    add("distractor_purple_next_to_blue", ["distractor", "near-hue"], "blue",
        Scene((ball("blue", 1.2, 0.0), ball("purple", 1.0, -12.0, role="distractor"))))
    for i, (c, frac) in enumerate([("red", 0.2), ("green", 0.0), ("blue", -0.3)]):
        d, b = 1.1, 4.0 * i - 4
        ox, oy = at(0.55, b + frac * 10)
        add(f"occluded_{c}", ["occlusion"], c,
            Scene((ball(c, d, b, 0.07), Obj("cube", (110, 115, 120), ox, oy, 0.045, role="occluder"))))
    for c, b in (("red", 30.5), ("yellow", -30.5)):
        add(f"edge_{c}", ["cut-off"], c, Scene((ball(c, 0.7, b, 0.07),)))
    add("edge_near_blue", ["cut-off"], "blue", Scene((ball("blue", 0.16, 0.0, 0.07),)))
    add("negative_empty_room", ["negative"], "red", Scene(floor="wood"))
    add("negative_other_colors", ["negative", "clutter"], "red",
        Scene(clutter(77, 7, avoid="red"), floor="carpet"))
    add("negative_orange_only", ["negative", "near-hue"], "red",
        Scene((ball("orange", 0.9, 5, 0.07, role="distractor"),)))
    add("negative_purple_only", ["negative", "near-hue"], "blue",
        Scene((ball("purple", 0.9, -5, 0.07, role="distractor"),)))
    add("negative_warm_wood", ["negative", "lighting", "warm"], "orange",
        Scene(floor="wood", lighting=Lighting(white_balance=1.0, exposure=1.2)))
    add("camera_noisy_green", ["camera", "noise"], "green", Scene((ball("green", 1.2, 8.0),), noise=12.0))
    add("camera_blur_red", ["camera", "blur"], "red", Scene((ball("red", 0.9, -8.0),), blur=3.0))
    add("camera_jpeg_blue", ["camera", "jpeg"], "blue", Scene((ball("blue", 1.0, 12.0),), jpeg_quality=15))
    return S


def bag_frames(n: int = 24):
    """A red ball rolling across the view, left to right, as the robot's upside-down camera sees it."""
    cam = Camera(320, 240, upside_down=True)
    for i in range(n):
        b = 25 - 50 * i / (n - 1)
        yield render(ball_scene("red", 0.9, b, radius=0.08, noise=1.0, seed=i), cam).image


def build(out: Path) -> dict[str, bytes]:
    files: dict[str, bytes] = {}
    records = []
    for spec in sample_set():
        r = render(spec["scene"])
        name = spec["name"]
        ok, jpg = cv2.imencode(".jpg", r.image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        files[f"synthetic/{name}.jpg"] = jpg.tobytes()
        rec = {"file": f"synthetic/{name}.jpg", "source": "synthetic", "tags": spec["tags"],
               "target_color": spec["target_color"], "seed": spec["scene"].seed,
               "objects": [o.as_dict() for o in r.objects]}
        if "distance_m" in spec:
            rec["distance_m"] = spec["distance_m"]
        target = r.target
        if target is not None and target.color == spec["target_color"] and target.area:
            ok, png = cv2.imencode(".png", target.mask)
            files[f"synthetic/masks/{name}.png"] = png.tobytes()
            rec["mask"] = f"masks/{name}.png"
        records.append(rec)
    real = json.loads((out / "real" / "annotations.json").read_text())
    for rec in real:
        rec = dict(rec, file=f"real/{rec['file']}", source="real")
        records.append(rec)
    doc = {"schema": 1, "note": "see README.md for the fields", "samples": records}
    files["annotations.json"] = (json.dumps(doc, indent=1) + "\n").encode()
    return files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    parser.add_argument("--bag", action="store_true", help="also rewrite bags/ball_across/")
    args = parser.parse_args()
    files = build(HERE)
    changed = [k for k, v in files.items() if not (HERE / k).is_file() or (HERE / k).read_bytes() != v]
    if args.check:
        for k in changed:
            print(f"differs: {k}")
        print(f"{len(files) - len(changed)} of {len(files)} files identical")
        return 1 if changed else 0
    for k, v in files.items():
        (HERE / k).parent.mkdir(parents=True, exist_ok=True)
        (HERE / k).write_bytes(v)
    if args.bag:
        import shutil
        shutil.rmtree(HERE / "bags" / "ball_across", ignore_errors=True)
        (HERE / "bags").mkdir(exist_ok=True)
        write_bag(bag_frames(), HERE / "bags" / "ball_across", rate_hz=8.0)
    print(f"wrote {len(files)} files ({len(changed)} changed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
