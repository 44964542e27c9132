import importlib.util
import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from colorlab.world.data import (
    exif_orientation,
    frames_from_bag,
    load_samples,
    read_image,
    samples_dir,
    write_bag,
)
from colorlab.world.scene import Camera, ball_scene, render

REAL = samples_dir() / "real"


def test_sample_set_covers_what_the_lessons_need():
    synthetic = load_samples(source="synthetic")
    assert len(synthetic) >= 60
    assert {s.target_color for s in synthetic} >= {"red", "green", "blue", "yellow", "orange", "purple"}
    tags = {t for s in synthetic for t in s.tags}
    assert tags >= {"distance-series", "bearing", "lighting", "glare", "shadow", "clutter",
                    "distractor", "occlusion", "cut-off", "negative"}
    series = load_samples(tags="distance-series")
    distances = [s.annotation["distance_m"] for s in series]
    assert len(distances) >= 10 and min(distances) <= 0.2 and max(distances) >= 2.0
    real = load_samples(source="real")
    assert len(real) == 14 and all(s.annotation["license"] for s in real)
    assert sum(f.stat().st_size for f in samples_dir().rglob("*") if f.is_file()) < 15e6


def test_filters_by_color_and_tags():
    reds = load_samples(color="red")
    assert reds and all(s.target_color == "red" for s in reds)
    both = load_samples(color=["blue", "green"], tags=["bearing"])
    assert {s.target_color for s in both} == {"blue", "green"}
    assert all("bearing" in s.tags for s in both)
    with pytest.raises(ValueError, match="source"):
        load_samples(source="web")


def test_synthetic_sample_image_and_mask_agree_with_annotation():
    s = load_samples(tags="basic", color="green")[0]
    img, mask = s.image, s.mask
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    target = s.targets[0]
    assert int((mask > 0).sum()) == target["area"]
    x, y, w, h = target["bbox"]
    ys, xs = np.nonzero(mask)
    assert (xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1) == (x, y, w, h)


def test_exif_orientation_is_applied_explicitly():
    path = REAL / "dropbears_01.jpg"
    assert exif_orientation(path.read_bytes()) == 3
    upright, stored = read_image(path), read_image(path, orient=False)
    assert np.array_equal(upright, cv2.rotate(stored, cv2.ROTATE_180))
    # the annotated yellow cone is where the annotation says, in the upright image only
    ann = next(s for s in load_samples(source="real") if s.name == "dropbears_01")
    x, y, w, h = ann.targets[0]["bbox"]
    hsv = cv2.cvtColor(upright[y:y + h, x:x + w], cv2.COLOR_BGR2HSV)
    yellow = cv2.inRange(hsv, (18, 70, 60), (38, 255, 255))
    assert (yellow > 0).mean() > 0.3
    assert exif_orientation((REAL / "eocvsim_01.jpg").read_bytes()) == 1
    assert exif_orientation(b"not a jpeg") == 1


def test_loaders_reject_missing_and_corrupt_files(tmp_path):
    with pytest.raises(ValueError, match="no such image"):
        read_image(tmp_path / "nope.jpg")
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"\xff\xd8\xff\xe0 this is not really a jpeg")
    with pytest.raises(ValueError, match="not an image"):
        read_image(bad)
    with pytest.raises(ValueError, match="no annotations"):
        load_samples(root=tmp_path)
    (tmp_path / "annotations.json").write_text("{broken")
    with pytest.raises(ValueError, match="corrupt annotations"):
        load_samples(root=tmp_path)
    (tmp_path / "annotations.json").write_text(json.dumps(
        {"samples": [{"file": "gone.jpg", "source": "real", "objects": []}]}))
    with pytest.raises(ValueError, match="gone.jpg.*missing"):
        load_samples(root=tmp_path)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_bag_round_trip_is_byte_exact(tmp_path, storage):
    cam = Camera(160, 120, upside_down=True)
    frames = [render(ball_scene("red", 1.0, b, seed=i), cam).image for i, b in enumerate((-20, 0, 20))]
    assert write_bag(frames, tmp_path / "bag", storage=storage, rate_hz=10) == 3
    out = list(frames_from_bag(tmp_path / "bag"))
    assert [t for t, _ in out] == [0, 100_000_000, 200_000_000]
    assert all(a.tobytes() == b.tobytes() for (_, a), b in zip(out, frames, strict=True))
    with pytest.raises(ValueError, match="no topic '/other'"):
        list(frames_from_bag(tmp_path / "bag", "/other"))
    with pytest.raises(ValueError, match="exists"):
        write_bag(frames, tmp_path / "bag")


def test_bag_errors(tmp_path):
    with pytest.raises(ValueError, match="no such bag"):
        list(frames_from_bag(tmp_path / "missing"))
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("not: [a, bag")
    with pytest.raises(ValueError, match="not a readable ROS 2 bag"):
        list(frames_from_bag(broken))


def test_shipped_bag_is_a_ball_crossing_the_view():
    frames = list(frames_from_bag(samples_dir() / "bags" / "ball_across"))
    assert len(frames) == 24
    assert all(f.shape == (240, 320, 3) for _, f in frames)


def test_generate_rebuilds_the_set_bit_for_bit(tmp_path):
    spec = importlib.util.spec_from_file_location("generate", samples_dir() / "generate.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    shutil.copytree(samples_dir() / "real", tmp_path / "real")
    files = gen.build(tmp_path)
    differ = [k for k, v in files.items() if (samples_dir() / k).read_bytes() != v]
    assert differ == []
    assert len([k for k in files if k.endswith(".jpg")]) >= 60
    assert Path(samples_dir() / "annotations.json").is_file()
