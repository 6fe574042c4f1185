"""Controller archives (``.zip`` from "Archive all", WorkVisual ``.wvs``) as inputs and outputs,
and the marker that shows an output tree is not complete yet.

An archive is read in place: its entries are unpacked into a private temporary folder (in the
system's temp dir, never beside the input) that the batch reads like a backup folder, and
every message naming that folder names ``ARCHIVE.zip/ENTRY`` instead. A folder holding
archives is a plant: each archive is one input (a subfolder of the output named after it).
With ``-o OUT.zip`` the output is a zip of the input's layout: every entry the run did not
change is copied raw (name, timestamp, attributes, compressed bytes, all as they were);
changed entries get the new bytes.
"""

from __future__ import annotations

import copy
import io
import os
import re
import shutil
import tempfile
import time
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from ..errors import KrlError, OutputError

ARCHIVE_SUFFIXES = (".zip", ".wvs")
INCOMPLETE_MARKER = ".krlopt-incomplete"
_TEMP_FILE = re.compile(r"^\..+\.[A-Za-z0-9_]{6,}\.tmp$")  # write_atomic's mkstemp names


def is_zip_output(outdir) -> bool:
    """Whether ``-o`` names a zip file to write (not a folder)."""
    return Path(outdir).suffix.lower() in ARCHIVE_SUFFIXES and not Path(outdir).is_dir()


def is_archive(path: Path) -> bool:
    return Path(path).suffix.lower() in ARCHIVE_SUFFIXES and Path(path).is_file()


