"""`colorlab preflight`: is this machine ready to run (or watch) the follower? Says what to fix.

Runs on the robot or the remote PC. The environment checks are plain functions of an environment
mapping, so they are tested without ROS; the topic check needs rclpy (a sourced ROS 2).
"""

from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass

from ..config import CAMERA_TOPIC

__all__ = [
    "Check", "check_camera", "check_domain", "check_localhost", "check_numpy", "check_opencv",
    "check_rmw", "run",
]


@dataclass(frozen=True)
class Check:
    name: str
    ok: bool
    detail: str
    fix: str = ""

    def line(self) -> str:
        mark = "ok  " if self.ok else "FIX "
        return f"[{mark}] {self.name}: {self.detail}" + (f"\n       -> {self.fix}" if self.fix else "")


def check_domain(env: Mapping[str, str]) -> Check:
    raw = env.get("ROS_DOMAIN_ID")
    if raw is None or raw == "":
        return Check("ROS_DOMAIN_ID", False, "not set (everyone on domain 0 sees everyone's robot)",
                     "export ROS_DOMAIN_ID=30 (any 0-101, the same on the robot and the remote PC, "
                     "a different one per robot in a classroom)")
    try:
        value = int(raw)
    except ValueError:
        return Check("ROS_DOMAIN_ID", False, f"{raw!r} is not a number", "export ROS_DOMAIN_ID=30")
    if not 0 <= value <= 101:
        return Check("ROS_DOMAIN_ID", False, f"{value} is outside 0-101, the range that is safe on Linux",
                     "export ROS_DOMAIN_ID=30 (or any 0-101; 30 is TurtleBot3's guide)")
    return Check("ROS_DOMAIN_ID", True, f"{value}")


def check_rmw(env: Mapping[str, str]) -> Check:
    rmw = env.get("RMW_IMPLEMENTATION", "")
    if not rmw:
        return Check("RMW_IMPLEMENTATION", True, "not set: Humble's default, rmw_fastrtps_cpp",
                     "optional: export RMW_IMPLEMENTATION=rmw_fastrtps_cpp on both machines")
    if rmw not in ("rmw_fastrtps_cpp", "rmw_cyclonedds_cpp"):
        return Check("RMW_IMPLEMENTATION", False, f"{rmw}: not a middleware TurtleBot3 uses",
                     "export RMW_IMPLEMENTATION=rmw_fastrtps_cpp (the same on both machines)")
    return Check("RMW_IMPLEMENTATION", True, f"{rmw} (use the same on the robot and the remote PC)")


def check_localhost(env: Mapping[str, str]) -> Check:
    if env.get("ROS_LOCALHOST_ONLY") == "1" or env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST":
        return Check("discovery", False, "limited to this machine: the robot and the remote PC "
                     "will not see each other", "unset ROS_LOCALHOST_ONLY ROS_AUTOMATIC_DISCOVERY_RANGE")
    return Check("discovery", True, "across the network")


def check_numpy(find_spec=importlib.util.find_spec) -> Check:
    import numpy

    has_bridge = find_spec("cv_bridge") is not None
    major = int(numpy.__version__.split(".")[0])
    if has_bridge and major >= 2:
        return Check("numpy", False, f"{numpy.__version__} with cv_bridge installed: Humble's "
                     "cv_bridge is built against NumPy 1.x and breaks",
                     "pip uninstall numpy (keep apt's python3-numpy); colorlab needs no pip packages")
    where = " (cv_bridge present)" if has_bridge else ""
    return Check("numpy", True, f"{numpy.__version__}{where}")


def check_opencv() -> Check:
    try:
        import cv2
    except ImportError:
        return Check("OpenCV", False, "not importable", "sudo apt install python3-opencv")
    major, minor = (int(x) for x in cv2.__version__.split(".")[:2])
    if (major, minor) < (4, 5):
        return Check("OpenCV", False, f"{cv2.__version__} is older than 4.5",
                     "sudo apt install python3-opencv")
    return Check("OpenCV", True, cv2.__version__)


def check_camera(topic: str = CAMERA_TOPIC, listen_s: float = 3.0,
                 discover_s: float = 5.0) -> Check:
    """Subscribe for a few seconds: the topic's type, encoding, size and rate."""
    try:
        import rclpy
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Image
    except ImportError as exc:
        return Check("camera topic", False, f"cannot look: rclpy is not importable ({exc})",
                     "source /opt/ros/humble/setup.bash (and your workspace) first")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("colorlab_preflight", context=context)
    try:
        from rclpy.executors import SingleThreadedExecutor

        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        end = time.monotonic() + discover_s
        types: list[str] = []
        while time.monotonic() < end:
            types = dict(node.get_topic_names_and_types()).get(topic, [])
            if types:
                break
            ex.spin_once(timeout_sec=0.1)
        if not types:
            return Check("camera topic", False, f"{topic} not found within {discover_s:.0f} s",
                         "on the robot: ros2 launch turtlebot3_bringup camera.launch.py format:=BGR888; "
                         "check ROS_DOMAIN_ID matches")
        if "sensor_msgs/msg/Image" not in types:
            return Check("camera topic", False, f"{topic} has type {', '.join(types)}",
                         "the follower needs sensor_msgs/msg/Image (not CompressedImage)")
        got: list = []
        node.create_subscription(Image, topic, lambda m: got.append((time.monotonic(), m)),
                                 qos_profile_sensor_data)
        end = time.monotonic() + listen_s
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        if not got:
            return Check("camera topic", False, f"{topic} exists but sent nothing in {listen_s:.0f} s",
                         "is the camera driver running? ros2 topic hz " + topic)
        from ..rosimg import bytes_per_pixel, image_from_msg

        m = got[-1][1]
        rate = (len(got) - 1) / (got[-1][0] - got[0][0]) if len(got) > 1 else 0.0
        detail = f"{m.encoding} {m.width}x{m.height}, step {m.step}, {rate:.1f} frames/s"
        try:
            if m.step > m.width * bytes_per_pixel(m.encoding):
                detail += " (rows padded: honoured)"
            image_from_msg(m)
        except ValueError as exc:
            return Check("camera topic", False, f"{detail}: {exc}",
                         "use camera.launch.py format:=BGR888 (it publishes rgb8)")
        return Check("camera topic", True, detail)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def run(env: Mapping[str, str] | None = None, camera: bool = True, topic: str = CAMERA_TOPIC,
        listen_s: float = 3.0) -> list[Check]:
    env = os.environ if env is None else env
    checks = [check_domain(env), check_rmw(env), check_localhost(env), check_numpy(), check_opencv()]
    if camera:
        checks.append(check_camera(topic, listen_s))
    return checks
