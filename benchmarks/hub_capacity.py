"""How many students one server holds: N student servers through the Hub's REST API, each running
the first four code cells of lesson 01 in its own kernel; spawn time p50/p95, memory per student.

    ./kit bench                                                       # N = 8
    unshare -n sh -c 'ip link set lo up && .venv/bin/python benchmarks/hub_capacity.py 8'   # by hand

Needs what the hub test needs (root, nodejs, .venv-hub). Memory per student is the PSS (shared
pages split fairly) of every process of that student's Unix user: server + kernel + children.
The class size is memory-bound: (machine memory - the hub's own - 2 GiB for the system) / p95.
"""

from __future__ import annotations

import asyncio
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import hubharness  # noqa: E402

CELLS = 4


def first_cells(n: int = CELLS) -> list[str]:
    nb = json.loads((ROOT / "notebooks" / "01_hsv.ipynb").read_text())
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"][:n]


def pss_of_uid(uid: int) -> int:
    total = 0
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            if p.stat().st_uid != uid:
                continue
            for line in (p / "smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total += int(line.split()[1]) * 1024
        except OSError:
            continue
    return total


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q * (len(xs) - 1)))]


def main(n: int = 8) -> int:
    why = hubharness.missing()
    if why:
        print(f"hub_capacity: skipped: {why}")
        return 0
    hub = hubharness.Hub(n, mem="2G", cpu=1.0)
    try:
        import psutil

        tree = psutil.Process(hub.proc.pid)
        hub_pss = sum(p.memory_full_info().pss for p in [tree, *tree.children(recursive=True)])
        spawn = []
        t_all = time.monotonic()
        starts = {}
        for s in hub.students:  # all requested at once, as a class arriving
            starts[s] = time.monotonic()
            r = hub.api("POST", f"/users/{s}/server")
            assert r.status_code in (201, 202), r.text
        pending = set(hub.students)
        deadline = time.monotonic() + 120 + 30 * n
        while pending and time.monotonic() < deadline:
            for s in sorted(pending):
                if hub.api("GET", f"/users/{s}").json().get("server"):
                    spawn.append(time.monotonic() - starts[s])
                    pending.discard(s)
            time.sleep(0.25)
        if pending:
            raise RuntimeError(f"servers not up in time: {sorted(pending)}\n{hub.tail()}")
        all_up = time.monotonic() - t_all
        cells = first_cells()

        async def everyone():
            return await asyncio.gather(*(hubharness.run_cells(hub, s, cells) for s in hub.students))

        t_cells = time.monotonic()
        ran = asyncio.run(everyone())
        cells_wall = time.monotonic() - t_cells
        time.sleep(2)
        import pwd

        mem = [pss_of_uid(pwd.getpwnam(s).pw_uid) for s in hub.students]
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        per = pct(mem, 0.95)
        fits = int((total - hub_pss - 2 * 2**30) // per)
        print(
            f"hub capacity: {n} students, lesson 01's first {len(cells)} code cells each "
            f"({os.cpu_count()} cores, {total / 2**30:.1f} GiB, load average {os.getloadavg()[0]:.1f})"
        )
        print(
            f"  spawn (REST request -> server ready): p50 {statistics.median(spawn):.1f} s, "
            f"p95 {pct(spawn, 0.95):.1f} s, all {n} up in {all_up:.1f} s"
        )
        print(
            f"  cells: p50 {statistics.median(ran):.1f} s per student, "
            f"{cells_wall:.1f} s for the class at once"
        )
        print(
            f"  memory per student (PSS, server + kernel): p50 {statistics.median(mem) / 2**20:.0f} MiB, "
            f"p95 {per / 2**20:.0f} MiB; hub + proxy {hub_pss / 2**20:.0f} MiB"
        )
        print(
            f"  => this machine holds about {fits} students by memory (2 GiB kept for the system); "
            f"CPU: {os.cpu_count()} cores run {os.cpu_count()} busy kernels at full speed"
        )
    finally:
        hub.close(show_log=False)
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 8))
