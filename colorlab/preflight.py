"""Preflight: is this computer ready to run (or watch) the follower? Says what to fix.

`ros2 run color_follower preflight` on the robot (the package installs this module with the
pipeline), `colorlab preflight` on the remote PC. The environment checks are plain functions of an
environment mapping, tested without ROS; the camera check needs rclpy (a sourced ROS 2).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from .config import CAMERA_TOPIC

__all__ = [
    "Check", "check_camera", "check_domain", "check_localhost", "check_numpy", "check_opencv",
    "add_arguments", "check_pipeline", "check_profile", "check_rmw", "main", "MIN_SEGMENT",
    "PROFILE_VARS", "report", "run",
]


def _english(text: str, lang: str | None = None) -> str:
    return text


translate: Callable[[str, str | None], str] = _english
"""How Check.line words its texts. English on the robot (the classroom's catalogue is not
installed there); colorlab.tools.preflight sets it to colorlab.classroom.lang.tr."""


@dataclass(frozen=True)
class Check:
    """One check's verdict: what was seen, and what to do about it."""

    name: str
    ok: bool
    detail: str
    fix: str = ""

    def line(self, lang: str | None = None) -> str:
        """`[ok  ] name: detail` (and `-> fix`), through `translate` (the notebook's language
        where colorlab.tools.preflight installed the classroom's catalogue)."""
        tr = translate
        mark = tr("ok" if self.ok else "FIX", lang)
        fix = f"\n       -> {tr(self.fix, lang)}" if self.fix else ""
        return f"[{mark:<4}] {tr(self.name, lang)}: {tr(self.detail, lang)}{fix}"


def check_domain(env: Mapping[str, str]) -> Check:
    """ROS_DOMAIN_ID set, and in the range that is safe on Linux."""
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
    """A middleware TurtleBot3 uses (the same on both machines)."""
    rmw = env.get("RMW_IMPLEMENTATION", "")
    if not rmw:
        return Check("RMW_IMPLEMENTATION", True, "not set: Humble's default, rmw_fastrtps_cpp",
                     "optional: export RMW_IMPLEMENTATION=rmw_fastrtps_cpp on both machines")
    if rmw not in ("rmw_fastrtps_cpp", "rmw_cyclonedds_cpp"):
        return Check("RMW_IMPLEMENTATION", False, f"{rmw}: not a middleware TurtleBot3 uses",
                     "export RMW_IMPLEMENTATION=rmw_fastrtps_cpp (the same on both machines)")
    return Check("RMW_IMPLEMENTATION", True, f"{rmw} (use the same on the robot and the remote PC)")


def check_localhost(env: Mapping[str, str]) -> Check:
    """Discovery reaches the other machine (not limited to this one)."""
    if env.get("ROS_LOCALHOST_ONLY") == "1" or env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST":
        return Check("discovery", False, "limited to this machine: the robot and the remote PC "
                     "will not see each other", "unset ROS_LOCALHOST_ONLY ROS_AUTOMATIC_DISCOVERY_RANGE")
    return Check("discovery", True, "across the network")


PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
"""Humble's Fast DDS 2.6 reads the first; Fast DDS 3 (newer ROS 2, the PyPI wheels) the second."""
MIN_SEGMENT = 2 * 640 * 480 * 3
"""The shared-memory segment must hold at least two raw 640x480 rgb8 frames."""
_PROFILE_FIX = ("in every shell on the robot, the camera's first: export FASTRTPS_DEFAULT_PROFILES_FILE="
                "$(ros2 pkg prefix color_follower)/share/color_follower/config/fastdds_robot.xml; export "
                "FASTDDS_DEFAULT_PROFILES_FILE=$FASTRTPS_DEFAULT_PROFILES_FILE (the launch file sets them "
                "for the follower and the guard only)")


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _shm_segment(path: str) -> tuple[int | None, str]:
    """The segment size of the SHM transport a default participant profile uses, and why not."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        return None, f"{path}: cannot read it as XML ({exc})"
    elems = list(root.iter())
    shm = {}
    for d in (e for e in elems if _local(e.tag) == "transport_descriptor"):
        fields = {_local(c.tag): (c.text or "").strip() for c in d}
        if fields.get("type") == "SHM":
            try:
                shm[fields.get("transport_id", "")] = int(fields.get("segment_size", "524288"))
            except ValueError:
                return None, f"{path}: segment_size {fields.get('segment_size')!r} is not a number"
    for p in (e for e in elems if _local(e.tag) == "participant"):
        if p.get("is_default_profile") != "true":
            continue
        used = [(t.text or "").strip() for t in p.iter() if _local(t.tag) == "transport_id"]
        sizes = [shm[u] for u in used if u in shm]
        if sizes:
            return max(sizes), ""
    return None, f"{path}: no default participant profile uses an SHM transport"


def check_profile(env: Mapping[str, str], rmem_max_path: str = "/proc/sys/net/core/rmem_max") -> Check:
    """Fast DDS's robot profile: a shared-memory segment big enough for raw camera frames."""
    rmw = env.get("RMW_IMPLEMENTATION", "") or "rmw_fastrtps_cpp"
    if rmw != "rmw_fastrtps_cpp":
        return Check("Fast DDS profile", True, f"{rmw}: the Fast DDS profile does not apply")
    given = {v: env.get(v, "") for v in PROFILE_VARS if env.get(v)}
    if not given:
        return Check("Fast DDS profile", False, "not set: a camera process without it loses most "
                     "640x480 frames (0.9 MB each, more than its 512 KB shared-memory segment holds)",
                     _PROFILE_FIX)
    if len(set(given.values())) > 1:
        return Check("Fast DDS profile", False, f"the variables disagree: {given}", _PROFILE_FIX)
    path = next(iter(given.values()))
    segment, why = _shm_segment(path)
    if segment is None:
        return Check("Fast DDS profile", False, why, _PROFILE_FIX)
    if segment < MIN_SEGMENT:
        return Check("Fast DDS profile", False, f"{path}: shared-memory segment {segment:,} bytes "
                     f"holds less than two 640x480 rgb8 frames ({MIN_SEGMENT:,})", _PROFILE_FIX)
    detail = f"{path}: shared-memory segment {segment / 2**20:.0f} MB"
    missing = [v for v in PROFILE_VARS if v not in given]
    fix = f"also export {missing[0]}={path} (Humble reads one name, newer Fast DDS the other)" \
        if missing else ""
    try:
        rmem = int(open(rmem_max_path).read().split()[0])
    except (OSError, ValueError, IndexError):
        rmem = None
    if rmem is not None and rmem < 4 * 2**20:
        detail += f"; the kernel caps socket buffers at {rmem:,} bytes"
        fix = (fix + "; " if fix else "") + ("sudo sysctl -w net.core.rmem_max=4194304 "
                                             "net.core.wmem_max=4194304")
    return Check("Fast DDS profile", True, detail, fix)


