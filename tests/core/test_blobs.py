import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from colorlab import Blob, clean_mask, largest_blob, measure


def square_mask(x, y, w, h, shape=(240, 320)):
    m = np.zeros(shape, np.uint8)
    m[y:y + h, x:x + w] = 255
    return m


def test_clean_mask_removes_specks_and_keeps_objects():
    m = square_mask(100, 100, 40, 40)
    m[10, 10] = m[12, 200] = 255                           # specks
    out = clean_mask(m)
    assert out[10, 10] == 0 and out[12, 200] == 0
    assert out[120, 120] == 255
    # erode 1 then dilate 2 with a 5x5 kernel: the square grows by 2 px a side
    assert largest_blob(out).bbox == (98, 98, 44, 44)


def test_clean_mask_with_no_iterations_is_identity():
    m = square_mask(5, 5, 3, 3)
    assert np.array_equal(clean_mask(m, erode=0, dilate=0), m)


def test_largest_blob_picks_largest_and_measures_it():
    m = square_mask(10, 10, 20, 20) | square_mask(200, 100, 60, 40)
    b = largest_blob(m)
    assert isinstance(b, Blob)
    assert b.bbox == (200, 100, 60, 40)
    assert (b.cx, b.cy) == (229, 119)
    assert b.area == pytest.approx(59 * 39)    # contour area of a 60x40 pixel square


def test_min_area_and_empty():
    m = square_mask(10, 10, 20, 20)
    assert largest_blob(m, min_area=19 * 19) is not None
    assert largest_blob(m, min_area=19 * 19 + 1) is None
    assert largest_blob(np.zeros((50, 50), np.uint8)) is None


def test_m00_zero_is_safe():
    line = np.zeros((50, 50), np.uint8)
    line[10, 5:40] = 255                       # a one-pixel line: contour area and m00 are 0
    assert largest_blob(line) is None
    assert measure(np.array([[[3, 3]]], np.int32)) is None


@given(st.integers(0, 200), st.integers(0, 150), st.integers(3, 80), st.integers(3, 60),
       st.integers(-100, 100), st.integers(-80, 80))
def test_shifting_a_blob_shifts_its_centroid_by_the_same_amount(x, y, w, h, dx, dy):
    shape = (300, 400)
    x2, y2 = x + dx, y + dy
    if min(x2, y2) < 0 or x2 + w > shape[1] or y2 + h > shape[0]:
        return
    a = largest_blob(square_mask(x, y, w, h, shape))
    b = largest_blob(square_mask(x2, y2, w, h, shape))
    assert (b.cx - a.cx, b.cy - a.cy) == (dx, dy)
    assert b.area == a.area


@pytest.mark.parametrize("bad", [None, np.zeros((5, 5, 3), np.uint8), np.zeros((5, 5), np.float64)])
def test_bad_masks_raise(bad):
    with pytest.raises(ValueError, match="mask"):
        largest_blob(bad)
    with pytest.raises(ValueError, match="mask"):
        clean_mask(bad)


@pytest.mark.parametrize("kw", [{"kernel": 0}, {"erode": -1}, {"dilate": 1.5}])
def test_bad_morphology_parameters(kw):
    with pytest.raises(ValueError, match=list(kw)[0]):
        clean_mask(square_mask(1, 1, 5, 5), **kw)


def test_negative_min_area_rejected():
    with pytest.raises(ValueError, match="min_area"):
        largest_blob(square_mask(1, 1, 5, 5), min_area=-1)


def _reference_clean(mask, k, e, d, flip):
    import cv2

    se = np.ones((k, k), np.uint8)
    out = cv2.erode(mask, se, iterations=e) if e else mask.copy()
    out = cv2.dilate(out, se, iterations=d) if d else out
    return out if flip is None else cv2.flip(out, flip) if k % 2 else out


@given(st.lists(st.tuples(st.integers(-20, 330), st.integers(-20, 250), st.integers(1, 60),
                          st.integers(1, 60)), max_size=4),
       st.integers(1, 8), st.integers(0, 3), st.integers(0, 3),
       st.sampled_from([None, 1, 0, -1]), st.integers(0, 40), st.integers(0, 2**31))
def test_clean_region_is_full_frame_morphology_and_its_contours(rects, k, e, d, flip, specks, seed):
    import cv2

    from colorlab.blobs import clean_region, contours_in, square

    mask = np.zeros((240, 320), np.uint8)
    for x, y, w, h in rects:
        mask[max(0, y):max(0, y + h), max(0, x):max(0, x + w)] = 255
    rng = np.random.default_rng(seed)
    mask[rng.integers(0, 240, specks), rng.integers(0, 320, specks)] = 255
    source = mask if flip is None or k % 2 else cv2.flip(mask, flip)   # even: flipped first
    expected = _reference_clean(source, k, e, d, flip)
    out, region = clean_region(mask, square(k), e, d, flip)
    assert np.array_equal(out, expected)
    assert mask.max() == 0 or out[:, :].max() == 0 or region is not None
    full = cv2.findContours(expected, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[-2]
    mine = contours_in(out, region)
    assert len(mine) == len(full) and all(np.array_equal(a, b) for a, b in zip(mine, full, strict=True))
    assert np.array_equal(clean_mask(mask, k, e, d), _reference_clean(mask, k, e, d, None))
