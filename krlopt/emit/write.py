"""Safe writes: a file is either its old self or completely new, never half-written."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from krlopt.errors import OutputError


def write_atomic(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temp file in the same folder, fsync, ``os.replace``.

    Parent folders are created. On any failure the temp file is removed and ``path`` is left as
    it was; the failure is raised as :class:`~krlopt.errors.OutputError`.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc
        raise


def copy_file_atomic(src: Path | str, dst: Path | str) -> None:
    """Copy ``src`` to ``dst`` byte for byte (atomically), keeping its modification time."""
    src, dst = Path(src), Path(dst)
    try:
        data = src.read_bytes()
        stat = src.stat()
    except OSError as exc:
        raise OutputError(f"cannot read {src}: {exc.strerror or exc}") from exc
    write_atomic(dst, data)
    try:
        os.utime(dst, ns=(stat.st_atime_ns, stat.st_mtime_ns))
        shutil.copymode(src, dst)
    except OSError:
        pass  # times and mode are a courtesy; the bytes are what counts
