"""preflight against a live camera topic (the test publishes rgb8 frames with padded rows)."""


from rosharness import camera, frame_fields, next_domain

from colorlab.preflight import check_camera


def test_camera_topic_is_found_with_its_encoding_and_rate(monkeypatch):
    domain = next_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    with camera(domain, frame_fields("red", 10.0)):
        c = check_camera(listen_s=2.0, discover_s=10.0)
    assert c.ok, c.line()
    assert "rgb8 320x240" in c.detail and "rows padded" in c.detail
    rate = float(c.detail.split(",")[-1].split()[0])
    assert 5 < rate < 15


def test_missing_camera_topic_says_what_to_run(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(next_domain()))
    c = check_camera(listen_s=0.5, discover_s=1.0)
    assert not c.ok and "camera.launch.py format:=BGR888" in c.fix