@dataclass
class Staged:
    """The inputs as the batch reads them: archives replaced by their unpacked folders."""

    paths: list[Path]
    archives: dict[Path, Path] = field(default_factory=dict)  # unpacked folder -> archive
    ignored: list[Path] = field(default_factory=list)  # loose files beside a plant's archives
    tmp: Path | None = None

    def display(self, text: str) -> str:
        """``text`` with every unpacked folder named by its archive (``ROBOT.zip/KRC/...``)."""
        for folder, archive in self.archives.items():
            text = text.replace(str(folder), str(archive))
        return text

    def display_all(self, obj):
        """:meth:`display` applied to every string in a JSON-like document."""
        if isinstance(obj, str):
            return self.display(obj)
        if isinstance(obj, dict):
            return {k: self.display_all(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [self.display_all(v) for v in obj]
        return obj

    def cleanup(self) -> None:
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None


def _unpack(archive: Path, dest: Path) -> None:
    """Every entry of ``archive`` below ``dest``, with its timestamp; unsafe names refused."""
    try:
        zf = zipfile.ZipFile(archive)
    except (OSError, zipfile.BadZipFile) as exc:
        raise KrlError(f"{archive}: not a readable zip archive ({exc})") from None
    with zf:
        for info in zf.infolist():
            name = PurePosixPath(info.filename.replace("\\", "/"))
            if name.is_absolute() or ".." in name.parts or ":" in info.filename:
                raise KrlError(f"{archive}/{info.filename}: entry path leaves the archive; refusing it")
            target = dest.joinpath(*name.parts)
            try:
                if info.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)  # fails for "a" beside "a/b"
                target.write_bytes(zf.read(info))
            except (OSError, zipfile.BadZipFile, NotImplementedError, RuntimeError) as exc:
                raise KrlError(f"{archive}/{info.filename}: cannot read the entry ({exc})") from None
            stamp = time.mktime(info.date_time + (0, 0, -1))
            os.utime(target, (stamp, stamp))


@contextmanager
def opened_tree(path):
    """``path`` as a folder to read: a folder (or a file) as it is, an archive unpacked into a
    private temporary folder that is removed afterwards (for ``diff`` and ``review``)."""
    path = Path(path)
    if not is_archive(path):
        yield path
        return
    tmp = Path(tempfile.mkdtemp(prefix="krlopt-archives-"))
    try:
        dest = tmp / path.stem
        dest.mkdir()
        _unpack(path, dest)
        yield dest
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def stage_inputs(paths) -> Staged:
    """Unpack the archives among ``paths`` (and those directly in a plant folder)."""
    staged = Staged([])
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        members = [path] if is_archive(path) else []
        if not members and path.is_dir() and not path.is_symlink():
            members = sorted(p for p in path.iterdir() if is_archive(p))
            if members:  # a plant: its archives (and sub-folders) are the inputs
                out += sorted(p for p in path.iterdir() if p.is_dir() and not p.is_symlink())
                staged.ignored += sorted(p for p in path.iterdir()
                                         if p.is_symlink() or (p.is_file() and not is_archive(p)))
        if not members:
            out.append(path)
            continue
        if staged.tmp is None:
            staged.tmp = Path(tempfile.mkdtemp(prefix="krlopt-archives-"))
        for archive in members:
            dest = staged.tmp / str(len(staged.archives)) / archive.stem
            dest.mkdir(parents=True)
            try:
                _unpack(archive, dest)
            except BaseException:
                staged.cleanup()
                raise
            staged.archives[dest] = archive.resolve()
            out.append(dest)
    staged.paths = out
    return staged


def write_zip(out_zip: Path, mirror: Path, archive: Path | None) -> None:
    """Write ``out_zip`` (atomically) from the output folder ``mirror`` of one input.

    With ``archive``, its entries in their order: unchanged ones copied raw (local header,
    compressed bytes: :mod:`.rawzip`), changed ones with the new bytes, the same compression
    method and the time of writing. Without, every file of ``mirror`` (deflated, with its
    modification time).
    """
    from ..emit.write import write_atomic
    from .rawzip import copy_with_changes

    if archive is None:
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as dst:
            for path in sorted(p for p in mirror.rglob("*") if p.is_file()):
                dst.write(path, path.relative_to(mirror).as_posix(), compress_type=zipfile.ZIP_DEFLATED)
        write_atomic(out_zip, buffer.getvalue())
        return
    changes: dict[str, bytes] = {}
    with zipfile.ZipFile(archive) as src:
        for info in src.infolist():
            if info.is_dir():
                continue
            new_path = mirror.joinpath(*PurePosixPath(info.filename.replace("\\", "/")).parts)
            if new_path.is_file():
                new = new_path.read_bytes()
                if new != src.read(info):
                    changes[info.filename] = new
    data = copy_with_changes(archive, changes)
    if data is None:  # ZIP64: entry by entry through zipfile (unchanged entries recompressed)
        buffer = io.BytesIO()
        with zipfile.ZipFile(archive) as src, zipfile.ZipFile(buffer, "w", allowZip64=True) as dst:
            for info in src.infolist():
                entry = copy.copy(info)
                if info.filename in changes:
                    entry.date_time = time.localtime()[:6]
                dst.writestr(entry, changes.get(info.filename, b"" if info.is_dir() else src.read(info)),
                             compress_type=info.compress_type)
        data = buffer.getvalue()
    write_atomic(out_zip, data)


def begin_output(out: Path) -> None:
    """Mark ``out`` incomplete; a marker left by a killed run means its stray temp files go."""
    from ..emit.write import write_atomic

    marker = out / INCOMPLETE_MARKER
    if marker.is_file():
        for dirpath, _dirs, files in os.walk(out):
            for name in files:
                if _TEMP_FILE.match(name):
                    try:
                        os.unlink(os.path.join(dirpath, name))
                    except OSError:
                        pass
    write_atomic(marker, b"krlopt is writing this folder; while this file exists it is incomplete.\n"
                         b"Run krlopt again to complete it.\n")


def end_output(out: Path) -> None:
    """The last file is written: the output is complete."""
    try:
        (out / INCOMPLETE_MARKER).unlink()
    except FileNotFoundError:
        pass
    except OSError as exc:
        raise OutputError(f"cannot remove {out / INCOMPLETE_MARKER}: {exc.strerror or exc}") from exc


def run_staged(run, paths, outdir, settings, **kwargs):
    """``run(paths, outdir, settings, **kwargs)`` (the batch) on the inputs with archives
    unpacked; ``-o OUT.zip`` written as a zip; messages name archives and entries."""
    out_zip = None
    if outdir is not None and not settings.dry_run and is_zip_output(outdir):
        out_zip = Path(outdir)
        if len(paths) != 1:
            raise OutputError(f"-o {outdir}: a zip output takes exactly one input (archive or folder)")
        if Path(paths[0]).resolve() == out_zip.resolve():
            raise OutputError(f"-o {outdir} is the input archive; refusing to overwrite it")
        probe = out_zip.resolve().parent
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise OutputError(f"-o {outdir}: cannot write there ({probe} is not a writable folder)")
    staged = stage_inputs(paths)
    try:
        if out_zip is not None:
            if staged.tmp is None:
                staged.tmp = Path(tempfile.mkdtemp(prefix="krlopt-archives-"))
            mirror = staged.tmp / "out"
            batch = run(staged.paths, mirror, settings, **kwargs)
            # one archive: its entries, raw where unchanged; several inputs (a plant's archives):
            # the output folder they would have made, packed (taking the first archive dropped the rest)
            archive = staged.archives.get(staged.paths[0]) if len(staged.paths) == 1 else None
            write_zip(out_zip, mirror, archive)
            for fr in batch.files:
                fr.output = f"{out_zip}/{fr.file}" if fr.file else None
        else:
            batch = run(staged.paths, outdir, settings, **kwargs)
        batch.warnings += [f"{p}: beside the archives of a plant folder, not read" for p in staged.ignored]
        if staged.archives:
            batch.errors = [staged.display(e) for e in batch.errors]
            batch.warnings = [staged.display(w) for w in batch.warnings]
            for fr in batch.files:
                if fr.error:
                    fr.error = staged.display_all(fr.error)
            for move in batch.moves:
                move.reason = staged.display(move.reason or "")
                move.notes = [staged.display(n) for n in move.notes]
        return batch
    except KrlError as exc:
        if not staged.archives:
            raise
        raise KrlError(staged.display(str(exc))) from None
    finally:
        staged.cleanup()
