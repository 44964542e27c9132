import pytest

from colorlab import FollowerConfig
from colorlab.preflight import check_domain, check_localhost, check_numpy, check_rmw
from colorlab.tools.cli import main
from colorlab.tools.replay import replay, summary
from colorlab.world.data import samples_dir


@pytest.mark.parametrize("value, ok", [(None, False), ("", False), ("abc", False), ("200", False),
                                       ("-1", False), ("0", True), ("30", True), ("101", True),
                                       ("102", False)])
def test_domain_id_must_be_set_and_in_0_to_101(value, ok):
    env = {} if value is None else {"ROS_DOMAIN_ID": value}
    c = check_domain(env)
    assert c.ok is ok
    if not ok:
        assert "ROS_DOMAIN_ID=" in c.fix


def test_rmw_and_discovery():
    assert check_rmw({}).ok and check_rmw({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}).ok
    assert not check_rmw({"RMW_IMPLEMENTATION": "rmw_zenoh_cpp"}).ok
    assert not check_localhost({"ROS_LOCALHOST_ONLY": "1"}).ok
    assert check_localhost({}).ok


def test_numpy_2_with_cv_bridge_is_flagged():
    import numpy

    with_bridge = check_numpy(find_spec=lambda name: object() if name == "cv_bridge" else None)
    without = check_numpy(find_spec=lambda name: None)
    assert without.ok
    assert with_bridge.ok is (int(numpy.__version__.split(".")[0]) < 2)
    if not with_bridge.ok:
        assert "pip uninstall numpy" in with_bridge.fix


def test_preflight_cli_exit_code(capsys, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "200")
    assert main(["preflight", "--no-camera"]) == 1
    assert "outside 0-101" in capsys.readouterr().out
    monkeypatch.setenv("ROS_DOMAIN_ID", "30")
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    rc = main(["preflight", "--no-camera"])
    out = capsys.readouterr().out
    assert ("ready" in out) == (rc == 0)


def test_replay_of_the_shipped_bag_turns_left_then_right():
    rows = replay(samples_dir() / "bags" / "ball_across", FollowerConfig())
    assert len(rows) == 24 and all(r.reason == "tracking" for r in rows)
    assert rows[0].angular_z > 0.3 and rows[-1].angular_z < -0.3      # ball crosses left to right
    assert rows[0].t == 0.0 and rows[-1].t == pytest.approx(23 / 8)
    assert "24 frames" in summary(rows)


def test_replay_cli_and_errors(capsys, tmp_path):
    out = tmp_path / "replay.png"
    assert main(["replay", str(samples_dir() / "bags" / "ball_across"), "--out", str(out)]) == 0
    assert out.stat().st_size > 5000 and "tracking: 24" in capsys.readouterr().out
    assert main(["replay", str(tmp_path / "nope")]) == 2
    assert "no such bag" in capsys.readouterr().err
