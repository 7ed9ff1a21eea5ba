"""Writes that fail (a full disk, a read-only or vanished folder) become one line naming the
file, after the writer has removed its temporary files; the run's last good state stays."""
from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path


class StorageError(Exception):
    """A file of the run could not be written; the message is one line."""


def _os_error(err: BaseException):
    seen = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        if isinstance(err, OSError) and err.errno:
            return err
        err = err.__cause__ or err.__context__
    return None


def write_failure(path: Path, err: BaseException) -> StorageError:
    os_err = _os_error(err)
    try:
        full = shutil.disk_usage(Path(path).parent if not Path(path).is_dir() else path).free == 0
    except OSError:
        full = False
    if (os_err is not None and os_err.errno == errno.ENOSPC) or full:
        return StorageError(f"no space left on device writing {path}")
    reason = os.strerror(os_err.errno) if os_err is not None else str(err).splitlines()[0]
    return StorageError(f"cannot write {path}: {reason}")


def remove_quietly(path: Path) -> None:
    """Delete a temporary file or folder; a failure here must not hide the first one."""
    try:
        if Path(path).is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            Path(path).unlink(missing_ok=True)
    except OSError:
        pass


def replace_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary beside it: a killed write leaves the old file whole."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
