from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from colorlab import ENCODINGS, image_from_msg, image_to_msg_fields

LOSSLESS = ["bgr8", "rgb8", "bgra8", "rgba8", "8UC3"]
YUV = ["yuv422", "uyvy", "yuv422_yuy2", "yuyv"]


def msg(**fields):
    return SimpleNamespace(**fields)


def test_rgb8_red_stays_red():
    # one red pixel as the robot's camera sends it (rgb8): R=255 first
    m = msg(encoding="rgb8", height=1, width=1, step=3, data=bytes([255, 0, 0]))
    assert image_from_msg(m)[0, 0].tolist() == [0, 0, 255]   # BGR: red in the last channel
    m.encoding = "bgr8"
    assert image_from_msg(m)[0, 0].tolist() == [255, 0, 0]   # the same bytes as bgr8 are blue


def test_padded_rows_are_honoured():
    w, h, step = 3, 2, 16
    data = bytearray(step * h)
    for y in range(h):
        for x in range(w):
            data[y * step + 3 * x: y * step + 3 * x + 3] = bytes([10 * y, x, 200])
    img = image_from_msg(msg(encoding="rgb8", height=h, width=w, step=step, data=bytes(data)))
    assert img.shape == (2, 3, 3)
    assert img[1, 2].tolist() == [200, 2, 10]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(LOSSLESS), st.integers(1, 9), st.integers(1, 9), st.integers(0, 7),
       st.integers(0, 2**32 - 1))
def test_lossless_round_trip_with_and_without_padding(enc, h, w, pad, seed):
    bgr = np.random.default_rng(seed).integers(0, 256, (h, w, 3)).astype(np.uint8)
    fields = image_to_msg_fields(bgr, enc, padding=pad)
    assert fields["step"] == w * (4 if "a" in enc[:4] else 3) + pad
    assert len(fields["data"]) == fields["step"] * h
    assert np.array_equal(image_from_msg(msg(**fields)), bgr)


@pytest.mark.parametrize("enc", ["mono8", "8UC1", "mono16", "16UC1"])
@pytest.mark.parametrize("pad", [0, 5])
def test_mono_round_trip(enc, pad):
    gray = np.arange(256, dtype=np.uint8).reshape(16, 16)
    fields = image_to_msg_fields(gray, enc, padding=pad)
    out = image_from_msg(msg(**fields))
    assert out.shape == (16, 16, 3) and np.array_equal(out[:, :, 0], gray)
    assert np.array_equal(out[:, :, 0], out[:, :, 2])


def test_mono16_big_endian_flag():
    value = 0xAB12
    le = msg(encoding="mono16", height=1, width=1, step=2, is_bigendian=0,
             data=value.to_bytes(2, "little"))
    be = msg(encoding="mono16", height=1, width=1, step=2, is_bigendian=1,
             data=value.to_bytes(2, "big"))
    assert image_from_msg(le)[0, 0, 0] == 0xAB == image_from_msg(be)[0, 0, 0]


@pytest.mark.parametrize("enc", YUV)
@pytest.mark.parametrize("pad", [0, 4])
def test_yuv422_round_trip_on_flat_colors(enc, pad):
    colors = [(30, 30, 220), (40, 200, 40), (220, 80, 20), (20, 220, 230), (128, 128, 128)]
    bgr = np.repeat(np.array(colors, np.uint8)[None], 4, axis=0).repeat(2, axis=1)   # pairs equal
    fields = image_to_msg_fields(bgr, enc, padding=pad)
    assert fields["step"] == bgr.shape[1] * 2 + pad
    out = image_from_msg(msg(**fields))
    assert np.abs(out.astype(int) - bgr.astype(int)).max() <= 4


