import dataclasses

import pytest

from colorlab import FollowerConfig, HSVRange

LECTURE = {
    "image_topic": "/camera/image_raw", "cmd_vel_topic": "/cmd_vel", "target_color": "red",
    "linear_speed": 0.08, "angular_gain": 0.004, "min_area": 800, "stop_area": 18000,
    "max_angular_speed": 0.8, "image_center_tolerance": 40,
}


def test_lecture_defaults():
    cfg = FollowerConfig()
    for name, value in LECTURE.items():
        assert getattr(cfg, name) == value and type(getattr(cfg, name)) is type(value)
    assert {p.name for p in FollowerConfig.params() if p.lecture} == set(LECTURE)
    assert cfg.image_flip == "both" and cfg.frame_timeout == 0.5 and cfg.publish_debug == "auto"
    assert cfg.stop_hysteresis == 0.0 and cfg.process_scale == 1.0 and cfg.turn_sign == 1


def test_every_field_has_a_description_and_a_range_or_choices():
    for p in FollowerConfig.params():
        assert p.description
        if p.kind in ("int", "float"):
            assert p.choices is not None or (p.low is not None and p.high is not None), p.name


def _edges(p):
    if p.choices is not None:
        return list(p.choices), ["not-a-choice" if p.kind == "str" else 0]
    if p.kind == "int3":
        return [(0, 0, 0), (179, 255, 255)], [(0, 0), (0, 256, 0), (-1, 0, 0), "red"]
    if p.kind == "str":
        return ["/x"], ["", 5]
    step = 1 if p.kind == "int" else 1e-9
    bad = [p.low - step, p.high + step, "1", float("nan"), True]
    if p.kind == "int":
        bad.append(p.low + 0.5)
    return [p.low, p.high], bad


@pytest.mark.parametrize("p", FollowerConfig.params(), ids=lambda p: p.name)
def test_validate_on_every_fields_edges(p):
    good, bad = _edges(p)
    base = FollowerConfig(min_area=0, stop_area=1)
    for value in good:
        if p.name == "min_area" and value >= base.stop_area:
            base = dataclasses.replace(base, stop_area=2_000_000)
            value = min(value, 1_999_999)
        if p.name == "stop_area":
            value = max(value, 1)
        dataclasses.replace(base, **{p.name: value}).validate()
    for value in bad:
        with pytest.raises(ValueError, match=p.name):
            dataclasses.replace(base, **{p.name: value}).validate()


def test_unknown_color_rejected_with_the_list():
    with pytest.raises(ValueError, match="target_color='pink' is not allowed: one of red, green"):
        FollowerConfig(target_color="pink").validate()


def test_stop_area_must_exceed_min_area():
    with pytest.raises(ValueError, match="stop_area=800 must be greater than min_area=800"):
        FollowerConfig(stop_area=800).validate()


def test_custom_color_range():
    cfg = FollowerConfig(target_color="custom", custom_hsv_lower=(170, 90, 90),
                         custom_hsv_upper=(8, 255, 255)).validate()
    assert cfg.hsv_ranges() == (HSVRange((170, 90, 90), (8, 255, 255)),)
    with pytest.raises(ValueError, match="custom_hsv"):
        FollowerConfig(target_color="custom", custom_hsv_lower=(0, 200, 0),
                       custom_hsv_upper=(10, 100, 255)).validate()


def test_from_mapping_coerces_and_rejects_unknown_names():
    cfg = FollowerConfig.from_mapping({"linear_speed": 0, "min_area": 900.0,
                                       "custom_hsv_lower": [1, 2, 3]})
    assert cfg.linear_speed == 0.0 and isinstance(cfg.linear_speed, float)
    assert cfg.min_area == 900 and isinstance(cfg.min_area, int)
    assert cfg.custom_hsv_lower == (1, 2, 3)
    with pytest.raises(ValueError, match="unknown parameter.*speed"):
        FollowerConfig.from_mapping({"speed": 0.1})
    with pytest.raises(ValueError, match="linear_speed"):
        FollowerConfig().replace(linear_speed=0.3)


def test_numpy_values_are_accepted_as_plain_numbers():
    import numpy as np

    cfg = FollowerConfig().replace(target_color="custom", custom_hsv_lower=np.array([170, 90, 90]),
                                   custom_hsv_upper=(np.int64(8), 255, 255), min_area=np.int32(900),
                                   linear_speed=np.float32(0.05))
    assert cfg.custom_hsv_lower == (170, 90, 90) and type(cfg.custom_hsv_upper[0]) is int
    assert type(cfg.min_area) is int and type(cfg.linear_speed) is float
    with pytest.raises(ValueError, match="min_area"):
        FollowerConfig().replace(min_area=np.float64(900.5))
    import array  # how rclpy hands over integer arrays

    cfg = FollowerConfig().replace(custom_hsv_lower=array.array("q", [5, 6, 7]))
    assert cfg.custom_hsv_lower == (5, 6, 7)
