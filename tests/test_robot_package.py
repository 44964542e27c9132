"""The ament_python package: generated parameters, launch arguments, and a real colcon build."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from helpers import site_packages

from colorlab import FollowerConfig
from colorlab.config import launch_overrides

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "robot" / "color_follower"


def test_params_yaml_is_generated_from_follower_config():
    text = (PKG / "config" / "params.yaml").read_text()
    assert text.split("\n", 1)[1] == FollowerConfig().to_params_yaml()
    values = yaml.safe_load(text)["color_follower_node"]["ros__parameters"]
    assert FollowerConfig.from_mapping(values) == FollowerConfig()
    assert list(values) == [p.name for p in FollowerConfig.params()]


def test_launch_file_arguments_are_config_fields():
    tree = ast.parse((PKG / "launch" / "color_follower.launch.py").read_text())
    common = next(n.value for n in ast.walk(tree)
                  if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "COMMON")
    names = [e.value for e in common.elts]
    for lecture_name in ("target_color", "linear_speed", "angular_gain", "min_area", "stop_area",
                         "max_angular_speed", "image_center_tolerance"):
        assert lecture_name in names
    assert all(FollowerConfig.spec(n) for n in names)
    assert launch_overrides({n: "" for n in names}) == {}
    assert launch_overrides({"min_area": "1500", "angular_gain": "0.006"}) == {
        "min_area": 1500, "angular_gain": 0.006}
    with pytest.raises(ValueError, match="min_area"):
        launch_overrides({"min_area": "lots"})
    with pytest.raises(ValueError, match="pink"):
        launch_overrides({"target_color": "pink"})


def test_package_xml_and_setup():
    xml = (PKG / "package.xml").read_text()
    assert '<package format="3">' in xml and "<build_type>ament_python</build_type>" in xml
    assert "python3-numpy" in xml and "python3-opencv" in xml and "cv_bridge" not in xml
    assert (PKG / "resource" / "color_follower").is_file()
    assert (PKG / "colorlab").resolve() == (ROOT / "colorlab").resolve()


def test_colcon_build_installs_node_library_launch_and_config(workspace):
    share = workspace / "install" / "color_follower" / "share" / "color_follower"
    assert (share / "launch" / "color_follower.launch.py").is_file()
    assert (share / "config" / "params.yaml").is_file()
    assert (share / "package.xml").is_file()
    lib = workspace / "install" / "color_follower" / "lib"
    assert (lib / "color_follower" / "color_follower_node").is_file()
    sp = site_packages(workspace)
    assert (sp / "colorlab" / "follower.py").is_file() and not (sp / "colorlab").is_symlink()
    assert (sp / "color_follower" / "color_follower_node.py").is_file()


PROBE = """
import sys, colorlab, numpy, cv2
assert colorlab.__file__.startswith(sys.argv[1]), colorlab.__file__
from colorlab import Follower
from colorlab.scene import Camera, ball_scene, render
step = Follower().step(render(ball_scene("red", 0.8, 20.0), Camera(upside_down=True)).image)
assert str(step.reason) == "tracking" and step.command.angular_z > 0, step
print(numpy.__version__, cv2.__version__)
"""


def test_installed_space_alone_runs_the_follower_on_the_oldest_numpy_and_opencv(workspace, tmp_path):
    oldest = os.environ.get("COLORLAB_OLDEST_PYTHON")
    if not oldest or not Path(oldest).exists():
        pytest.skip("no oldest-versions venv here (./kit test makes .venv-oldest on Python 3.10/3.11)")
    sp = site_packages(workspace)
    env = {"PATH": os.environ["PATH"], "PYTHONPATH": str(sp), "HOME": str(tmp_path)}
    run = subprocess.run([oldest, "-c", PROBE, str(sp)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["1.23.5", "4.5.5"]


def test_installed_node_module_imports_from_the_install_space(workspace, tmp_path):
    pytest.importorskip("rclpy")
    sp = site_packages(workspace)
    env = dict(os.environ, PYTHONPATH=str(sp))
    code = ("import sys, color_follower.color_follower_node as n, colorlab; "
            "assert colorlab.__file__.startswith(sys.argv[1]); print(n.ColorFollowerNode.__name__)")
    run = subprocess.run([sys.executable, "-c", code, str(sp)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ColorFollowerNode"
