from colorlab.tools import bench


def test_bench_runs_and_half_scale_picks_the_same_targets():
    r = bench.run(bench.sample_frames()[:20], repeats=1, scene=False)
    assert set(r) >= {"lecture_ms", "step_ms", "step_half_ms", "cvtcolor_ms", "step_vs_lecture"}
    assert all(r[k] > 0 for k in ("lecture_ms", "step_ms", "step_half_ms", "cvtcolor_ms"))
    assert r["half_same_choice"] == 1.0
    text = bench.report(r)
    assert "x lecture" in text and "Follower.step" in text


def test_profile_times_every_stage_of_both_and_the_cli_prints_it(capsys):
    frames = bench.sample_frames()[:6]
    p = bench.profile(frames, repeats=1)
    assert list(p) == list(bench.STAGES)
    assert all(a >= 0 and b >= 0 for a, b in p.values())
    for stage in ("convert", "threshold", "clean"):             # the work both do
        assert p[stage][0] > 0 and p[stage][1] > 0
    assert p["flip"][0] == 0 and p["flip"][1] > 0                # the follower flips no frame
    text = bench.profile_report(p)
    assert "x lecture" in text and all(s in text for s in bench.STAGES)


def test_a_result_record_names_the_machine_and_reads_back(tmp_path):
    import json
    import os

    import numpy as np
    import pytest

    from colorlab.tools import machine
    from colorlab.tools.cli import build_parser

    out = machine.write_record("bench", {"follower": {"step_ms": 0.5}}, tmp_path / "bench.json")
    rec = machine.read_records(tmp_path)["bench"]
    assert rec["results"] == {"follower": {"step_ms": 0.5}} and rec["when"].endswith("+00:00")
    m = rec["machine"]
    assert m["cpu"] and m["cores"] == os.cpu_count() and 1 <= m["usable_cores"] <= m["cores"]
    assert len(m["load_average"]) == 3 and len(m["load_average_end"]) == 3
    assert m["versions"]["numpy"] == np.__version__ and m["python"].count(".") == 2
    (tmp_path / "other.json").write_text(json.dumps({"results": {}}))
    with pytest.raises(ValueError, match="not a benchmark record"):
        machine.read_records(tmp_path)
    assert json.loads(out.read_text())["benchmark"] == "bench"
    assert build_parser().parse_args(["bench", "--json"]).json == ""          # the default path
    assert build_parser().parse_args(["bench"]).json is None
