"""Camera frames delivered over DDS on one host, with and without the robot's Fast DDS profile,
and what a CompressedImage costs to decode against the raw path.

A camera process publishes 640x480 rgb8 frames (padded rows, 0.9 MB) at 30 Hz, reliable as
image_transport does; a plain best-effort subscriber process and the follower node count what
reaches them. The profile is loaded by the camera's process, the subscribers', both or neither:
Fast DDS reads it once per process, and each configuration runs in fresh processes. Run inside
a private network namespace:

    ./kit bench                                   # 60 s per configuration
    .venv/bin/python benchmarks/frame_delivery.py --seconds 10
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "ros"))

from rosharness import NodeProcess, isolated, next_domain, profile_env, ros_env  # noqa: E402

SIZE = (640, 480)
RATE_HZ = 30.0


def camera(seconds: float, rate: float, subscribers: int = 2) -> dict:
    """Publish frames at `rate` for `seconds` once `subscribers` match; report what was sent."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosharness import frame_fields
    from sensor_msgs.msg import Image

    fields = frame_fields("red", 20.0, 0.8, size=SIZE, padding=128)
    rclpy.init()
    node = rclpy.create_node("bench_camera")
    pub = node.create_publisher(Image, "/camera/image_raw",
                                QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    end = time.monotonic() + 20
    while pub.get_subscription_count() < subscribers and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(1.0)                       # let the subscribers finish matching
    msg = Image()
    for k, v in fields.items():
        setattr(msg, k, v)
    sent, t0 = 0, time.monotonic()
    while time.monotonic() - t0 < seconds:
        pub.publish(msg)
        sent += 1
        next_t = t0 + sent / rate
        time.sleep(max(0.0, next_t - time.monotonic()))
    subscribers = pub.get_subscription_count()
    time.sleep(0.5)
    node.destroy_node()
    rclpy.shutdown()
    return {"sent": sent, "bytes": len(fields["data"]), "subscribers": subscribers}


def counter(seconds: float) -> dict:
    """A best-effort subscriber (sensor-data QoS, as the follower) counting frames until the
    camera has been silent for 2 s (or `seconds` have passed)."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Image

    rclpy.init()
    node = rclpy.create_node("bench_counter")
    got = []
    node.create_subscription(Image, "/camera/image_raw", lambda m: got.append(time.monotonic()),
                             qos_profile_sensor_data)
    end = time.monotonic() + seconds
    while time.monotonic() < end and not (got and time.monotonic() - got[-1] > 2.0):
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()
    return {"received": len(got)}


def role(name: str, domain: int, env: dict, seconds: float, log: Path,
         subscribers: int = 2) -> subprocess.Popen:
    """Start this file as the camera or the counter in a process of its own (JSON on stdout)."""
    return subprocess.Popen(
        [sys.executable, __file__, "--role", name, "--seconds", str(seconds),
         "--subscribers", str(subscribers)],
        env={**ros_env(domain), **env}, stdout=subprocess.PIPE, stderr=open(log, "w"),
        text=True)


def run(seconds: float = 60.0, camera: bool = False, node: bool = False,
        log_dir: Path | None = None) -> dict:
    """One configuration: camera, counter and follower in fresh processes; the counts. `camera`
    and `node`: whether the camera's process, and the subscribers' (counter and follower), load
    the robot's Fast DDS profile."""
    log_dir = log_dir or Path("/tmp")
    domain = next_domain()
    cam_env, sub_env = profile_env(camera), profile_env(node)
    follower = NodeProcess(domain, {"frame_timeout": 5.0}, log_dir, env=sub_env)
    time.sleep(3.0)                        # the follower's start-up check (2 s) before frames
    tag = f"camera{int(camera)}_node{int(node)}"
    cnt = role("counter", domain, sub_env, seconds + 25, log_dir / f"counter_{tag}.log")
    cam = role("camera", domain, cam_env, seconds, log_dir / f"camera_{tag}.log")
    try:
        sent = json.loads(cam.communicate(timeout=seconds + 60)[0].strip().splitlines()[-1])
        out = cnt.communicate(timeout=40)[0].strip().splitlines()
        received = json.loads(out[-1]) if out else {"received": None}
    finally:
        for p in (cam, cnt):
            if p.poll() is None:
                p.kill()
                p.wait()
    status = _last_status(domain)
    follower.close()
    logs = "".join((log_dir / f"{r}_{tag}.log").read_text() for r in ("camera", "counter"))
    return {"camera": camera, "node": node, "seconds": seconds, **sent, **received,
            "node_frames": status.get("frames") if status else None,
            "xml_errors": [line for line in (logs + follower.log()).splitlines()
                           if "XML" in line and "rror" in line]}


def watched(t, node, env: dict, seconds: float, log_dir: Path) -> dict:
    """The follower `node` while tester `t` views its debug and mask images: a camera process
    (with `env`) sends 640x480 frames at 30 Hz for `seconds`; what the node took, and its CPU."""
    from rosharness import cpu_seconds

    t.subscribe_debug(True, mask=True)
    t.wait_for(lambda: t.node.count_subscribers("/color_follower/mask") > 0, 5, "the viewer")
    t.spin(1.0)                                     # the node sees the viewer
    before = t.next_status()
    cam = role("camera", t.domain, env, seconds, log_dir / "camera_watched.log", subscribers=1)
    cpu0, t0 = cpu_seconds(node.proc.pid), time.monotonic()
    try:
        end = time.monotonic() + seconds + 30
        while cam.poll() is None and time.monotonic() < end:
            t.spin(0.1)                             # the viewer takes its images meanwhile
        sent = json.loads(cam.communicate(timeout=10)[0].strip().splitlines()[-1])["sent"]
    finally:
        if cam.poll() is None:
            cam.kill()
            cam.wait()
    cpu, wall = cpu_seconds(node.proc.pid) - cpu0, time.monotonic() - t0
    t.spin(0.5)
    after = t.next_status()
    t.subscribe_debug(False)
    frames = after["frames"] - before["frames"]
    return {"sent": sent, "frames": frames, "seconds": seconds,
            "debug_images": after["debug_images"] - before["debug_images"],
            "bad_frames": after["bad_frames"], "errors": after["errors"],
            "cpu_s": cpu, "wall_s": wall, "cpu_ms_per_frame": 1000 * cpu / max(1, frames)}


def _last_status(domain: int) -> dict | None:
    """The follower's status counters (JSON on /color_follower/status)."""
    from rosharness import Tester

    t = Tester(domain)
    try:
        return t.wait_for(lambda: t.status and t.status[-1], 10, "the follower's status")
    except AssertionError:
        return None
    finally:
        t.close()


def decode_cost(repeats: int = 200) -> dict:
    """Milliseconds to turn one 640x480 frame into BGR: raw rgb8 (padded) vs JPEG q80 vs PNG."""
    import types

    from colorlab import image_from_msg, image_to_msg_fields
    from colorlab.rosimg import compressed_fields, image_from_compressed
    from colorlab.world.scene import Camera, ball_scene, render

    img = render(ball_scene("red", 0.8, 20.0), Camera(*SIZE, upside_down=True)).image
    raw = types.SimpleNamespace(**image_to_msg_fields(img, "rgb8", padding=128))
    out = {"raw_bytes": len(raw.data)}
    cases = {"raw": (image_from_msg, raw)}
    for fmt, q in (("jpeg", 80), ("png", 0)):
        msg = types.SimpleNamespace(**compressed_fields(img, fmt, q or 90))
        cases[fmt] = (image_from_compressed, msg)
        out[f"{fmt}_bytes"] = len(msg.data)
    for name, (fn, msg) in cases.items():
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn(msg)
            times.append(1000 * (time.perf_counter() - t0))
        out[f"{name}_ms"] = statistics.median(times)
    return out


def _pct(n: int | None, sent: int) -> str:
    return f"{n:5d}/{sent} ({100 * n / sent:5.1f}%)" if n is not None and sent else "n/a"


def report(results: list[dict], cost: dict | None = None) -> str:
    lines = [f"camera frames delivered on one host ({SIZE[0]}x{SIZE[1]} rgb8, "
             f"{results[0].get('bytes', 0) / 1e6:.2f} MB, {RATE_HZ:.0f} Hz, "
             f"{results[0]['seconds']:.0f} s per configuration):"]
    lines.append("  profile (fastdds_robot.xml) loaded in:")
    for r in results:
        name = {(True, True): "camera and subscribers", (True, False): "the camera only",
                (False, True): "the subscribers only", (False, False): "no process"}[
                    (r["camera"], r["node"])]
        sent = r.get("sent") or 0

        lines.append(f"    {name:23s} best-effort subscriber {_pct(r.get('received'), sent)}, "
                     f"follower node {_pct(r.get('node_frames'), sent)}")
        if r.get("xml_errors"):
            lines.append(f"    XML errors: {r['xml_errors'][:3]}")
    if cost:
        lines.append("decoding one 640x480 frame to BGR (median):")
        lines.append(f"  raw rgb8     {cost['raw_ms']:6.2f} ms  {cost['raw_bytes']:9,d} bytes")
        for fmt in ("jpeg", "png"):
            lines.append(f"  {fmt:4s} (cv2)  {cost[f'{fmt}_ms']:6.2f} ms  {cost[f'{fmt}_bytes']:9,d} "
                         f"bytes ({cost['raw_bytes'] / cost[f'{fmt}_bytes']:.1f}x fewer), "
                         f"{cost[f'{fmt}_ms'] / cost['raw_ms']:.1f}x the raw decode time")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float,
                    default=float(os.environ.get("COLORLAB_DELIVERY_SECONDS", "60")))
    ap.add_argument("--role", choices=("camera", "counter"))
    ap.add_argument("--subscribers", type=int, default=2, help="(camera) subscribers to wait for")
    args = ap.parse_args(argv)
    if args.role == "camera":
        print(json.dumps(camera(args.seconds, RATE_HZ, args.subscribers)), flush=True)
        return 0
    if args.role == "counter":
        print(json.dumps(counter(args.seconds)), flush=True)
        return 0
    ok, why = isolated()
    if not ok:
        print(f"not run: {why}")
        return 2
    results = [run(args.seconds, camera=c, node=n) for c in (False, True) for n in (False, True)]
    print(report(results, decode_cost()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
