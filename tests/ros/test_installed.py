"""The node as colcon installs it, started from the install space alone (not the repository)."""

import os
import subprocess
import sys

from helpers import site_packages
from rosharness import Tester, frame_fields, next_domain, ros_env


def test_installed_node_follows(workspace, tmp_path):
    domain = next_domain()
    env = ros_env(domain)
    env["PYTHONPATH"] = str(site_packages(workspace))          # nothing from the checkout
    script = workspace / "install" / "color_follower" / "lib" / "color_follower" / "color_follower_node"
    log = open(tmp_path / "node.log", "w")
    proc = subprocess.Popen([sys.executable, str(script)], env=env, cwd=tmp_path,
                            stdout=log, stderr=subprocess.STDOUT)
    t = Tester(domain)
    try:
        t.wait_for_node()
        last = t.feed(frame_fields("red", 20.0), 1.0)
        t.spin(0.2)
        answered = [c for c in t.cmds if c.t > last - 0.5]
        assert answered and answered[-1].angular > 0.1
    finally:
        t.close()
        proc.send_signal(2)
        proc.wait(timeout=10)
        log.close()
    assert "following red" in (tmp_path / "node.log").read_text()
    assert os.path.getsize(tmp_path / "node.log") > 0


def test_installed_guard_and_profile_stop_the_robot_after_a_sigkill(workspace, tmp_path):
    import signal
    import time

    domain = next_domain()
    env = ros_env(domain)
    env["PYTHONPATH"] = str(site_packages(workspace))
    prefix = workspace / "install" / "color_follower"
    profile = prefix / "share" / "color_follower" / "config" / "fastdds_robot.xml"
    assert profile.is_file()
    env.update(FASTRTPS_DEFAULT_PROFILES_FILE=str(profile), FASTDDS_DEFAULT_PROFILES_FILE=str(profile))
    lib = prefix / "lib" / "color_follower"
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("guard", "node")]
    guard = subprocess.Popen([sys.executable, str(lib / "cmd_vel_guard")], env=env, cwd=tmp_path,
                             stdout=logs[0], stderr=subprocess.STDOUT)
    node = subprocess.Popen([sys.executable, str(lib / "color_follower_node"), "--ros-args", "-p",
                             "cmd_vel_topic:=/color_follower/cmd_vel"], env=env, cwd=tmp_path,
                            stdout=logs[1], stderr=subprocess.STDOUT)
    t = Tester(domain)
    try:
        t.wait_for(lambda: t.status and t.node.count_publishers("/cmd_vel") > 0, 20, "both nodes")
        t.feed(frame_fields("red", 20.0), 1.0)
        assert t.cmds and t.cmds[-1].angular > 0.1
        killed = time.monotonic()
        node.send_signal(signal.SIGKILL)
        t.spin(1.0)
        stops = [c for c in t.cmds if c.t > killed and c.linear == 0.0 and c.angular == 0.0]
        assert stops and t.cmds[-1].angular == 0.0
    finally:
        t.close()
        node.kill()
        node.wait(timeout=10)
        guard.send_signal(2)
        guard.wait(timeout=10)
        for f in logs:
            f.close()
    assert "relaying /color_follower/cmd_vel to /cmd_vel" in (tmp_path / "guard.log").read_text()
