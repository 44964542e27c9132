"""The installed pipeline on this computer's numpy and OpenCV (apt's, on the robot)."""

from colorlab.preflight import check_pipeline


def test_the_pipeline_tracks_a_red_disc():
    """Preflight's own check: a padded rgb8 frame and a 1x1 one, decoded and followed."""
    check = check_pipeline()
    assert check.ok, check.line()
