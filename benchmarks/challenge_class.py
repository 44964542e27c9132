"""Time the class challenge for a class: N students' decide (default 40; a mix of the ex6 and ex5
answers and a few that raise, return NaN or hang) through every hidden scenario, in the grading
sandbox when it works here (as root), then the leaderboard. Prints numbers; not a test.

    .venv/bin/python benchmarks/challenge_class.py                # 40 students, 22 scenarios
    .venv/bin/python benchmarks/challenge_class.py --students 4   # a quick look
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "grading"))

from colorlab.tools.export import export  # noqa: E402

BAD = {
    "raises": "def decide(frame, color):\n    raise ValueError('oops')\n",
    "nan": "def decide(frame, color):\n    return float('nan'), 0.0\n",
    "hangs": "import time\ndef decide(frame, color):\n    while True:\n        time.sleep(0.05)\n",
}


def main(argv: list[str] | None = None) -> int:
    from colorlab_grading import challenge, leaderboard, sandbox

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--students", type=int, default=40)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scenarios", type=int, help="only the first N hidden scenarios")
    ap.add_argument("--limit", type=float, default=float(os.environ.get("COLORLAB_CELL_TIMEOUT", "60")),
                    help="seconds per episode (autograde's per-cell time)")
    ap.add_argument("--no-animations", action="store_true")
    args = ap.parse_args(argv)
    scenarios = list(challenge.HIDDEN)[: args.scenarios or None]
    with tempfile.TemporaryDirectory(prefix="colorlab-bench-challenge-") as tmp:
        t = Path(tmp)
        ex6 = export(ROOT / "exercises/ex6_challenge/challenge.ipynb", t / "ex6.py", student="x").path
        ex5 = export(ROOT / "exercises/ex5_follower/follower.ipynb", t / "ex5.py", student="x").path
        teams: dict[str, Path | str] = {}
        kinds = list(BAD)
        for i in range(args.students):
            name = f"s{i + 1:02d}"
            if i % 10 == 9:                      # one in ten misbehaves
                p = t / f"{name}.py"
                p.write_text(BAD[kinds[(i // 10) % len(kinds)]])
                teams[name] = p
            else:
                teams[name] = ex6 if i % 2 else ex5
        caps = sandbox.check(args.jobs)
        print(f"{len(teams)} students + the lecture's baseline, {len(scenarios)} scenarios, "
              f"{args.jobs} at once, sandbox {'on' if caps.ok else 'off (' + '; '.join(caps.missing) + ')'}, "
              f"{args.limit:.0f} s an episode", flush=True)
        t0 = time.monotonic()
        runs = challenge.run_class(teams, scenarios, jobs=args.jobs, sandbox=caps.ok, limit_s=args.limit,
                                   keep_frames=0 if args.no_animations else 15)
        ran = time.monotonic() - t0
        episodes = sum(len(r.episodes) for r in runs)
        t1 = time.monotonic()
        leaderboard.write(runs, t / "board", animations=not args.no_animations)
        wrote = time.monotonic() - t1
        size = sum(f.stat().st_size for f in (t / "board").rglob("*") if f.is_file())
    print(f"episodes run: {episodes} in {ran:.1f} s ({ran / max(1, episodes):.2f} s an episode, "
          f"{ran / len(runs):.1f} s a student)")
    print(f"leaderboard (table, plots{'' if args.no_animations else ', 2 animations a student'}): "
          f"{wrote:.1f} s, {size / 1e6:.1f} MB")
    print(f"total: {ran + wrote:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
