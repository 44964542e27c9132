"""Each student's server as that student's Unix user, inside a memory and CPU limit of its own.

jupyterhub's LocalProcessSpawner starts the server with the user's uid but enforces no limit.
Where the kernel lets root create cgroups (v2 at /sys/fs/cgroup, or v1's memory and cpu
hierarchies), ClassSpawner makes one per student, sets `mem_limit` and `cpu_limit`, and moves the
server into it before it drops root, so the server, its kernels and their children all count
against the student's limit. Without a writable cgroup the limits are logged as not enforced.
"""

from __future__ import annotations

import os
from pathlib import Path

from jupyterhub.spawner import LocalProcessSpawner

CGROUP = Path(os.environ.get("COLORLAB_CGROUP_ROOT", "/sys/fs/cgroup"))
GROUP = "colorlab-hub"


def cgroup_dirs(user: str, root: Path = CGROUP) -> list[Path]:
    """The cgroup folders of one student: one (v2) or two (v1 memory + cpu)."""
    if (root / "cgroup.controllers").exists():
        return [root / GROUP / user]
    return [root / c / GROUP / user for c in ("memory", "cpu") if (root / c).is_dir()]


def apply_limits(user: str, mem_bytes: int | None, cpus: float | None, root: Path = CGROUP) -> list[Path]:
    """Create the student's cgroup(s) and write the limits; returns the folders (empty: none)."""
    made = []
    period = 100_000
    for d in cgroup_dirs(user, root):
        try:
            if (root / "cgroup.controllers").exists():  # v2: let the group delegate
                d.parent.mkdir(exist_ok=True)
                (d.parent / "cgroup.subtree_control").write_text("+memory +cpu")
            d.mkdir(parents=True, exist_ok=True)
            if (d / "memory.max").exists():  # v2
                (d / "memory.max").write_text(str(mem_bytes) if mem_bytes else "max")
                (d / "cpu.max").write_text(f"{int(cpus * period)} {period}" if cpus else f"max {period}")
            elif (d / "memory.limit_in_bytes").exists():  # v1 memory
                (d / "memory.limit_in_bytes").write_text(str(mem_bytes) if mem_bytes else "-1")
            elif (d / "cpu.cfs_quota_us").exists():  # v1 cpu
                (d / "cpu.cfs_period_us").write_text(str(period))
                (d / "cpu.cfs_quota_us").write_text(str(int(cpus * period)) if cpus else "-1")
            made.append(d)
        except OSError:
            continue
    return made


def release_limits(dirs: list[Path]) -> None:
    """Remove a stopped student's cgroups (refused by the kernel while a process is left in one)."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            pass


class ClassSpawner(LocalProcessSpawner):
    """LocalProcessSpawner + per-student cgroup limits + the per-role environment of the hub."""

    _cgroups: list[Path] = []

    def make_preexec_fn(self, name):
        drop_root = super().make_preexec_fn(name)
        procs = [str(d / "cgroup.procs") for d in self._cgroups]

        def preexec() -> None:
            # still root here (after fork, before exec): join the student's cgroups, then drop
            for p in procs:
                with open(p, "w") as f:
                    f.write(str(os.getpid()))
            drop_root()

        return preexec

    async def start(self):
        self._cgroups = apply_limits(self.user.name, self.mem_limit, self.cpu_limit)
        if self.mem_limit or self.cpu_limit:
            if self._cgroups:
                self.log.info(
                    "%s: memory %s bytes, %s CPU(s) enforced by cgroups %s",
                    self.user.name,
                    self.mem_limit,
                    self.cpu_limit,
                    ", ".join(map(str, self._cgroups)),
                )
            else:
                self.log.warning(
                    "%s: no writable cgroup here; memory and CPU limits NOT enforced", self.user.name
                )
        return await super().start()

    async def stop(self, now=False):
        await super().stop(now=now)
        release_limits(self._cgroups)
