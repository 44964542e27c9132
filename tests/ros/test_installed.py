"""The node as colcon installs it, started from the install space alone (not the repository)."""

import os
import subprocess
import sys

from helpers import site_packages
from rosharness import Tester, camera, frame_fields, next_domain, ros_env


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


def test_installed_preflight_runs_on_the_robot_with_its_camera(workspace, tmp_path):
    """`ros2 run color_follower preflight` from the install space alone (no colorlab.tools there):
    every check runs, the camera's is answered from a live rgb8 topic with padded rows."""

    domain = next_domain()
    env = ros_env(domain)
    sp = site_packages(workspace)
    env["PYTHONPATH"] = str(sp)
    prefix = workspace / "install" / "color_follower"
    env.update(FASTRTPS_DEFAULT_PROFILES_FILE=str(prefix / "share" / "color_follower" / "config"
                                                  / "fastdds_robot.xml"))
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = env["FASTRTPS_DEFAULT_PROFILES_FILE"]
    assert not (sp / "colorlab" / "tools").exists()
    with camera(domain, frame_fields("red", 10.0)):
        run = subprocess.run([sys.executable, str(prefix / "lib" / "color_follower" / "preflight"),
                              "--listen", "2", "--ros-args", "-r", "__node:=preflight"],
                             env=env, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    out = run.stdout
    assert "[ok  ] pipeline: a red disc is tracked" in out, out + run.stderr
    assert "[ok  ] camera topic: rgb8 320x240" in out and "rows padded" in out, out
    assert "[ok  ] Fast DDS profile:" in out and "[ok  ] ROS_DOMAIN_ID:" in out, out
    # the tests keep discovery on this host: the one check a robot would pass and this cannot
    assert "[FIX ] discovery: limited to this machine" in out, out
    assert "7 of 8 checks passed" in out and run.returncode == 1, out
