"""Follower against the lecture's image_callback, decision for decision."""

import numpy as np
import pytest
from helpers import frame_with
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from colorlab import Follower, FollowerConfig, Reason, overlay
from colorlab.tools.lecture import lecture_callback

COLORS = ["red", "green", "blue", "yellow"]


def assert_same(frame, color, **params):
    step = Follower(FollowerConfig(target_color=color, **params)).step(frame)
    lin, ang, debug, mask = lecture_callback(frame, color, **params)
    assert (step.command.linear_x, step.command.angular_z) == (lin, ang)
    assert np.array_equal(step.mask, mask)
    if step.blob is not None:
        assert np.array_equal(overlay(None, step), debug)
    return step


shape = st.tuples(
    st.sampled_from(["circle", "rect"]),
    st.sampled_from(COLORS + ["orange", "purple", (128, 128, 128)]),
    st.integers(-50, 690), st.integers(-50, 530), st.integers(1, 250), st.integers(1, 250),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(shape, max_size=4), st.sampled_from(COLORS), st.integers(0, 40),
       st.integers(0, 10**6), st.sampled_from([(480, 640), (240, 320), (121, 161)]))
def test_parity_with_the_lecture_on_random_frames(shapes, color, noise, seed, size):
    shapes = [(k, c, x, y, a) if k == "circle" else (k, c, x, y, a, b) for k, c, x, y, a, b in shapes]
    assert_same(frame_with(shapes, size=size, noise=noise, seed=seed), color)


@pytest.mark.parametrize("color", COLORS)
@pytest.mark.parametrize("case, shapes, reason, lin, sign", [
    # before the lecture's 180-degree flip: left in the raw frame is right in the processed one
    ("raw-left", [("circle", None, 120, 240, 40)], Reason.TRACKING, 0.08, -1),
    ("raw-right", [("circle", None, 520, 240, 40)], Reason.TRACKING, 0.08, 1),
    ("center", [("circle", None, 320, 240, 40)], Reason.TRACKING, 0.08, 0),
    ("tiny", [("circle", None, 300, 200, 12)], Reason.TOO_SMALL, 0.0, 0),
    ("huge", [("rect", None, 150, 100, 300, 250)], Reason.ARRIVED, 0.0, 0),
    ("none", [], Reason.NO_TARGET, 0.0, 0),
])
def test_named_cases(color, case, shapes, reason, lin, sign):
    frame = frame_with([(s[0], color, *s[2:]) for s in shapes])
    step = assert_same(frame, color)
    assert step.reason is reason
    assert step.command.linear_x == lin
    assert np.sign(step.command.angular_z) == sign


@pytest.mark.parametrize("params", [
    {"linear_speed": 0.05, "angular_gain": 0.006},
    {"min_area": 1500, "stop_area": 12000},
    {"stop_area": 25000, "max_angular_speed": 0.3, "image_center_tolerance": 10},
])
def test_parity_with_the_lectures_tuning_examples(params):
    for x in (60, 250, 320, 400, 600):
        for r in (15, 40, 90):
            assert_same(frame_with([("circle", "blue", x, 240, r)], noise=10, seed=x), "blue", **params)


def test_other_color_only_gives_zero():
    step = Follower(FollowerConfig(target_color="red")).step(
        frame_with([("circle", "blue", 100, 240, 60)]))
    assert step.reason is Reason.NO_TARGET and step.command.is_stop


def test_flip_none_and_turn_sign():
    frame = frame_with([("circle", "red", 100, 240, 50)])           # left of centre, raw
    up = Follower(FollowerConfig(image_flip="none")).step(frame)
    assert up.error_x < 0 and up.command.angular_z > 0              # left -> counter-clockwise
    rev = Follower(FollowerConfig(image_flip="none", turn_sign=-1)).step(frame)
    assert rev.command.angular_z == -up.command.angular_z
    h = Follower(FollowerConfig(image_flip="horizontal")).step(frame)
    assert h.error_x == -up.error_x - 1 or h.error_x == -up.error_x


def test_hysteresis_holds_the_stop_at_the_edge():
    cfg = FollowerConfig(image_flip="none", stop_hysteresis=0.2)
    f = Follower(cfg)
    near = frame_with([("circle", "red", 320, 240, 80)])    # area ~ 21000: arrive
    edge = frame_with([("circle", "red", 320, 240, 72)])    # area ~ 17000: below stop_area
    assert f.step(near).reason is Reason.ARRIVED
    assert f.step(edge).command.linear_x == 0.0             # still held by hysteresis
    assert Follower(FollowerConfig(image_flip="none")).step(edge).command.linear_x == 0.08


def test_process_scale_chooses_the_same_blob():
    frame = frame_with([("circle", "green", 200, 300, 60), ("circle", "green", 500, 100, 25)],
                       noise=15, seed=4)
    full = Follower(FollowerConfig(target_color="green")).step(frame)
    half = Follower(FollowerConfig(target_color="green", process_scale=0.5)).step(frame)
    assert abs(half.blob.cx - full.blob.cx) <= 2 and abs(half.blob.cy - full.blob.cy) <= 2
    assert half.blob.area == pytest.approx(full.blob.area, rel=0.05)
    assert np.sign(half.command.angular_z) == np.sign(full.command.angular_z)


@pytest.mark.parametrize("bad", [None, np.zeros((480, 640), np.uint8),
                                 np.zeros((480, 640, 4), np.uint8),
                                 np.zeros((480, 640, 3), np.float32), np.zeros((0, 0, 3), np.uint8)])
def test_bad_frames_raise(bad):
    with pytest.raises(ValueError, match="frame"):
        Follower().step(bad)


def test_invalid_config_rejected_by_follower():
    with pytest.raises(ValueError, match="angular_gain"):
        Follower(FollowerConfig(angular_gain=-1))
    f = Follower()
    with pytest.raises(ValueError, match="target_color"):
        f.config = FollowerConfig(target_color="pink")
    assert f.config.target_color == "red"


def test_orient_refuses_an_unknown_flip_name_instead_of_doing_nothing():
    from colorlab import orient
    frame = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    assert orient(frame, "none") is frame
    assert orient(frame, "both").tolist() == frame[::-1, ::-1].tolist()
    assert orient(frame, "horizontal").tolist() == frame[:, ::-1].tolist()
    for bad in ("Both", "180", "", None):
        with pytest.raises(ValueError, match="unknown flip .*none, horizontal, vertical, both"):
            orient(frame, bad)


def test_a_frame_is_checked_once_per_step(monkeypatch):
    import colorlab.blobs
    import colorlab.color
    import colorlab.follower

    calls = []
    for module in (colorlab.follower, colorlab.color, colorlab.blobs):
        for name in ("check_bgr", "check_hsv", "check_mask"):
            if hasattr(module, name):
                real = getattr(module, name)
                monkeypatch.setattr(module, name,
                                    lambda a, *r, _n=name, _f=real, **k: calls.append(_n) or _f(a, *r, **k))
    frame = frame_with([("circle", "red", 200, 240, 50)])
    step = Follower().step(frame)
    assert step.reason is Reason.TRACKING and calls == ["check_bgr"]
    assert np.array_equal(step.image, frame[::-1, ::-1])        # the oriented frame, on demand
