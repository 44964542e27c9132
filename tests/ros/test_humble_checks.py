"""The node under Humble's message field checks, with someone watching its debug view.

Humble's generated message classes check every element of a sequence field in Python unless it
is given an array.array; PyPI's wheels do the same with ROS_PYTHON_CHECK_FIELDS=1, which every
process of the ROS tests sets (rosharness.HUMBLE_CHECKS). A node assigning `bytes` to Image.data
spends about 0.1 s per 640x480 image there and falls to a quarter of the camera's 30 Hz.
"""

import sys
from pathlib import Path

from rosharness import HUMBLE_CHECKS, profile_env

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


def test_the_test_process_checks_fields_as_humble_does():
    from sensor_msgs.msg import _image

    assert _image.ros_python_check_fields == "1"


def test_node_answers_the_camera_rate_while_a_viewer_watches(ros, tmp_path):
    """640x480 at 30 Hz from a camera process with the robot's profile, debug and mask viewed:
    the node must take at least 80% of the frames and publish both images for 80% of them (with
    `bytes` it took 20-25% of the frames)."""
    import frame_delivery

    start, t = ros
    env = {**profile_env(True), **HUMBLE_CHECKS}
    node = start(_env=env, frame_timeout=5.0)
    t.wait_for_node()
    r = frame_delivery.watched(t, node, env, 6.0, tmp_path)
    print(r)
    assert r["sent"] >= 0.9 * 6.0 * 30
    assert r["frames"] >= 0.8 * r["sent"], r
    # debug images go out from their own thread, newest first: the viewer too gets 80% of both
    assert r["debug_images"] >= 0.8 * 2 * r["sent"], r
    assert r["bad_frames"] == r["errors"] == 0
