import cv2
import numpy as np
import pytest
from helpers import BGR
from hypothesis import given
from hypothesis import strategies as st

from colorlab import PRESETS, HSVRange, color_mask, resolve, to_hsv


def hsv_pixels(values):
    return np.array([values], np.uint8)


def test_red_wraps_through_zero_at_178_and_2():
    hsv = hsv_pixels([(178, 200, 200), (2, 200, 200), (179, 200, 200), (0, 200, 200),
                      (11, 200, 200), (169, 200, 200), (90, 200, 200)])
    assert color_mask(hsv, "red").tolist() == [[255, 255, 255, 255, 0, 0, 0]]


def test_single_wrapping_range_equals_two_bands():
    wrap = HSVRange((170, 100, 80), (10, 255, 255))
    assert wrap.wraps and not HSVRange((0, 0, 0), (10, 255, 255)).wraps
    rng = np.random.default_rng(1)
    hsv = rng.integers(0, [180, 256, 256], size=(60, 80, 3)).astype(np.uint8)
    assert np.array_equal(color_mask(hsv, wrap), color_mask(hsv, "red"))


@pytest.mark.parametrize(
    "color, inside, outside",
    [
        ("red", [(0, 100, 80), (10, 255, 255), (170, 100, 80), (179, 255, 255)],
         [(11, 200, 200), (169, 200, 200), (5, 99, 200), (5, 200, 79)]),
        ("green", [(40, 80, 80), (85, 255, 255)], [(39, 200, 200), (86, 200, 200), (60, 79, 200)]),
        ("blue", [(95, 80, 80), (130, 255, 255)], [(94, 200, 200), (131, 200, 200), (100, 200, 79)]),
        ("yellow", [(20, 100, 100), (35, 255, 255)],
         [(19, 200, 200), (36, 200, 200), (25, 99, 200), (25, 200, 99)]),
    ],
)
def test_lecture_band_edges(color, inside, outside):
    assert color_mask(hsv_pixels(inside), color).min() == 255
    assert color_mask(hsv_pixels(outside), color).max() == 0


def test_presets_are_the_lecture_numbers_plus_orange_and_purple():
    assert [(r.lower, r.upper) for r in PRESETS["red"]] == [
        ((0, 100, 80), (10, 255, 255)), ((170, 100, 80), (180, 255, 255))]
    assert PRESETS["green"][0].lower == (40, 80, 80) and PRESETS["green"][0].upper == (85, 255, 255)
    assert PRESETS["blue"][0].lower == (95, 80, 80) and PRESETS["blue"][0].upper == (130, 255, 255)
    assert PRESETS["yellow"][0].lower == (20, 100, 100)
    assert PRESETS["yellow"][0].upper == (35, 255, 255)
    assert {"orange", "purple"} <= set(PRESETS)


@pytest.mark.parametrize("name", list(BGR))
def test_each_test_color_is_found_by_its_preset_only(name):
    hsv = to_hsv(np.full((4, 4, 3), BGR[name], np.uint8))
    hits = [c for c in PRESETS if color_mask(hsv, c).all()]
    assert hits == [name]


def test_to_hsv_is_bgr_order():
    assert to_hsv(np.array([[[0, 0, 255]]], np.uint8))[0, 0, 0] == 0      # red
    assert to_hsv(np.array([[[255, 0, 0]]], np.uint8))[0, 0, 0] == 120    # blue


@given(st.integers(0, 179), st.integers(0, 179), st.integers(0, 179))
def test_mask_is_uint8_zero_or_255_and_matches_contains(h_lo, h_hi, h):
    rng = HSVRange((h_lo, 50, 50), (h_hi, 255, 255))
    hsv = hsv_pixels([(h, 100, 100), (h, 10, 100)])
    m = color_mask(hsv, rng)
    assert m.dtype == np.uint8 and set(np.unique(m)) <= {0, 255}
    assert (m[0, 0] == 255) == rng.contains(h, 100, 100)
    assert m[0, 1] == 0


@pytest.mark.parametrize("bad", [None, np.zeros((4, 4), np.uint8), np.zeros((4, 4, 4), np.uint8),
                                 np.zeros((4, 4, 3), np.float32), np.zeros((0, 4, 3), np.uint8)])
def test_bad_images_raise_clear_errors(bad):
    with pytest.raises(ValueError, match="expected|empty"):
        to_hsv(bad)
    with pytest.raises(ValueError):
        color_mask(bad, "red")


def test_unknown_color_is_an_error_not_red():
    with pytest.raises(ValueError, match="unknown color 'pink'.*red"):
        resolve("pink")
    with pytest.raises(ValueError):
        color_mask(np.zeros((2, 2, 3), np.uint8), "pink")


