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
