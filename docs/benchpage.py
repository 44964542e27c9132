"""The benchmarks page, generated from the committed records in benchmarks/results/*.json.

Each record (colorlab.tools.machine) carries the machine it ran on; the page shows it beside the
figures, so no number stands without its CPU, core count, load and library versions.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["write_page"]

WORDS = {
    "en": {
        "title": "Benchmarks",
        "intro": "Every figure on this page is read from a result file that a benchmark wrote "
                 "(`benchmarks/results/*.json`), with the machine it ran on. Run them again with "
                 "`./kit bench` (or `colorlab bench --sim --json`) and rebuild the site.",
        "machine": "Machine", "when": "Run at", "cpu": "CPU", "cores": "cores (usable)",
        "load": "load average (1, 5, 15 min) at start / end", "versions": "versions",
        "none": "No result file yet.",
        "follower": "Follower.step beside the lecture's callback",
        "follower_intro": "Milliseconds per 640x480 frame, the same frames for both, in alternating "
                          "blocks in one process; the ratio is taken per repeat.",
        "what": "what", "value": "value",
        "rows": {"lecture_ms": "lecture's image_callback, ms per frame",
                 "step_ms": "Follower.step (defaults), ms per frame",
                 "step_half_ms": "Follower.step (process_scale 0.5), ms per frame",
                 "cvtcolor_ms": "cv2.cvtColor alone, ms per frame",
                 "step_vs_lecture": "Follower.step / lecture",
                 "half_vs_lecture": "Follower.step at half scale / lecture",
                 "render_fps_320": "renderer, new view each frame, 320x240, frames/s",
                 "render_fps_640": "renderer, new view each frame, 640x480, frames/s",
                 "render_fps_640_rest": "renderer, same view (robot at rest), 640x480, frames/s",
                 "tuner_ms": "HSV tuner, ms per slider change"},
        "ratio_plot": "Time per frame as a fraction of the lecture's callback (lower is faster)",
        "fps_plot": "Renderer, frames per second (the camera gives 30)",
        "sim": "Simulator", "sim_intro": "A 30 s scenario run to the end: simulated seconds per wall second.",
        "sim_plot": "Simulator, times real time",
        "setting": "setting", "rtf": "x real time", "wall": "wall s",
        "grading": "Grading throughput", "assignment": "exercise", "per": "s per submission",
        "other": "Other results",
        "profile": "One frame, stage by stage", "stage": "stage",
        "profile_intro": "Milliseconds per 640x480 frame in each stage, Follower.step beside the "
                         "lecture's callback.",
        "sweep": "Lesson 05's sweep of 10 gains, 6 s each", "scale": "render scale", "cpu_s": "CPU s",
        "settings": {},
    },
    "ko": {
        "title": "벤치마크",
        "intro": "이 페이지의 모든 수치는 벤치마크가 쓴 결과 파일(`benchmarks/results/*.json`)에서 "
                 "읽은 것이며, 실행한 머신의 정보가 함께 있습니다. `./kit bench`(또는 "
                 "`colorlab bench --sim --json`)로 다시 실행하고 사이트를 다시 빌드하십시오.",
        "machine": "머신", "when": "실행 시각", "cpu": "CPU", "cores": "코어 수(사용 가능)",
        "load": "부하 평균(1, 5, 15분), 시작 / 끝", "versions": "버전",
        "none": "아직 결과 파일이 없습니다.",
        "follower": "강의의 콜백과 나란히 잰 Follower.step",
        "follower_intro": "640x480 프레임 하나에 드는 밀리초입니다. 두 쪽에 같은 프레임을 쓰고, 한 "
                          "프로세스 안에서 번갈아 재며, 비율은 반복마다 구합니다.",
        "what": "항목", "value": "값",
        "rows": {"lecture_ms": "강의의 image_callback, 프레임당 ms",
                 "step_ms": "Follower.step(기본값), 프레임당 ms",
                 "step_half_ms": "Follower.step(process_scale 0.5), 프레임당 ms",
                 "cvtcolor_ms": "cv2.cvtColor만, 프레임당 ms",
                 "step_vs_lecture": "Follower.step / 강의",
                 "half_vs_lecture": "절반 크기 Follower.step / 강의",
                 "render_fps_320": "렌더러, 매 프레임 새 시점, 320x240, 초당 프레임",
                 "render_fps_640": "렌더러, 매 프레임 새 시점, 640x480, 초당 프레임",
                 "render_fps_640_rest": "렌더러, 같은 시점(멈춘 로봇), 640x480, 초당 프레임",
                 "tuner_ms": "HSV 튜너, 슬라이더 변경당 ms"},
        "ratio_plot": "강의 콜백 대비 프레임당 시간의 비율(낮을수록 빠름)",
        "fps_plot": "렌더러의 초당 프레임(카메라는 30)",
        "sim": "시뮬레이터",
        "sim_intro": "30초 시나리오를 끝까지 실행했을 때, 실제 1초에 흐르는 시뮬레이션 시간입니다.",
        "sim_plot": "시뮬레이터, 실시간의 몇 배",
        "setting": "설정", "rtf": "실시간 대비 배수", "wall": "실제 시간(초)",
        "grading": "채점 처리량", "assignment": "과제", "per": "제출물당 초",
        "other": "그 밖의 결과",
        "profile": "프레임 하나를 단계별로", "stage": "단계",
        "profile_intro": "640x480 프레임 하나의 단계마다 드는 밀리초를 Follower.step과 강의의 콜백에서 "
                         "나란히 잽니다.",
        "sweep": "05강의 게인 10개 비교(각 6초)", "scale": "렌더링 배율", "cpu_s": "CPU 시간(초)",
        "settings": {"640x480, rendered at 320x240 (default)": "640x480, 320x240으로 렌더링(기본값)",
                     "640x480, rendered at full size": "640x480, 원래 크기로 렌더링",
                     "320x240 camera": "320x240 카메라",
                     "default camera, a ball rolling away": "기본 카메라, 굴러가는 공"},
    },
}


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def _machine(rec: dict, w: dict) -> list[str]:
    m = rec["machine"]
    load = ", ".join(_fmt(x) for x in m.get("load_average", []))
    end = ", ".join(_fmt(x) for x in m.get("load_average_end", []))
    versions = ", ".join(f"{k} {v}" for k, v in m.get("versions", {}).items())
    return [f"| {w['machine']} | |", "| --- | --- |", f"| {w['when']} | {rec['when']} |",
            f"| {w['cpu']} | {m.get('cpu', '?')} |",
            f"| {w['cores']} | {m.get('cores', '?')} ({m.get('usable_cores', '?')}) |",
            f"| {w['load']} | {load}{' / ' + end if end else ''} |",
            f"| Python | {m.get('python', '?')} |", f"| {w['versions']} | {versions} |", ""]


def _bar(path: Path, labels: list[str], values: list[float], title: str, ref: float | None = None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from colorlab.classroom.plots import korean_font

    font = korean_font()
    if font:
        plt.rcParams["font.family"] = [font, "DejaVu Sans"]
    fig, ax = plt.subplots(figsize=(7, 0.5 + 0.45 * len(labels)))
    ax.barh(labels[::-1], values[::-1], color="#d95f02")
    if ref is not None:
        ax.axvline(ref, color="k", lw=1, ls="--")
    ax.set_title(title, fontsize=10)
    for i, v in enumerate(values[::-1]):
        ax.text(v, i, f" {v:.3g}", va="center", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_page(stage: Path, lang: str, results: Path | None = None) -> Path:
    """Write stage/benchmarks.md (and its figures) from the records in `results`."""
    from colorlab.tools import machine

    w = WORDS[lang]
    recs = machine.read_records(results or machine.RESULTS)
    figs = stage / "figures"
    figs.mkdir(exist_ok=True)
    lines = [f"# {w['title']}", "", w["intro"], ""]
    if not recs:
        lines += [w["none"], ""]
    bench = recs.pop("bench", None)
    if bench:
        r = bench["results"]["follower"]
        lines += [f"## {w['follower']}", "", w["follower_intro"], "", *_machine(bench, w),
                  f"| {w['what']} | {w['value']} |", "| --- | --- |"]
        lines += [f"| {label} | {_fmt(r[k])} |" for k, label in w["rows"].items() if r.get(k) is not None]
        keys = [k for k in ("step_vs_lecture", "half_vs_lecture", "cvtcolor_vs_lecture") if k in r]
        _bar(figs / f"bench_ratio_{lang}.png", [k.replace("_vs_lecture", "") for k in keys],
             [r[k] for k in keys], w["ratio_plot"], ref=1.0)
        lines += ["", f"![{w['ratio_plot']}](figures/bench_ratio_{lang}.png)", ""]
        fps = [k for k in ("render_fps_320", "render_fps_640", "render_fps_640_rest") if k in r]
        if fps:
            _bar(figs / f"bench_fps_{lang}.png", [k.replace("render_fps_", "") for k in fps],
                 [r[k] for k in fps], w["fps_plot"], ref=30.0)
            lines += [f"![{w['fps_plot']}](figures/bench_fps_{lang}.png)", ""]
        prof = bench["results"].get("profile")
        if prof:
            lines += [f"## {w['profile']}", "", w["profile_intro"], "",
                      f"| {w['stage']} | Follower.step (ms) | lecture (ms) |", "| --- | --- | --- |"]
            lines += [f"| {s} | {v['follower_ms']:.3f} | {v['lecture_ms']:.3f} |" for s, v in prof.items()]
            lines += [""]
        sim = bench["results"].get("sim")
        if sim:
            sim = [{**s, "setting": w["settings"].get(s["setting"], s["setting"])} for s in sim]
            lines += [f"## {w['sim']}", "", w["sim_intro"], "",
                      f"| {w['setting']} | {w['rtf']} | {w['wall']} |", "| --- | --- | --- |"]
            lines += [f"| {s['setting']} | {_fmt(s['real_time_factor'])} | {_fmt(s['wall_s'])} |"
                      for s in sim]
            _bar(figs / f"bench_sim_{lang}.png", [s["setting"] for s in sim],
                 [s["real_time_factor"] for s in sim], w["sim_plot"], ref=1.0)
            lines += ["", f"![{w['sim_plot']}](figures/bench_sim_{lang}.png)", ""]
        sweep = bench["results"].get("sweep")
        if sweep:
            lines += [f"## {w['sweep']}", "", f"| {w['scale']} | {w['wall']} | {w['cpu_s']} |",
                      "| --- | --- | --- |"]
            lines += [f"| {s['render_scale']} | {_fmt(s['wall_s'])} | {_fmt(s['cpu_s'])} |" for s in sweep]
            lines += [""]
    grading = recs.pop("grading_throughput", None)
    if grading:
        g = grading["results"]
        lines += [f"## {w['grading']}", "", *_machine(grading, w),
                  f"| {w['assignment']} | {w['per']} |", "| --- | --- |"]
        lines += [f"| {a['assignment']} | {_fmt(a['per_submission_s'])} |" for a in g["assignments"]]
        lines += [""]
    for name, rec in recs.items():
        lines += [f"## {name}", "", *_machine(rec, w), "```json",
                  json.dumps(rec["results"], indent=1, ensure_ascii=False), "```", ""]
    out = stage / "benchmarks.md"
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out