def check_numpy(find_spec=importlib.util.find_spec) -> Check:
    """NumPy 1.x where Humble's cv_bridge is installed (NumPy 2 breaks it)."""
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
    """OpenCV 4.5 or newer importable."""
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
                         "the follower reads sensor_msgs/msg/Image, or CompressedImage on a "
                         "topic ending in /compressed (image_topic:=/camera/image_raw/compressed)")
        got: list = []
        node.create_subscription(Image, topic, lambda m: got.append((time.monotonic(), m)),
                                 qos_profile_sensor_data)
        end = time.monotonic() + listen_s
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        if not got:
            return Check("camera topic", False, f"{topic} exists but sent nothing in {listen_s:.0f} s",
                         "is the camera driver running? ros2 topic hz " + topic)
        from .rosimg import bytes_per_pixel, image_from_msg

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


def check_pipeline() -> Check:
    """The follower's pipeline on this numpy and OpenCV: a red disc left of centre in a padded
    rgb8 640x480 frame (as the robot's camera sends it) must be tracked and turned towards."""
    import types

    import cv2
    import numpy as np

    from .follower import Follower
    from .rosimg import image_from_msg, image_to_msg_fields

    img = np.full((480, 640, 3), 90, np.uint8)
    cv2.circle(img, (480, 240), 60, (30, 30, 220), -1)       # right in the image: left once turned
    tiny = np.full((1, 1, 3), (30, 30, 220), np.uint8)
    try:
        frame = image_from_msg(types.SimpleNamespace(**image_to_msg_fields(img, "rgb8", padding=64)))
        step = Follower().step(frame)                       # the lecture's 180-degree flip
        dot = image_from_msg(types.SimpleNamespace(**image_to_msg_fields(tiny, "rgb8")))
    except Exception as exc:  # noqa: BLE001 - whatever breaks here is the finding
        return Check("pipeline", False, f"{type(exc).__name__}: {exc}",
                     "report it with the numpy and OpenCV versions above")
    if dot[0, 0].tolist() != [30, 30, 220]:
        got = dot[0, 0].tolist()
        return Check("pipeline", False, f"a 1x1 rgb8 frame decoded as {got}",
                     "report it with the numpy and OpenCV versions above")
    if str(step.reason) != "tracking" or not step.command.angular_z > 0:
        reason, w = step.reason, step.command.angular_z
        return Check("pipeline", False, f"a red disc gave {reason}, angular_z {w:+.2f} "
                     "(expected tracking, turning left)",
                     "report it with the numpy and OpenCV versions above")
    area, w = step.blob.area, step.command.angular_z
    return Check("pipeline", True, f"a red disc is tracked (area {area:.0f} px, angular_z {w:+.2f})")


def run(env: Mapping[str, str] | None = None, camera: bool = True, topic: str = CAMERA_TOPIC,
        listen_s: float = 3.0) -> list[Check]:
    """Every check, in the order the operator fixes them; the camera's last (it needs rclpy)."""
    env = os.environ if env is None else env
    checks = [check_domain(env), check_rmw(env), check_localhost(env), check_profile(env),
              check_numpy(), check_opencv(), check_pipeline()]
    if camera:
        checks.append(check_camera(topic, listen_s))
    return checks


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The preflight's options, for its own command line and `colorlab preflight`."""
    p.add_argument("--topic", default=CAMERA_TOPIC)
    p.add_argument("--listen", type=float, default=3.0, help="seconds to listen to the camera")
    p.add_argument("--no-camera", action="store_true", help="only the environment checks")


def report(args: argparse.Namespace) -> int:
    """Run the checks the options ask for, print them; 0 when all pass, else 1."""
    checks = run(camera=not args.no_camera, topic=args.topic, listen_s=args.listen)
    for c in checks:
        print(c.line())
    bad = [c for c in checks if not c.ok]
    print(f"{len(checks) - len(bad)} of {len(checks)} checks passed" + ("" if bad else ": ready"))
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    """`ros2 run color_follower preflight [--no-camera] [--topic T] [--listen S]`."""
    p = argparse.ArgumentParser(prog="preflight", description=__doc__.splitlines()[0])
    add_arguments(p)
    args = sys.argv[1:] if argv is None else argv
    if "--ros-args" in args:                    # ros2 run may pass ROS arguments: not ours
        args = args[: args.index("--ros-args")]
    return report(p.parse_args(args))
