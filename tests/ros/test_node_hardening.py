"""The follower's refusals, stops and error handling over real DDS (issue 14's findings)."""

import itertools
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from rosharness import frame_fields, ros_env

from colorlab import image_to_msg_fields
from colorlab.rosimg import compressed_fields

LEFT = frame_fields("red", 20.0)
HERE = Path(__file__).parent


def zero(c):
    return c.linear == 0.0 and c.angular == 0.0


def steady(t, fields, seconds=1.0):
    last = t.feed(fields, seconds)
    t.spin(0.2)
    return [c for c in t.cmds if last - seconds / 2 < c.t <= last + 0.2]


def answer(t, fields, tries=3):
    """Publish one frame (again, if best effort lost it) until a command answers it."""
    for _ in range(tries):
        before = len(t.cmds)
        t.publish(fields)
        end = time.monotonic() + 1.0
        while time.monotonic() < end and len(t.cmds) == before:
            t.spin(0.02)
        if len(t.cmds) > before:
            return t.cmds[before:]
    return []


def status(t):
    t.status.clear()
    return t.wait_for(lambda: t.status and t.status[-1], 5, "status")


SIZES = [(1, 1), (2, 1), (1, 2), (2, 2), (3, 3), (7, 5), (16, 9), (31, 17), (64, 48), (320, 240)]


def test_frames_of_every_size_with_every_debug_setting_are_answered_without_error(ros):
    start, t = ros
    node = start(frame_timeout=5.0)          # no watchdog stops in between
    t.wait_for_node()
    t.subscribe_debug(True)                  # so 'auto' publishes as well
    red = {size: image_to_msg_fields(np.full((size[1], size[0], 3), (0, 0, 255), np.uint8), "rgb8")
           for size in SIZES}
    unanswered = []
    for mode, scale, pscale in itertools.product(("always", "auto", "never"), (0.1, 0.5, 1.0),
                                                 (0.1, 1.0)):
        for r in t.set_parameters(publish_debug=mode, debug_scale=scale, process_scale=pscale):
            assert r.successful, r.reason
        for size, fields in red.items():
            got = answer(t, fields)
            if not got:
                unanswered.append((mode, scale, pscale, size))
            # a solid red frame: tracking (drive or arrive), never NaN, never an error
            assert all(abs(c.angular) < 1e-9 for c in got), (mode, scale, size, got)
    assert len(unanswered) <= 3, unanswered          # best effort may lose a frame now and then
    s = status(t)
    assert s["errors"] == 0 and s["bad_frames"] == 0, s
    assert s["frames"] >= len(SIZES) * 18 - 3
    assert s["debug_images"] > 0
    assert node.proc.poll() is None
    assert steady(t, LEFT)[-1].angular > 0.1                 # still following afterwards


def test_a_bug_inside_the_frame_callback_stops_counts_and_the_node_keeps_working(ros, tmp_path):
    start, t = ros
    env = {"PYTHONPATH": os.pathsep.join([str(HERE), ros_env(0)["PYTHONPATH"]])}
    node = start(_module="boom_node", _env=env, frame_timeout=5.0)
    t.wait_for_node()
    assert steady(t, LEFT)[-1].angular > 0.1
    boom = image_to_msg_fields(np.full((20, 77, 3), (0, 0, 255), np.uint8), "rgb8")
    answers = [answer(t, boom) for _ in range(12)]
    assert sum(1 for a in answers if a) >= 10
    assert all(zero(c) for a in answers for c in a)
    s = status(t)
    assert s["errors"] >= 10 and s["bad_frames"] == 0, s
    assert node.proc.poll() is None
    assert steady(t, LEFT)[-1].angular > 0.1
    log = node.log()
    assert "error #1 in the frame callback, stopping: RuntimeError: planted bug" in log
    assert log.count("in the frame callback") < s["errors"]            # throttled


def test_invalid_parameters_stop_on_the_configured_cmd_vel_topic(ros):
    start, t = ros
    robot1 = t.listen("/robot1/cmd_vel")
    node = start(target_color="pink", cmd_vel_topic="/robot1/cmd_vel")
    t.wait_for(lambda: robot1, 15, "a stop on /robot1/cmd_vel")
    assert node.wait(10) == 2
    assert zero(robot1[-1]) and not t.cmds          # nothing went to the default /cmd_vel
    assert "pink" in node.log() and "acknowledged by 1 subscriber(s)" in node.log()


def test_a_missing_params_file_still_ends_in_a_stop_and_a_clear_error(ros):
    start, t = ros
    node = start(_args=["--params-file", "/nonexistent/params.yaml"])
    try:
        t.wait_for(lambda: t.cmds, 15, "a stop from the refusing node")
    except AssertionError:
        raise AssertionError(node.log()) from None
    assert node.wait(10) == 2
    assert zero(t.cmds[-1])
    log = node.log()
    assert "cannot read the ROS arguments" in log and "/nonexistent/params.yaml" in log


