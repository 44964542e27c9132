"""colorlab.rosimg's CompressedImage decoding (what the node does on a /compressed topic)."""

from types import SimpleNamespace

import numpy as np
import pytest

from colorlab.rosimg import MAX_PIXELS, compressed_fields, image_from_compressed


def _img(w=64, h=48):
    img = np.zeros((h, w, 3), np.uint8)
    img[:, : w // 2] = (0, 0, 255)                 # red left half, blue right half
    img[:, w // 2:] = (255, 0, 0)
    return img


@pytest.mark.parametrize("fmt", ["jpeg", "png"])
def test_round_trip_keeps_size_and_channel_order(fmt):
    img = _img()
    out = image_from_compressed(SimpleNamespace(**compressed_fields(img, fmt)))
    assert out.shape == img.shape and out.dtype == np.uint8
    assert out[24, 5, 2] > 200 and out[24, 5, 0] < 60          # red stays red (BGR)
    assert out[24, 60, 0] > 200 and out[24, 60, 2] < 60
    if fmt == "png":
        assert np.array_equal(out, img)


def test_image_transport_format_strings_are_accepted():
    data = compressed_fields(_img(), "jpeg")["data"]
    for fmt in ("jpeg", "rgb8; jpeg compressed bgr8", "bgr8; jpeg compressed bgr8", ""):
        assert image_from_compressed(SimpleNamespace(format=fmt, data=data)).shape == (48, 64, 3)


def _with_jpeg_size(data: bytes, w: int, h: int) -> bytes:
    i = 2
    while True:
        marker, length = data[i + 1], int.from_bytes(data[i + 2:i + 4], "big")
        if marker in (0xC0, 0xC1, 0xC2):
            return data[:i + 5] + h.to_bytes(2, "big") + w.to_bytes(2, "big") + data[i + 9:]
        i += 2 + length


def test_a_header_announcing_a_huge_image_is_refused_before_decoding():
    data = compressed_fields(_img(), "jpeg")["data"].tobytes()
    bomb = _with_jpeg_size(data, 65000, 65000)
    assert 65000 * 65000 > MAX_PIXELS
    with pytest.raises(ValueError, match="65000x65000 is larger than"):
        image_from_compressed(SimpleNamespace(format="jpeg", data=bomb))


@pytest.mark.parametrize("fmt, data, match", [
    ("16UC1; compressedDepth png", None, "compressedDepth"),
    ("jpeg", b"", "neither JPEG nor PNG"),
    ("jpeg", b"GIF89a......", "neither JPEG nor PNG"),
    ("tiff", None, "unsupported compressed format"),
    ("jpeg", "short", "no readable image size"),
])
def test_bad_compressed_frames_name_the_problem(fmt, data, match):
    good = compressed_fields(_img(), "jpeg")["data"]
    data = good if data is None else good[:20] if data == "short" else data
    with pytest.raises(ValueError, match=match):
        image_from_compressed(SimpleNamespace(format=fmt, data=data))
