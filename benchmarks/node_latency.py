"""Frame-in to /cmd_vel-out latency of the real node over DDS on loopback, the image bytes it
publishes per frame with and without a debug subscriber, the rate and CPU of the node while a
viewer watches with and without Humble's message field checks, viewer_latency.py (latency at
30 Hz with a debug viewer, with and without the kit's profile), then frame_delivery.py: frames
delivered at 30 Hz with the robot's Fast DDS profile loaded by the camera's process, the
subscribers', both or neither (60 s each; --delivery-seconds or COLORLAB_DELIVERY_SECONDS to
change), and the CompressedImage decode cost. Run inside a
private network namespace:

    ./kit bench
    unshare -n sh -c 'ip link set lo up && .venv/bin/python benchmarks/node_latency.py'   # by hand
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "ros"))

from rosharness import HUMBLE_CHECKS, NodeProcess, Tester, frame_fields, isolated, next_domain, profile_env  # noqa: E402

N = 100


def latency(t: Tester, frames: list[dict]) -> list[float]:
    """One frame at a time: publish, wait for the command it caused (its turn sign says which)."""
    out = []
    for i in range(N):
        sign = 1 if i % 2 == 0 else -1
        before = len(t.cmds)
        t0 = time.monotonic()
        t.publish(frames[i % 2])
        end = t0 + 1.0
        while time.monotonic() < end:
            t.executor.spin_once(timeout_sec=0.002)
            new = [c for c in t.cmds[before:] if c.angular * sign > 0]
            if new:
                out.append(new[0].t - t0)
                break
    return out


def bytes_per_frame(t: Tester, frames: list[dict], debug: bool) -> float:
    t.subscribe_debug(debug)
    if debug:
        # the mask too: the lecture's node always publishes both images
        t.mask = t.node.create_subscription(t.Image, "/color_follower/mask", lambda m: None, 5)
    t.spin(1.5)
    t.status.clear()
    t.wait_for(lambda: t.status, 3, "status")
    start = t.status[-1]
    t.feed(frames[0], 3.0, rate_hz=15)
    t.spin(1.2)
    t.status.clear()
    t.wait_for(lambda: t.status, 3, "status")
    end = t.status[-1]
    frames_seen = end["frames"] - start["frames"]
    if debug:
        t.node.destroy_subscription(t.mask)
    t.subscribe_debug(False)
    return (end["debug_bytes"] - start["debug_bytes"]) / max(1, frames_seen)


def field_checks() -> str:
    """What one 640x480 Image.data assignment costs with and without the field checks."""
    import array

    from sensor_msgs.msg import Image

    raw = bytes(640 * 480 * 3)
    lines = ["one 640x480 bgr8 Image.data assignment (median of 5):"]
    for checks in (False, True):
        for name, make in (("bytes", lambda: raw), ("array.array", lambda: array.array("B", raw))):
            times = []
            for _ in range(5):
                msg, value = Image(check_fields=checks), make()
                t0 = time.perf_counter()
                msg.data = value
                times.append(1000 * (time.perf_counter() - t0))
            lines.append(f"  {'checked (Humble)' if checks else 'unchecked       '}  {name:11s} "
                         f"{statistics.median(times):8.2f} ms")
    return "\n".join(lines)


def watched_rate(seconds: float) -> str:
    """The node's rate and CPU at 30 Hz with a viewer, with and without Humble's checks."""
    import tempfile

    import frame_delivery

    lines = [f"the node with debug + mask viewed, 640x480 at 30 Hz for {seconds:.0f} s "
             "(robot profile in camera and node):"]
    for checks in (False, True):
        domain = next_domain()
        env = {**profile_env(True), **(HUMBLE_CHECKS if checks else {"ROS_PYTHON_CHECK_FIELDS": ""})}
        with tempfile.TemporaryDirectory() as tmp:
            node = NodeProcess(domain, {"frame_timeout": 5.0}, Path(tmp), env=env)
            t = Tester(domain)
            try:
                t.wait_for_node()
                r = frame_delivery.watched(t, node, env, seconds, Path(tmp))
            finally:
                t.close()
                node.close()
        rate = r["frames"] / seconds          # the camera sent for `seconds`
        lines.append(f"  {'ROS_PYTHON_CHECK_FIELDS=1' if checks else 'no field checks          '}  "
                     f"{r['frames']}/{r['sent']} frames ({rate:.1f}/s), node CPU "
                     f"{100 * r['cpu_s'] / r['wall_s']:.0f}% of a core, "
                     f"{r['cpu_ms_per_frame']:.1f} ms per frame")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="node latency and frame delivery over DDS")
    ap.add_argument("--delivery-seconds", type=float,
                    default=float(os.environ.get("COLORLAB_DELIVERY_SECONDS", "60")),
                    help="run length of each frame-delivery configuration (0 skips it)")
    ap.add_argument("--watched-seconds", type=float, default=10.0,
                    help="run length of each field-check configuration")
    args = ap.parse_args(argv)
    ok, why = isolated()
    if not ok:
        print(f"not run: {why}")
        return 2
    domain = next_domain()
    node = NodeProcess(domain, {"frame_timeout": 5.0})
    t = Tester(domain)
    try:
        t.wait_for_node()
        print("frame-in -> /cmd_vel-out over DDS (loopback, rgb8 with padded rows, one frame at a time):")
        for size, dist in (((640, 480), 0.8), ((320, 240), 0.5)):
            pair = [frame_fields("red", 20.0, dist, size=size), frame_fields("red", -20.0, dist, size=size)]
            lat_ms = sorted(1000 * x for x in latency(t, pair))
            if not lat_ms:
                print(f"  {size[0]}x{size[1]}: no frame answered")
                continue
            p95 = lat_ms[int(0.95 * (len(lat_ms) - 1))]
            print(f"  {size[0]}x{size[1]}: median {statistics.median(lat_ms):.1f} ms, p95 {p95:.1f} ms, "
                  f"max {lat_ms[-1]:.1f} ms; {len(lat_ms)}/{N} frames arrived (best effort)")
        frames = [frame_fields("red", 20.0, 0.8, size=(640, 480))]
        quiet = bytes_per_frame(t, frames, debug=False)
        watched = bytes_per_frame(t, frames, debug=True)
        lecture = 640 * 480 * 3 + 640 * 480
        print("image bytes published per frame:")
        print(f"  no debug subscriber   {quiet:12,.0f}")
        print(f"  debug + mask watched  {watched:12,.0f}")
        print(f"  the lecture's node    {lecture:12,.0f} (always both images, watched or not)")
    finally:
        t.close()
        node.close()
    print(field_checks())
    print(watched_rate(args.watched_seconds))
    import viewer_latency  # does a debug viewer slow the commands? (defaults and the profile)

    viewer_latency.main([])
    if args.delivery_seconds > 0:
        import frame_delivery

        return frame_delivery.main(["--seconds", str(args.delivery_seconds)])
    return 0


if __name__ == "__main__":
    sys.exit(main())