def test_a_malformed_params_file_stops_on_the_topic_it_names(ros, tmp_path):
    start, t = ros
    bad = tmp_path / "bad.yaml"
    bad.write_text('color_follower_node:\n  ros__parameters:\n    cmd_vel_topic: "/robot1/cmd_vel"\n'
                   '    custom_hsv_lower: [1, "a", 3]\n')
    robot1 = t.listen("/robot1/cmd_vel")
    node = start(_args=["--params-file", str(bad)])
    t.wait_for(lambda: robot1, 15, "a stop on /robot1/cmd_vel")
    assert node.wait(10) == 2
    assert zero(robot1[-1])
    assert "Sequence should be of same type" in node.log()


def test_misspelt_parameters_are_refused_with_did_you_mean(ros, tmp_path):
    start, t = ros
    params = tmp_path / "p.yaml"
    params.write_text("color_follower_node:\n  ros__parameters:\n    linear_sped: 0.05\n"
                      "    stop_aera: 12000\n")
    node = start(_args=["--params-file", str(params)])
    t.wait_for(lambda: t.cmds, 15, "a stop from the refusing node")
    assert node.wait(10) == 2
    assert zero(t.cmds[-1])
    log = node.log()
    assert "'linear_sped' (did you mean 'linear_speed'?)" in log
    assert "'stop_aera' (did you mean 'stop_area'?)" in log


def test_an_integer_for_a_double_is_accepted_at_start_and_live(ros):
    start, t = ros
    start(linear_speed=0, max_angular_speed=1)     # -p linear_speed:=0 is an integer to ROS
    t.wait_for_node()
    cmds = steady(t, LEFT)
    assert cmds and all(c.linear == 0.0 and 0.1 < c.angular <= 1.0 for c in cmds)
    r, = t.set_parameters(linear_speed=0)           # what `ros2 param set ... linear_speed 0` sends
    assert r.successful, r.reason
    r, = t.set_parameters(stop_area=20000.0)        # a whole double for an integer: accepted too
    assert r.successful, r.reason
    r, = t.set_parameters(min_area=800.5)           # not a whole number: refused with the reason
    assert not r.successful and "whole number" in r.reason
    r, = t.set_parameters(linear_speed="fast")
    assert not r.successful and "linear_speed" in r.reason
    r, = t.set_parameters(linear_speed=1)           # an integer out of range is still refused
    assert not r.successful and "0.0-0.22" in r.reason
    r, = t.set_parameters(linear_speed=0.05)
    assert r.successful
    cmds = steady(t, LEFT)
    assert cmds and all(c.linear == pytest.approx(0.05) for c in cmds)


def test_a_second_follower_with_the_same_name_refuses_to_start(ros):
    start, t = ros
    first = start()
    t.wait_for_node()
    assert steady(t, LEFT)[-1].angular > 0.1
    second = start()
    end = time.monotonic() + 20
    while second.proc.poll() is None and time.monotonic() < end:
        t.feed(LEFT, 0.3)
    assert second.proc.poll() == 2, second.log()
    assert "another node named /color_follower_node is already running" in second.log()
    # once the second has gone, one follower answers: one command per frame sent, not two
    # (counted from here: before it stepped down, the second may have answered a few itself)
    t.spin(0.3)
    mark, sent, end = time.monotonic(), 0, time.monotonic() + 1.5
    while time.monotonic() < end:
        t.publish(LEFT)
        sent += 1
        t.spin(1 / 15)
    t.spin(0.3)
    answers = [c for c in t.cmds_after(mark) if not zero(c)]
    assert answers and answers[-1].angular > 0.1 and first.proc.poll() is None
    assert sent // 2 <= len(answers) <= sent + 1, (len(answers), sent)


def test_a_restart_right_after_a_crash_is_not_refused(ros):
    """A SIGKILLed node stays in the DDS graph until its lease ends, but sends no status."""
    start, t = ros
    first = start()
    t.wait_for_node()
    first.signal(signal.SIGKILL)
    first.wait(5)
    t.status.clear()
    again = start()
    t.wait_for(lambda: t.status, 20, "the restarted follower")
    assert steady(t, LEFT)[-1].angular > 0.1 and again.proc.poll() is None


def test_compressed_images_are_followed_and_bad_ones_stop(ros):
    start, t = ros
    topic = "/camera/image_raw/compressed"
    node = start(image_topic=topic, frame_timeout=5.0)
    t.wait_for_node()
    from colorlab.world.scene import Camera, ball_scene, render
    img = render(ball_scene("red", 0.5, 20.0), Camera(320, 240, upside_down=True)).image
    jpeg = compressed_fields(img, "jpeg", 80)
    last = time.monotonic()
    for _ in range(15):
        t.publish_compressed(jpeg, topic)
        last = time.monotonic()
        t.spin(1 / 15)
    t.spin(0.2)
    moving = [c for c in t.cmds if c.t > last - 0.6]
    assert moving and all(c.angular > 0.1 and c.linear == pytest.approx(0.08) for c in moving)
    mark = time.monotonic()
    for bad in ({"format": "jpeg", "data": jpeg["data"][:200]},
                {"format": "16UC1; compressedDepth png", "data": jpeg["data"]},
                {"format": "jpeg", "data": b"not an image"}):
        for _ in range(3):
            t.publish_compressed(bad, topic)
            t.spin(0.1)
    answers = t.cmds_after(mark)
    assert answers and all(zero(c) for c in answers)
    assert status(t)["bad_frames"] >= 3 and node.proc.poll() is None
    assert "(CompressedImage)" in node.log() and "bad frame #1, stopping" in node.log()