@pytest.mark.parametrize("lower, upper, msg", [
    ((181, 0, 0), (10, 255, 255), "0-179"),
    ((0, 256, 0), (10, 255, 255), "outside"),
    ((0, 200, 0), (10, 100, 255), "only hue may wrap"),
    ((0, 0), (10, 255, 255), "three numbers"),
    ((0.5, 0, 0), (10, 255, 255), "whole number"),
])
def test_hsvrange_rejects_bad_bounds(lower, upper, msg):
    with pytest.raises(ValueError, match=msg):
        HSVRange(lower, upper)


def test_hue_180_selects_what_179_selects():
    hsv = to_hsv(np.random.default_rng(3).integers(0, 256, (50, 50, 3)).astype(np.uint8))
    a = color_mask(hsv, HSVRange((170, 0, 0), (180, 255, 255)))
    b = color_mask(hsv, HSVRange((170, 0, 0), (179, 255, 255)))
    assert np.array_equal(a, b)
    assert int(cv2.cvtColor(np.full((1, 1, 3), (10, 0, 255), np.uint8), cv2.COLOR_BGR2HSV)[0, 0, 0]) > 170


@given(st.lists(st.tuples(st.integers(0, 180), st.integers(0, 180), st.integers(0, 255),
                          st.integers(0, 255)), min_size=1, max_size=3), st.integers(0, 2**31))
def test_mask_equals_or_of_inrange_over_bands(bounds, seed):
    ranges = [HSVRange((a, min(s, v), min(s, v)), (b, max(s, v), 255)) for a, b, s, v in bounds]
    hsv = np.random.default_rng(seed).integers(0, 256, (17, 23, 3)).astype(np.uint8)
    expected = np.zeros((17, 23), np.uint8)
    for r in ranges:
        for lo, hi in r.bands():
            expected |= cv2.inRange(hsv, lo, hi)
    assert np.array_equal(color_mask(hsv, ranges), expected)


def _all_colours_hsv():
    b = np.arange(1 << 24, dtype=np.uint32)
    bgr = np.stack([b >> 16, (b >> 8) & 255, b & 255], -1).astype(np.uint8).reshape(4096, 4096, 3)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)


def test_fast_threshold_equals_color_mask_on_every_bgr_colour():
    from colorlab.color import _plan, threshold

    hsv = _all_colours_hsv()                      # all 2^24 BGR colours, as OpenCV converts them
    for name in PRESETS:
        assert all(g.lo is not None for g in _plan(resolve(name), 179))    # the fast path runs
        expected = color_mask(hsv, name)
        assert np.array_equal(threshold(hsv, resolve(name)), expected), name
    lecture_red = cv2.bitwise_or(cv2.inRange(hsv, (0, 100, 80), (10, 255, 255)),
                                 cv2.inRange(hsv, (170, 100, 80), (180, 255, 255)))
    assert np.array_equal(threshold(hsv, resolve("red")), lecture_red)


@given(st.lists(st.tuples(st.integers(0, 180), st.integers(0, 180), st.integers(0, 255),
                          st.integers(0, 255), st.integers(0, 255), st.integers(0, 255)),
                min_size=1, max_size=3), st.integers(0, 2**31))
def test_fast_threshold_equals_color_mask_for_any_ranges(bounds, seed):
    from colorlab.color import threshold

    ranges = tuple(HSVRange((a, min(s1, s2), min(v1, v2)), (b, max(s1, s2), max(v1, v2)))
                   for a, b, s1, s2, v1, v2 in bounds)
    bgr = np.random.default_rng(seed).integers(0, 256, (31, 37, 3)).astype(np.uint8)
    hsv = to_hsv(bgr)
    assert np.array_equal(threshold(hsv, ranges), color_mask(hsv, ranges))
    assert np.array_equal(threshold(hsv[:, ::2], ranges), color_mask(hsv[:, ::2], ranges))


def test_check_hsv_checks_shape_and_type_not_hue():
    from colorlab._validate import check_hsv

    odd = np.full((2, 2, 3), 200, np.uint8)                 # hue 200: not from cvtColor
    assert check_hsv(odd) is odd
    rng = HSVRange((0, 0, 0), (180, 255, 255))            # every hue OpenCV makes
    assert color_mask(odd, rng).max() == cv2.inRange(odd, (0, 0, 0), (180, 255, 255)).max() == 0
    with pytest.raises(ValueError, match="hsv"):
        check_hsv(np.zeros((2, 2), np.uint8))