def test_uyvy_and_yuyv_byte_orders_differ_in_meaning():
    u, y, v = 90, 120, 240             # a reddish pixel pair
    uyvy = msg(encoding="yuv422", height=1, width=2, step=4, data=bytes([u, y, v, y]))
    yuyv = msg(encoding="yuv422_yuy2", height=1, width=2, step=4, data=bytes([y, u, y, v]))
    a, b = image_from_msg(uyvy), image_from_msg(yuyv)
    assert np.array_equal(a, b)
    assert a[0, 0, 2] > a[0, 0, 0]      # red channel above blue


def test_array_data_as_rclpy_and_rosbags_give_it():
    import array
    raw = bytes([1, 2, 3, 4, 5, 6])
    for data in (array.array("B", raw), np.frombuffer(raw, np.uint8), bytearray(raw), memoryview(raw)):
        out = image_from_msg(msg(encoding="bgr8", height=1, width=2, step=6, data=data))
        assert out.reshape(-1).tolist() == list(raw)


@pytest.mark.parametrize("fields, match", [
    ({"encoding": "rgb8", "height": 2, "width": 2, "step": 6, "data": bytes(11)}, "11 bytes"),
    ({"encoding": "bayer_rggb8", "height": 2, "width": 2, "step": 2, "data": bytes(4)}, "unsupported"),
    ({"encoding": "rgb8", "height": 0, "width": 2, "step": 6, "data": b""}, "zero size"),
    ({"encoding": "rgb8", "height": 2, "width": 2, "step": 5, "data": bytes(10)}, "step 5"),
    ({"encoding": "rgb8", "height": 100000, "width": 100000, "step": 300000, "data": b""}, "larger"),
    ({"encoding": "yuv422", "height": 1, "width": 3, "step": 6, "data": bytes(6)}, "even width"),
    ({"encoding": "rgb8", "height": 1, "width": 1, "step": 3}, "no field 'data'"),
])
def test_malformed_messages_raise_with_the_reason(fields, match):
    with pytest.raises(ValueError, match=match):
        image_from_msg(msg(**fields))


def test_every_encoding_listed_can_be_written_and_read():
    bgr = np.full((2, 4, 3), (10, 20, 200), np.uint8)
    for enc in ENCODINGS:
        out = image_from_msg(msg(**image_to_msg_fields(bgr, enc)))
        assert out.shape == (2, 4, 3), enc


def test_encode_rejects_bad_input():
    with pytest.raises(ValueError, match="unsupported"):
        image_to_msg_fields(np.zeros((2, 2, 3), np.uint8), "jpeg")
    with pytest.raises(ValueError, match="img"):
        image_to_msg_fields(np.zeros((2, 2), np.float32), "bgr8")


def test_data_is_what_humble_takes_without_a_check_and_tiny_rgb8_frames_convert():
    """array.array('B') skips Humble's per-element check; a 1x1 rgb8 frame converts even on
    OpenCV 4.5.4 (Ubuntu 22.04's), whose cvtColor refuses it."""
    import array

    fields = image_to_msg_fields(np.full((1, 1, 3), (0, 0, 255), np.uint8), "rgb8")
    assert isinstance(fields["data"], array.array) and fields["data"].typecode == "B"
    assert fields["data"].tolist() == [255, 0, 0]
    assert image_from_msg(msg(**fields))[0, 0].tolist() == [0, 0, 255]


def test_an_opencv_refusal_is_a_bad_frame_not_a_crash(monkeypatch):
    """Whatever OpenCV cannot convert is a ValueError, which the node counts as a bad frame."""
    import cv2

    import colorlab.rosimg as rosimg

    def refuse(*_a, **_k):
        raise cv2.error("OpenCV(4.5.4) color.simd_helpers.hpp:92: error: (-2:Unspecified error)\n"
                        "> Invalid number of channels in input image")
    monkeypatch.setattr(rosimg.cv2, "cvtColor", refuse)
    frame = image_to_msg_fields(np.zeros((8, 8, 3), np.uint8), "bgr8")
    frame["encoding"] = "rgb8"
    with pytest.raises(ValueError, match="cannot convert this 8x8 rgb8 image: > Invalid number"):
        image_from_msg(msg(**frame))
