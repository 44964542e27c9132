from colorlab.tools import bench


def test_bench_runs_and_half_scale_picks_the_same_targets():
    r = bench.run(bench.sample_frames()[:20], repeats=1, scene=False)
    assert set(r) >= {"lecture_ms", "step_ms", "step_half_ms", "cvtcolor_ms", "step_vs_lecture"}
    assert all(r[k] > 0 for k in ("lecture_ms", "step_ms", "step_half_ms", "cvtcolor_ms"))
    assert r["half_same_choice"] == 1.0
    text = bench.report(r)
    assert "x lecture" in text and "Follower.step" in text
