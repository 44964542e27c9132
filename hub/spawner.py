"""Each student's server as that student's Unix user, inside limits of its own: memory, CPU,
tasks (processes and threads) and disk, so no student can starve the others.

jupyterhub's LocalProcessSpawner starts the server with the user's uid but enforces no limit.
ClassSpawner, before the server drops root:
- memory, CPU, tasks: where root may create cgroups (v2 at /sys/fs/cgroup, or v1's memory, cpu
  and pids hierarchies), one per student with `mem_limit`, `cpu_limit` and `tasks_limit`, which
  the server, its kernels and all their children count against; RLIMIT_NPROC for the student's
  uid as well (a fork flood stops at the limit even without a pids cgroup);
- disk: the home is the student's own volume (volumes.py), and in a mount namespace of the
  server's own, /tmp and /var/tmp are small tmpfs of its own (counted in its memory) and the rest
  of the system's disk is read-only, but the exchange's inbound (for `nbgrader submit`). A
  student can fill only their own volume.
Whatever cannot be enforced here is logged at start as NOT enforced.
"""

from __future__ import annotations

import ctypes
import os
import resource
from pathlib import Path

import volumes
from jupyterhub.spawner import LocalProcessSpawner
from traitlets import Integer, List, Unicode

CGROUP = Path(os.environ.get("COLORLAB_CGROUP_ROOT", "/sys/fs/cgroup"))
GROUP = "colorlab-hub"


def cgroup_dirs(user: str, root: Path = CGROUP) -> list[Path]:
    """The cgroup folders of one student: one (v2) or two (v1 memory + cpu)."""
    if (root / "cgroup.controllers").exists():
        return [root / GROUP / user]
    return [root / c / GROUP / user for c in ("memory", "cpu", "pids") if (root / c).is_dir()]


def apply_limits(
    user: str, mem_bytes: int | None, cpus: float | None, root: Path = CGROUP, tasks: int | None = None
) -> list[Path]:
    """Create the student's cgroup(s) and write the limits; returns the folders (empty: none)."""
    made = []
    period = 100_000
    for d in cgroup_dirs(user, root):
        try:
            if (root / "cgroup.controllers").exists():  # v2: let the group delegate
                d.parent.mkdir(exist_ok=True)
                (d.parent / "cgroup.subtree_control").write_text("+memory +cpu +pids")
            d.mkdir(parents=True, exist_ok=True)
            if (d / "memory.max").exists():  # v2
                (d / "memory.max").write_text(str(mem_bytes) if mem_bytes else "max")
                (d / "cpu.max").write_text(f"{int(cpus * period)} {period}" if cpus else f"max {period}")
                if (d / "pids.max").exists():
                    (d / "pids.max").write_text(str(tasks) if tasks else "max")
            elif (d / "pids.max").exists():  # v1 pids
                (d / "pids.max").write_text(str(tasks) if tasks else "max")
            elif (d / "memory.limit_in_bytes").exists():  # v1 memory
                (d / "memory.limit_in_bytes").write_text(str(mem_bytes) if mem_bytes else "-1")
            elif (d / "cpu.cfs_quota_us").exists():  # v1 cpu
                (d / "cpu.cfs_period_us").write_text(str(period))
                (d / "cpu.cfs_quota_us").write_text(str(int(cpus * period)) if cpus else "-1")
            made.append(d)
        except OSError:
            continue
    return made


def enforced(dirs: list[Path]) -> dict[str, bool]:
    """Which limits the student's cgroup folders really hold."""
    def has(*names: str) -> bool:
        return any((d / n).exists() for d in dirs for n in names)

    return {
        "memory": has("memory.max", "memory.limit_in_bytes"),
        "CPU": has("cpu.max", "cpu.cfs_quota_us"),
        "tasks": has("pids.max"),
    }


