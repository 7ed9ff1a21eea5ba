"""One process per run directory. A second process pointed at a directory another one is
training in (the same command in two terminals, overlapping seeds in a parallel sweep, a
requeued job while its old copy still runs) would interleave its checkpoints and log rows
with the first's; it is refused before it writes anything. The lock is an flock on
``<run dir>/.lock``: the kernel releases it when its holder dies (kill -9 included), so a
killed run resumes with no clean-up."""
from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path
from typing import Iterable, List

from discor_platform.config.errors import ConfigError

try:
    import fcntl
except ImportError:  # not POSIX: no locking
    fcntl = None

LOCK_NAME = ".lock"


class RunDirInUse(ConfigError):
    pass


def _acquire(run_dir: Path):
    fd = os.open(run_dir / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.read(fd, 200).decode(errors="replace").strip() or "another process"
        os.close(fd)
        raise RunDirInUse(f"{run_dir} is in use: {holder} is training there; wait for it to end or stop it "
                          "(a stopped run resumes when its command is re-run)") from None
    except OSError:  # a filesystem without flock (some network mounts): run unprotected
        return fd
    os.ftruncate(fd, 0)
    os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}".encode())
    return fd


@contextlib.contextmanager
def hold(run_dirs: Iterable[Path]):
    """Lock every directory (creating those that do not exist) or none: on a refusal, the
    locks taken are released and the directories this call created are removed again."""
    if fcntl is None:
        yield
        return
    fds: List[int] = []
    created: List[Path] = []
    try:
        for d in map(Path, run_dirs):
            if not d.exists():
                created.append(d)
            d.mkdir(parents=True, exist_ok=True)
            fds.append(_acquire(d))
        yield
    except BaseException:
        for d in created:
            if {p.name for p in d.iterdir()} <= {LOCK_NAME}:
                (d / LOCK_NAME).unlink(missing_ok=True)
                d.rmdir()
        raise
    finally:
        for fd in fds:
            os.close(fd)  # releases the flock
