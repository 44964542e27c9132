import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from colorlab import MAX_ANGULAR_Z, MAX_LINEAR_X, Command, drive, steer

anything = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10**9, 10**9)


def test_target_right_turns_clockwise_left_turns_counter_clockwise():
    assert steer(100, 0.004, 40, 0.8) == pytest.approx(-0.4)
    assert steer(-100, 0.004, 40, 0.8) == pytest.approx(0.4)
    assert steer(100, 0.004, 40, 0.8, sign=-1) == pytest.approx(0.4)


def test_deadband_edge():
    assert steer(40, 0.004, 40, 0.8) == 0.0
    assert steer(-40, 0.004, 40, 0.8) == 0.0
    assert steer(41, 0.004, 40, 0.8) == pytest.approx(-0.164)


def test_saturation():
    assert steer(320, 0.004, 40, 0.8) == -0.8
    assert steer(-320, 0.01, 40, 5.0) == MAX_ANGULAR_Z


def test_drive_stop_area_edge_and_hysteresis():
    assert drive(17999.5, 18000, 0.08) == 0.08
    assert drive(18000, 18000, 0.08) == 0.0
    assert drive(17000, 18000, 0.08, hysteresis=0.1, arrived=True) == 0.0
    assert drive(16199, 18000, 0.08, hysteresis=0.1, arrived=True) == 0.08
    assert drive(17000, 18000, 0.08, hysteresis=0.1, arrived=False) == 0.08
    assert drive(100, 18000, 1.0) == MAX_LINEAR_X


def test_unmeasurable_area_never_drives():
    assert drive(float("nan"), 18000, 0.08) == 0.0
    assert drive(float("-inf"), 18000, 0.08) == 0.0
    assert drive(None, 18000, 0.08) == 0.0


@given(anything, anything, anything, anything, st.sampled_from([1, -1]))
def test_steer_is_always_finite_and_inside_limits(e, g, t, m, s):
    w = steer(e, g, t, m, s)
    assert math.isfinite(w) and abs(w) <= MAX_ANGULAR_Z


@given(anything, anything, anything, anything, st.booleans())
def test_drive_is_always_finite_and_inside_limits(a, sa, v, h, arrived):
    x = drive(a, sa, v, h if isinstance(h, float) and 0 <= h <= 0.5 else 0.0, arrived)
    assert math.isfinite(x) and abs(x) <= MAX_LINEAR_X


@given(anything, anything)
def test_command_is_clamped_and_never_nan(x, z):
    c = Command(x, z)
    assert math.isfinite(c.linear_x) and math.isfinite(c.angular_z)
    assert abs(c.linear_x) <= MAX_LINEAR_X and abs(c.angular_z) <= MAX_ANGULAR_Z


def test_command_nan_and_inf_become_stop():
    assert Command(float("nan"), float("inf")).is_stop
    assert Command(5, -9) == Command(MAX_LINEAR_X, -MAX_ANGULAR_Z)
