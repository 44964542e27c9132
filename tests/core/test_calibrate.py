from dataclasses import replace

import numpy as np
import pytest

from colorlab import Follower, FollowerConfig, HSVRange, color_mask, range_from_roi, to_hsv
from colorlab.world.scene import Lighting, Obj, Scene, ball_scene, place, render


def shares(rng, r):
    m = color_mask(to_hsv(r.image), rng) > 0
    t = r.target.mask > 0
    x, y, w, h = r.target.bbox
    outside = np.ones_like(m)
    outside[y:y + h, x:x + w] = False
    return (m & t).sum() / t.sum(), (m & outside).sum() / outside.sum()


@pytest.mark.parametrize("color", ["red", "orange", "yellow", "green", "blue", "purple"])
def test_calibrated_range_keeps_the_object_and_not_the_floor(color):
    r = render(ball_scene(color, 0.8, 5.0, radius=0.06, floor="wood"))
    recall, false_pos = shares(range_from_roi(r.image, r.target.bbox), r)
    assert recall > 0.97 and false_pos < 0.001


def test_a_plain_percentile_of_the_box_would_take_in_the_floor():
    r = render(ball_scene("orange", 0.8, 5.0, radius=0.06, floor="wood"))
    x, y, w, h = r.target.bbox
    box = to_hsv(r.image)[y:y + h, x:x + w].reshape(-1, 3)
    naive = HSVRange(tuple(np.percentile(box, 5, axis=0).astype(int)),
                     tuple(np.percentile(box, 95, axis=0).astype(int)))
    assert shares(naive, r)[1] > 0.3                  # most of the floor: unusable
    assert shares(range_from_roi(r.image, r.target.bbox), r)[1] < 0.001


def test_red_wraps_through_zero():
    r = render(ball_scene("red", 0.7, 0.0, radius=0.07))
    rng = range_from_roi(r.image, r.target.bbox)
    assert rng.wraps and rng.contains(0, 220, 200) and rng.contains(178, 220, 200)
    assert not rng.contains(90, 220, 200)


def test_calibration_transfers_to_other_cluttered_renders_of_the_scene():
    base = ball_scene("red", 0.8, 0.0, radius=0.06, floor="carpet")
    r = render(base)
    rng = range_from_roi(r.image, r.target.bbox)
    cfg = FollowerConfig(target_color="custom", custom_hsv_lower=rng.lower,
                         custom_hsv_upper=rng.upper, image_flip="none")
    hits = 0
    poses = [(1.0, 15.0), (1.3, -12.0), (0.6, 8.0), (1.6, 20.0)]
    for i, (d, b) in enumerate(poses):
        x, y = place(d, b)
        clutter = tuple(Obj("cube", c, *place(1.2 + 0.3 * k, b + (-1) ** k * (12 + 4 * k)), 0.05,
                            role="clutter")
                        for k, c in enumerate(["orange", "purple", "yellow", "blue"]))
        scene = replace(base, objects=(Obj("ball", "red", x, y, 0.06), *clutter), seed=i + 1)
        other = render(scene)
        step = Follower(cfg).step(other.image)
        bx, by, bw, bh = other.target.bbox
        hits += step.blob is not None and bx <= step.blob.cx < bx + bw and by <= step.blob.cy < by + bh
    assert hits == len(poses)


@pytest.mark.parametrize("box, match", [
    ((0, 0, 1, 1), "2x2"), ((0, 0, 640, 480), "90%"), ("abc", "x, y, w, h"), ((700, 0, 10, 10), "2x2"),
])
def test_bad_boxes(box, match):
    r = render(ball_scene("red", 0.8, 0.0))
    with pytest.raises(ValueError, match=match):
        range_from_roi(r.image, box)


def test_grey_object_is_refused():
    r = render(Scene((Obj("cube", (128, 128, 128), 0.8, 0.0, 0.08),), lighting=Lighting(specular=0)))
    with pytest.raises(ValueError, match="saturated"):
        range_from_roi(r.image, r.objects[0].bbox)
