"""The simulator's claims, asserted from its metrics (the lecture's exercises 2-4)."""

import math

import pytest

from colorlab import FollowerConfig
from colorlab.control import Command
from colorlab.safety import FrameWatchdog, truncate_like_turtlebot3
from colorlab.tools.cli import main
from colorlab.world.sim import Scenario, format_rows, simulate, sweep


@pytest.fixture(scope="module")
def default_run():
    return simulate(FollowerConfig(), Scenario(target_color="red", distance_m=1.5, bearing_deg=20.0))


def test_default_run_turns_toward_the_ball_drives_and_stops_in_front(default_run):
    first = default_run.log[0]
    assert first.command.angular_z > 0            # ball on the left: counter-clockwise
    assert first.command.linear_x == pytest.approx(0.08)
    m = default_run.metrics
    assert m.stopped and not m.collided
    assert 0.15 <= m.final_distance_m <= 0.6
    assert m.time_to_center_s is not None and m.time_to_arrive_s is not None
    assert abs(default_run.log[-1].bearing_deg) < 6


def test_lower_gain_centres_later_higher_gain_oscillates_more(default_run):
    low = simulate(FollowerConfig(angular_gain=0.002), default_run.scenario).metrics
    high = simulate(FollowerConfig(angular_gain=0.008), default_run.scenario).metrics
    mid = default_run.metrics
    assert low.time_to_center_s > mid.time_to_center_s
    assert high.oscillations > mid.oscillations >= low.oscillations


def test_smaller_stop_area_stops_farther_larger_closer(default_run):
    far = simulate(FollowerConfig(stop_area=10000), default_run.scenario).metrics
    near = simulate(FollowerConfig(stop_area=30000), default_run.scenario).metrics
    assert far.final_distance_m > default_run.metrics.final_distance_m > near.final_distance_m
    assert not near.collided


def test_target_taken_away_gives_zero_on_the_next_frame():
    r = simulate(scenario=Scenario(vanish_at_s=2.0), duration_s=6)
    after = [f for f in r.log if f.t >= 2.0]
    assert after[0].reason == "no target" and after[0].command.is_stop
    assert r.metrics.stopped


def test_frames_stop_then_the_watchdog_stops_the_robot_within_frame_timeout():
    cfg = FollowerConfig(frame_timeout=0.5)
    r = simulate(cfg, Scenario(frames_stop_at_s=2.0), duration_s=6)
    last_frame = max(f.t for f in r.log if f.reason != "frame timeout")
    timeout = [f for f in r.log if f.reason == "frame timeout"]
    assert timeout and timeout[0].command.is_stop
    assert 0.5 <= timeout[0].t - last_frame <= 0.5 + 1 / 200 + 1e-9
    assert r.metrics.stopped


def test_same_seed_same_log_other_seed_differs():
    a = simulate(scenario=Scenario(distance_m=1.0), duration_s=2, seed=3)
    b = simulate(scenario=Scenario(distance_m=1.0), duration_s=2, seed=3)
    c = simulate(scenario=Scenario(distance_m=1.0), duration_s=2, seed=4)
    key = [(f.t, f.pose, f.command, f.area) for f in a.log]
    assert key == [(f.t, f.pose, f.command, f.area) for f in b.log]
    assert key != [(f.t, f.pose, f.command, f.area) for f in c.log]


def test_sweep_table():
    rows = sweep(Scenario(distance_m=0.5, bearing_deg=0.0), {"stop_area": [10000, 30000]}, duration_s=3)
    assert [r["stop_area"] for r in rows] == [10000, 30000]
    assert rows[0]["time_to_arrive_s"] is not None and rows[1]["time_to_arrive_s"] is None
    assert "stop_area" in format_rows(rows)


def test_a_sweep_in_threads_gives_the_rows_of_one_run_at_a_time():
    """Runs at once share the renderer's caches (looked up by key) and its helper thread:
    every row, in the grid's order, must be what the run alone gives."""
    grid = {"angular_gain": [0.002, 0.004, 0.008, 0.012], "linear_speed": [0.05, 0.1]}
    kw = dict(duration_s=3.0, stop_when_settled=False, render_scale=0.25)
    one = sweep(Scenario(distance_m=1.2, bearing_deg=15.0), grid, jobs=1, **kw)
    assert sweep(Scenario(distance_m=1.2, bearing_deg=15.0), grid, jobs=3, **kw) == one
    assert len({r["final_distance_m"] for r in one}) > 4      # the runs do differ from each other
    with pytest.raises(ValueError, match="jobs=0"):
        sweep(Scenario(), grid, jobs=0)


def test_watchdog_and_truncation():
    w = FrameWatchdog(0.5, start=0.0)
    assert not w.expired(0.5) and w.expired(0.51)
    with pytest.raises(ValueError, match="frame timeout"):
        FrameWatchdog(0)
    assert truncate_like_turtlebot3(Command(0.08, -0.164)) == Command(0.08, -0.16)
    assert truncate_like_turtlebot3(Command(0.219, 0.009)) == Command(0.21, 0.0)


def test_bad_simulation_parameters():
    with pytest.raises(ValueError, match="distance_m"):
        Scenario(distance_m=9)
    with pytest.raises(ValueError, match="latency_s"):
        simulate(latency_s=-1, duration_s=1)


def test_sim_cli_prints_metrics_and_writes_plot(capsys, tmp_path):
    out = tmp_path / "run.png"
    assert main(["sim", "--distance", "0.6", "--bearing", "-10", "--duration", "6", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "final_distance_m" in text and "collided: False" in text
    assert out.stat().st_size > 10_000
    assert not math.isnan(float(text.split("final_distance_m:")[1].split()[0]))


def test_animation_plays_inline_and_saves_a_gif(tmp_path):
    from colorlab.classroom import plots

    r = simulate(scenario=Scenario(distance_m=0.8, bearing_deg=10), duration_s=1.0, keep_frames=6)
    html = plots.animation_html(r)
    assert "<script" in html and html.count("data:image/png;base64") >= 5
    plots.animate(r).save(tmp_path / "run.gif", writer="pillow", fps=5)
    assert (tmp_path / "run.gif").read_bytes()[:6] == b"GIF89a"
    with pytest.raises(ValueError, match="keep_frames"):
        plots.animate(simulate(duration_s=0.5))
