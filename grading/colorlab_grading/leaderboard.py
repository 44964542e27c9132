"""The class challenge's results: leaderboard.html (table, plots, each student's best and worst run
as an animation) and two CSVs (leaderboard.csv one row a student, episodes.csv one row an episode),
in the class's language (English or Korean). The lecture's node is the baseline row.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import re
from collections.abc import Sequence
from pathlib import Path

from .challenge import BASELINE, StudentRun

__all__ = ["TEXT", "write"]

METRICS = ("reached", "time_to_stop_s", "path_m", "oscillation_per_s", "collided", "bad_commands",
           "final_distance_m", "final_bearing_deg", "timed_out", "duration_s")

# Every word the leaderboard says, in each language (Korean: 합니다체 where a sentence).
TEXT: dict[str, dict[str, str]] = {
    "en": {
        "title": "Follower challenge: leaderboard", "rank": "rank", "student": "student",
        "score": "score (0-100)", "reached": "reached", "time": "mean time to stop (s)",
        "path": "mean path (m)", "osc": "oscillation (/s)", "collisions": "collisions",
        "bad": "bad commands", "runs": "best and worst run", "best": "best", "worst": "worst",
        "baseline": "the lecture's node (baseline)", "error": "not run",
        "scenarios": "scenarios", "per_scenario": "Reached, per scenario (green) or not (grey)",
        "intro": "Each submission drove the simulated Burger through {n} scenarios it had not "
                 "seen, in the grading sandbox. Score: 0 unless the robot stopped 0.15-0.6 m from "
                 "the ball facing it (or, with no ball, stayed put); then 60, plus up to 20 for "
                 "stopping early and up to 20 for a steady heading, minus 2 for each bad command.",
        "scores": "Mean score per student",
    },
    "ko": {
        "title": "추종 로봇 챌린지: 순위표", "rank": "순위", "student": "학생",
        "score": "점수 (0-100)", "reached": "도달", "time": "평균 정지 시간 (s)",
        "path": "평균 이동 거리 (m)", "osc": "진동 (회/s)", "collisions": "충돌",
        "bad": "잘못된 명령", "runs": "가장 잘한 주행과 가장 못한 주행", "best": "최고",
        "worst": "최저", "baseline": "강의의 노드 (기준)", "error": "실행하지 못함",
        "scenarios": "시나리오", "per_scenario": "시나리오별 도달 여부 (초록: 도달, 회색: 실패)",
        "intro": "제출된 코드마다 처음 보는 시나리오 {n}개에서 시뮬레이션 Burger를 채점 샌드박스 "
                 "안에서 주행시켰습니다. 로봇이 공을 마주 보고 0.15-0.6 m 앞에서 멈추지 못하면(공이 "
                 "없는 시나리오에서는 제자리에 있지 못하면) 0점입니다. 성공하면 60점에 빨리 멈출수록 "
                 "최대 20점, 방향이 흔들리지 않을수록 최대 20점을 더하고, 잘못된 명령 하나마다 2점을 "
                 "뺍니다.",
        "scores": "학생별 평균 점수",
    },
}


def _mean(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return round(sum(v) / len(v), 2) if v else None


def _summary(run: StudentRun) -> dict:
    eps = run.episodes
    return {
        "student": run.student, "score": run.score, "reached": run.reached, "episodes": len(eps),
        "mean_time_to_stop_s": _mean([e.metrics["time_to_stop_s"] for e in eps if e.metrics["reached"]]),
        "mean_path_m": _mean([e.metrics["path_m"] for e in eps]),
        "mean_oscillation_per_s": _mean([e.metrics["oscillation_per_s"] for e in eps]),
        "collisions": sum(e.metrics["collided"] for e in eps),
        "bad_commands": sum(e.metrics["bad_commands"] for e in eps),
        "error": run.error or "",
    }


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "_"


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode()


def _plots(runs: Sequence[StudentRun], t: dict[str, str], lang: str) -> list[str]:
    from colorlab.classroom import plots

    plt = plots._plt()
    if lang == "ko":
        font = plots.korean_font()
        if font:
            plt.rcParams["font.family"] = font
    ran = [r for r in runs if r.episodes]
    out = []
    fig, ax = plt.subplots(figsize=(7, 0.3 * len(ran) + 1.2))
    names = [t["baseline"] if r.student == BASELINE else r.student for r in ran][::-1]
    ax.barh(names, [r.score for r in ran][::-1],
            color=["0.6" if r.student == BASELINE else "tab:blue" for r in ran][::-1])
    ax.set_xlim(0, 100)
    ax.set_title(t["scores"])
    out.append(_png(fig))
    plt.close(fig)
    if ran:
        scen = [e.challenge.name for e in ran[0].episodes]
        grid = [[1.0 if e.metrics["reached"] else 0.0 for e in r.episodes] for r in ran]
        fig, ax = plt.subplots(figsize=(0.35 * len(scen) + 2.5, 0.3 * len(ran) + 2.5))
        ax.imshow(grid, cmap="Greens", vmin=-0.3, vmax=1.0, aspect="auto")
        ax.set_xticks(range(len(scen)), scen, rotation=70, ha="right", fontsize=7)
        ax.set_yticks(range(len(ran)), [t["baseline"] if r.student == BASELINE else r.student
                                        for r in ran], fontsize=8)
        ax.set_title(t["per_scenario"])
        out.append(_png(fig))
        plt.close(fig)
    return out


def write(runs: Sequence[StudentRun], out: str | Path, lang: str = "en", animations: bool = True) -> Path:
    """Write leaderboard.html, leaderboard.csv, episodes.csv (and animations/) into `out`;
    returns the HTML page's path. `runs` best first, as run_class returns them."""
    t = TEXT["ko" if lang == "ko" else "en"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [_summary(r) for r in runs]
    with open(out / "leaderboard.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["rank", *rows[0]] if rows else ["rank"])
        w.writeheader()
        for i, row in enumerate(rows, 1):
            w.writerow({"rank": i, **row})
    with open(out / "episodes.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["student", "scenario", "seed", "score", *METRICS])
        for r in runs:
            for e in r.episodes:
                w.writerow([r.student, e.challenge.name, e.challenge.seed, e.score,
                            *("" if e.metrics[m] is None else e.metrics[m] for m in METRICS)])
    links: dict[str, str] = {}
    if animations:
        from colorlab.classroom.plots import animation_html

        (out / "animations").mkdir(exist_ok=True)
        for r in runs:
            parts = []
            written: dict[int, str] = {}
            for key, ep in (("best", r.best), ("worst", r.worst)):
                if ep is None or ep.result is None or not any(f.image is not None for f in ep.result.log):
                    continue
                name = written.get(id(ep), f"animations/{_slug(r.student)}-{key}.html")
                if id(ep) not in written:          # one scenario only: the best is the worst
                    title = html.escape(f"{r.student}: {t[key]}: {ep.challenge.name} ({ep.score})")
                    (out / name).write_text(f"<!doctype html><meta charset='utf-8'><title>{title}</title>"
                                            f"<h2>{title}</h2>{animation_html(ep.result, fps=5)}",
                                            encoding="utf-8")
                    written[id(ep)] = name
                parts.append(f"<a href='{name}'>{t[key]}: {html.escape(ep.challenge.name)} "
                             f"({ep.score:g})</a>")
            links[r.student] = "<br>".join(parts)
    n = max((len(r.episodes) for r in runs), default=0)
    head = "".join(f"<th>{t[k]}</th>" for k in ("rank", "student", "score", "reached", "time", "path",
                                                  "osc", "collisions", "bad", "runs"))
    body = []
    for i, (r, row) in enumerate(zip(runs, rows, strict=True), 1):
        who = t["baseline"] if r.student == BASELINE else html.escape(r.student)
        if r.error:
            body.append(f"<tr><td>{i}</td><td>{who}</td><td colspan='8'>{t['error']}: "
                        f"{html.escape(r.error)}</td></tr>")
            continue
        cells = [i, who, f"{r.score:g}", f"{r.reached}/{len(r.episodes)}",
                 row["mean_time_to_stop_s"] if row["mean_time_to_stop_s"] is not None else "-",
                 row["mean_path_m"], row["mean_oscillation_per_s"], row["collisions"],
                 row["bad_commands"], links.get(r.student, "")]
        cls = " class='baseline'" if r.student == BASELINE else ""
        body.append(f"<tr{cls}>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    imgs = "".join(f"<img src='data:image/png;base64,{p}'>" for p in _plots(runs, t, lang))
    page = (f"<!doctype html><html lang='{'ko' if lang == 'ko' else 'en'}'><meta charset='utf-8'>"
            f"<title>{t['title']}</title><style>body{{font-family:sans-serif;margin:2em}}"
            "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;"
            "text-align:right}td:nth-child(2){text-align:left}tr.baseline{background:#eee}"
            f"img{{max-width:100%;margin:1em 0}}</style><h1>{t['title']}</h1>"
            f"<p>{t['intro'].format(n=n)}</p><table><tr>{head}</tr>{''.join(body)}</table>{imgs}"
            "<p><a href='leaderboard.csv'>leaderboard.csv</a> · <a href='episodes.csv'>episodes.csv</a>"
            "</p></html>")
    path = out / "leaderboard.html"
    path.write_text(page, encoding="utf-8")
    return path
