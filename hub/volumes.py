"""Each student's home is a volume of its own: an ext4 image of a fixed size, loop-mounted at the
home, so a student who fills their disk fills only their own (as a per-user volume does on Zero
to JupyterHub). The image lives in the hub's folder, root-only; it is sparse, so it takes only
what the student writes.

Where loop devices cannot be used (no /dev/loop-control, no right to mount), `available()` says
why and the hub logs that disk use is NOT limited.
"""

from __future__ import annotations

import os
import pwd
import shutil
import stat
import subprocess
import tempfile
import time
from pathlib import Path

__all__ = [
    "INBOUND", "available", "ensure", "inbound_of", "is_mounted", "make_inbound", "open_inbound",
    "parse_size", "release",
]

INBOUND = ".colorlab-inbound"  # a student's own inbound, on their volume (root's, 1733)


def inbound_of(home: Path) -> Path:
    return home / INBOUND


def make_inbound(home: Path) -> Path:
    """The student's own inbound: root's folder 1733 in their home (write, not list; the sticky
    bit keeps each entry its writer's). The home is the student's: whatever stands at that name
    and is not root's folder is moved aside, and the folder is set up through a descriptor opened
    without following links, so a link swapped in meanwhile makes it fail, never touch its target."""
    d = inbound_of(home)
    try:
        st = os.lstat(d)
    except FileNotFoundError:
        st = None
    if st is not None and not (stat.S_ISDIR(st.st_mode) and st.st_uid == 0):
        os.rename(d, home / f"{INBOUND}.not-root-{int(time.time())}")
        st = None
    if st is None:
        os.mkdir(d, 0o700)
    fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    try:
        os.fchown(fd, 0, 0)
        os.fchmod(fd, 0o1733)
    finally:
        os.close(fd)
    return d


def open_inbound(home: Path) -> int:
    """A descriptor (O_PATH) of the student's inbound, checked to be root's folder; OSError if not."""
    fd = os.open(inbound_of(home), os.O_PATH | os.O_DIRECTORY | os.O_NOFOLLOW)
    st = os.fstat(fd)
    if st.st_uid != 0 or stat.S_IMODE(st.st_mode) != 0o1733:
        os.close(fd)
        raise PermissionError(f"{inbound_of(home)} is not the hub's (owner {st.st_uid}, mode {st.st_mode:o})")
    return fd


def parse_size(text: str) -> int:
    """'128M', '2G', '1500000' -> bytes."""
    units = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
    t = str(text).strip().upper().removesuffix("B")
    if t and t[-1] in units:
        return int(float(t[:-1]) * units[t[-1]])
    return int(t)


def available() -> str | None:
    """None when volumes can be made here, else why not."""
    if os.geteuid() != 0:
        return "not root"
    if not Path("/dev/loop-control").exists():
        return "no loop devices (/dev/loop-control)"
    for tool in ("mkfs.ext4", "mount", "umount", "losetup"):
        if not shutil.which(tool):
            return f"no {tool}"
    return None


def is_mounted(path: Path) -> bool:
    return os.path.ismount(path)


def _run(*cmd: str) -> None:
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if run.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {run.stderr.strip() or run.stdout.strip()}")


def ensure(user: str, store: Path, size: int) -> Path:
    """Mount `user`'s volume (made on first use, `size` bytes) at their home; idempotent.

    What the home held before its first mount (useradd's skeleton files) is moved into it."""
    pw = pwd.getpwnam(user)
    home = Path(pw.pw_dir)
    if is_mounted(home):
        return home
    store.mkdir(parents=True, exist_ok=True)
    os.chmod(store, 0o700)
    image = store / f"{user}.img"
    fresh = not image.exists()
    if fresh:
        with open(image, "wb") as f:
            f.truncate(size)
        os.chmod(image, 0o600)
        # -m 0: no blocks kept for root (the student is the only writer); root_owner: the home's
        _run("mkfs.ext4", "-q", "-F", "-m", "0", "-E", f"root_owner={pw.pw_uid}:{pw.pw_gid}", str(image))
        with tempfile.TemporaryDirectory(prefix="colorlab-vol-") as tmp:
            _run("mount", "-o", "loop,nosuid,nodev", str(image), tmp)
            try:
                shutil.rmtree(Path(tmp) / "lost+found", ignore_errors=True)
                for item in home.iterdir() if home.is_dir() else []:
                    _run("cp", "-a", str(item), tmp)
                    if item.is_dir() and not item.is_symlink():
                        shutil.rmtree(item)
                    else:
                        item.unlink()
            finally:
                _run("umount", tmp)
    home.mkdir(exist_ok=True)
    _run("mount", "-o", "loop,nosuid,nodev", str(image), str(home))
    os.chown(home, pw.pw_uid, pw.pw_gid)
    os.chmod(home, 0o700)
    return home


def release(home: Path, image: Path | None = None) -> None:
    """Unmount a home's volume (and delete its image when given): for removing a student."""
    if is_mounted(home):
        subprocess.run(["umount", "-l", str(home)], capture_output=True, timeout=60)
    if image is not None and image.exists():
        image.unlink()