def release_limits(dirs: list[Path]) -> None:
    """Remove a stopped student's cgroups (refused by the kernel while a process is left in one)."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            pass


_libc = ctypes.CDLL(None, use_errno=True)  # loaded here: no dlopen between fork and exec
CLONE_NEWNS, MS_RDONLY, MS_NOSUID, MS_NODEV = 0x20000, 1, 2, 4
MS_REMOUNT, MS_BIND, MS_REC, MS_PRIVATE = 32, 4096, 16384, 1 << 18


def _enc(text: str | None) -> bytes | None:
    return text.encode() if text else None


def _mount(src: str | None, target: str, flags: int, fstype: str | None = None, data: str | None = None
           ) -> None:
    if _libc.mount(_enc(src), target.encode(), _enc(fstype), flags, _enc(data)) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"mount {target}: {os.strerror(err)}")


def confine(keep: list[str], tmp_size: str = "256m", exchange: str | None = None,
            home: Path | None = None) -> None:
    """In a new mount namespace (as root, before exec), for a student's server:
    - /tmp and /var/tmp become small tmpfs of this server's own (their pages count against the
      student's memory limit);
    - the exchange (`exchange`, nbgrader's root, holding the course's folder) becomes a view of its
      own: outbound and feedback as they are, inbound the student's own folder in `home` (on their
      volume; opened without following links and checked, then bound by that descriptor, so the
      student cannot swap it for a link), the root a tiny tmpfs (nbgrader insists that it be
      writable);
    - the root filesystem and the folders in `keep` become read-only.
    The home is the student's volume, a mount of its own, and stays writable. So a student's
    server can write nowhere but the student's own volume and memory."""
    if _libc.unshare(CLONE_NEWNS) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"unshare(CLONE_NEWNS): {os.strerror(err)}")
    _mount(None, "/", MS_REC | MS_PRIVATE)  # nothing done here reaches the host's mounts
    bases = ("/tmp", "/var/tmp")
    # what the server needs from under /tmp or /var/tmp (a kit or hub folder there) is opened
    # before a tmpfs covers it, and bound back through /proc/self/fd afterwards
    under = [k for k in keep if any(k == b or k.startswith(b + "/") for b in bases)]
    fds = {k: os.open(k, os.O_PATH | os.O_DIRECTORY) for k in under}
    shown: dict[str, int] = {}
    # opened in this namespace (a descriptor from another one cannot be a bind's source)
    inbound = volumes.open_inbound(home) if home is not None else None
    if exchange:
        for course in os.listdir(exchange):
            for sub in ("outbound", "feedback"):
                p = os.path.join(exchange, course, sub)
                if os.path.isdir(p):
                    shown[p] = os.open(p, os.O_PATH | os.O_DIRECTORY)
    for base in bases:
        _mount("tmpfs", base, MS_NOSUID | MS_NODEV, "tmpfs", f"size={tmp_size},mode=1777")
    for k, fd in fds.items():
        os.makedirs(k, exist_ok=True)
        _mount(f"/proc/self/fd/{fd}", k, MS_BIND | MS_REC)
    ro = ["/", *fds]
    if exchange:
        _mount("tmpfs", exchange, MS_NOSUID | MS_NODEV, "tmpfs", "size=64k,mode=1777")
        for p, fd in shown.items():
            os.makedirs(p, exist_ok=True)
            _mount(f"/proc/self/fd/{fd}", p, MS_BIND)
            ro.append(p)
        if inbound is not None:
            for course in {os.path.dirname(p) for p in shown}:
                target = os.path.join(course, "inbound")
                os.makedirs(target, exist_ok=True)
                _mount(f"/proc/self/fd/{inbound}", target, MS_BIND)
                _mount(None, target, MS_REMOUNT | MS_BIND | MS_NOSUID | MS_NODEV)
    for target in ro:
        _mount(None, target, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)
    for fd in [*fds.values(), *shown.values(), *([inbound] if inbound is not None else [])]:
        os.close(fd)


class ClassSpawner(LocalProcessSpawner):
    """LocalProcessSpawner + per-student limits (cgroups, RLIMIT_NPROC, a volume, a read-only
    system) + the per-role environment of the hub."""

    tasks_limit = Integer(512, config=True, help="processes + threads per student (0: none)")
    volume_store = Unicode("", config=True, help="folder of the students' volume images ('': none)")
    volume_size = Unicode("1G", config=True, help="each student's volume, e.g. 1G")
    students = List(Unicode(), config=True, help="users confined to their volume (the roster)")
    exchange = Unicode("", config=True, help="nbgrader's exchange root (a view of its own per student)")
    keep = List(Unicode(), config=True, help="folders a confined server must still see (read-only)")
    tmp_size = Unicode("256m", config=True, help="each confined server's /tmp and /var/tmp (tmpfs)")

    _cgroups: list[Path] = []
    _confined: bool = False

    def make_preexec_fn(self, name):
        drop_root = super().make_preexec_fn(name)
        procs = [str(d / "cgroup.procs") for d in self._cgroups]
        tasks = self.tasks_limit
        confined = self._confined
        keep, tmp_size, exchange = list(self.keep), self.tmp_size, self.exchange or None
        home = self._home_path() if confined else None

        def preexec() -> None:
            # still root here (after fork, before exec): join the student's cgroups, confine, drop
            try:
                for p in procs:
                    with open(p, "w") as f:
                        f.write(str(os.getpid()))
                if tasks:
                    resource.setrlimit(resource.RLIMIT_NPROC, (tasks, tasks))
                if confined:
                    confine(keep, tmp_size, exchange, home)
                drop_root()
            except BaseException as exc:  # subprocess reports only "Exception occurred in preexec_fn"
                os.write(2, f"[colorlab] starting {name}'s server failed: {exc!r}\n".encode())
                raise

        return preexec

    def _home_path(self) -> Path:
        import pwd

        return Path(pwd.getpwnam(self.user.name).pw_dir)

    def _volume(self) -> str:
        """Mount the student's volume at their home; what is enforced, for the log."""
        if self.user.name not in self.students or not self.volume_store:
            return "disk NOT limited (no volume for this user)"
        why = volumes.available()
        if why:
            return f"disk NOT limited ({why})"
        size = volumes.parse_size(self.volume_size)
        home = volumes.ensure(self.user.name, Path(self.volume_store), size)
        volumes.make_inbound(home)
        self._confined = True
        return f"disk {self.volume_size} (volume at {home}), /tmp {self.tmp_size}, the rest read-only"

    async def start(self):
        tasks = self.tasks_limit or None
        self._cgroups = apply_limits(self.user.name, self.mem_limit, self.cpu_limit, tasks=tasks)
        self._confined = False
        disk = self._volume()
        held = enforced(self._cgroups)
        self.log.info(
            "%s: memory %s bytes, %s CPU(s), %s tasks (RLIMIT_NPROC%s), %s; cgroups %s%s",
            self.user.name,
            self.mem_limit,
            self.cpu_limit,
            tasks or "unlimited",
            " + pids cgroup" if held["tasks"] else "",
            disk,
            ", ".join(map(str, self._cgroups)) or "none",
            "".join(f"; {k} limit NOT enforced by a cgroup" for k, ok in held.items() if not ok),
        )
        return await super().start()

    async def stop(self, now=False):
        await super().stop(now=now)
        release_limits(self._cgroups)
