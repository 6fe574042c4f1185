"""A batch run over files and controller backup trees: plan, process, write, report.

The input trees are only read. The output folder mirrors them: with one input folder its
contents go directly into OUTDIR, with several each goes into OUTDIR/<folder name>, a single
file goes into OUTDIR/<file name>. Changed programs are written through a temp file and an
atomic rename; every other file is copied byte for byte.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from .backup.identify import attach_robots
from .errors import KrlError, OutputError, where
from .execute import run_jobs
from .krl.discover import ProgramFiles, discover_all, find_config
from .krl.hints import load_hints
from .krl.tree import trees_by_src
from .pipeline import ProgramJob, Settings
from .report.moves import ranked, report_csv, summary_of
from .results import FileResult, MoveResult


@dataclass
class InputFile:
    path: Path  # absolute
    rel: str  # output-relative path (forward slashes)
    program: ProgramFiles | None = None  # the program this .src/.dat/.sub belongs to


@dataclass
class Batch:
    moves: list[MoveResult] = field(default_factory=list)
    files: list[FileResult] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    exit_code: int = 0
    potential: list = field(default_factory=list)  # report.potential.RootPotential per input root (--report)


def _inside(child: Path, parent: Path) -> bool:
    try:
        child.relative_to(parent)
        return True
    except ValueError:
        return False


def collect_inputs(paths: list[Path], warnings: list[str]) -> list[InputFile]:
    """Every regular file below the inputs with its mirrored relative path (sorted; symbolic
    links are not followed but warned about). Programs are paired by :func:`discover_all`."""
    roots = [Path(p) for p in paths]
    missing = [str(p) for p in roots if not p.exists() and not p.is_symlink()]
    if missing:
        raise OutputError(f"no such file or folder: {', '.join(missing)}")
    names = [p.resolve().name for p in roots]
    if len(roots) > 1 and len(set(names)) != len(names):
        raise OutputError("several inputs share a name; their mirrored outputs would collide: "
                          + ", ".join(map(str, roots)))
    found = discover_all([r.resolve() if not r.is_symlink() else r for r in roots])
    warnings.extend(f"{link}: symbolic link{' to a folder' if link.is_dir() else ''}, not followed"
                    for link in found.symlinks)
    # one input folder: its contents; several inputs: a subfolder each (a file keeps its name)
    prefix = {}
    for root in roots:
        if root.is_symlink():
            continue
        base = root.resolve() if root.is_dir() else root.resolve().parent
        prefix[base] = "" if len(roots) == 1 or not root.is_dir() else root.resolve().name + "/"

    def mirrored(root: Path, path: Path) -> str:
        return prefix.get(root, "") + path.relative_to(root).as_posix()

    files = [InputFile(path, mirrored(root, path)) for root, path in found.other_files]
    for program in found.programs:
        files += [InputFile(path, mirrored(program.root, path), program)
                  for path in (program.src, program.dat) if path is not None]
    return sorted(files, key=lambda f: f.rel)


def program_jobs(files: list[InputFile], roots: list[Path], config: Path | None,
                 hints_path=None, hints=None) -> list[ProgramJob]:
    """One job per program with a .src or .sub (a .dat alone holds data only and is copied);
    ``hints_path``: the project file (default: each root's krlopt.toml), or ``hints`` its facts
    already read (:class:`~krlopt.krl.hints.Hints`)."""
    rel = {f.path: f.rel for f in files}
    programs = {id(f.program): f.program for f in files if f.program is not None}
    if hints is None:
        hints = load_hints(hints_path) if hints_path else None
    trees = trees_by_src(roots, config, hints=hints)  # one index per input root: points, routines, facts
    workspaces = _workspaces_by_root(files, programs.values())
    jobs = []
    for program in sorted(programs.values(), key=lambda p: rel[p.src or p.dat]):
        if program.src is None:
            continue
        jobs.append(ProgramJob(
            name=program.src.stem, src=program.src, dat=program.dat,
            src_rel=rel[program.src], dat_rel=rel.get(program.dat) if program.dat else None,
            config=config if config is not None else find_config(program.src, roots),
            tree=trees.get(program.src.resolve()),
            workspaces=workspaces[program.root],
        ))
    return jobs


def _workspaces_by_root(files: list[InputFile], programs) -> dict:
    """The active KUKA workspaces of each program root's $custom.dat / $machine.dat (read once)."""
    from .cell.kuka import FILES, workspaces_of

    candidates = [f.path for f in files if f.path.name.lower() in FILES]
    out = {}
    for root in {p.root for p in programs}:
        inside = [p for p in candidates if _inside(p, Path(root))]
        cart, axis = workspaces_of(inside) if inside else ([], [])
        out[root] = (tuple(cart), tuple(axis))
    return out


def check_output(outdir: Path, paths: list[Path]) -> Path:
    """Refuse an output folder inside an input (or an input inside it) or one we cannot write."""
    out = outdir.resolve()
    for p in paths:
        root = Path(p).resolve()
        root_dir = root if root.is_dir() else root.parent
        if root.is_dir() and (_inside(out, root_dir) or _inside(root_dir, out)):
            raise OutputError(f"output folder {outdir} must not be inside the input {p} (or hold it)")
        if root.is_file() and out == root_dir:
            raise OutputError(f"output folder {outdir} is the folder of the input {p}")
    if out.exists() and not out.is_dir():
        raise OutputError(f"output {outdir} exists and is not a folder: give another -o")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"output folder {outdir} cannot be made: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"output folder {outdir} is not writable ({probe}): choose another -o "
                          "or fix its permissions")
    return out


def _write_outputs(out: Path, files, jobs, outputs: dict[str, bytes], batch: Batch, copy, write) -> None:
    """Write changed programs and copy every other file; a failure is recorded, not raised.

    A program's .dat is written before its .src; when the .dat cannot be written the .src is
    copied unchanged, so no written .src ever uses a via point its .dat lacks.
    """
    dat_of = {j.src_rel: j.dat_rel for j in jobs if j.src_rel and j.dat_rel}
    failed: set[str] = set()
    order = sorted(files, key=lambda f: f.rel in dat_of)  # every .src with a .dat partner last
    for f in order:
        target = out / f.rel
        new = outputs.get(f.rel)
        if new is not None and dat_of.get(f.rel) in failed:
            new = None
            _fail_file(batch, f, "via points not written: the .dat could not be written")
        try:
            if new is not None:
                write(target, new)
            else:
                copy(f.path, target)
        except KrlError as exc:
            failed.add(f.rel)
            _fail_file(batch, f, f"not copied to the output: {exc}")


def _fail_file(batch: Batch, f: InputFile, message: str) -> None:
    for move in batch.moves:
        if move.file == f.rel and move.status == "optimized":
            move.status, move.reason = "failed", message
    batch.files.append(FileResult(f.rel, "failed", error={"file": str(f.path), "line": None,
                                                          "column": None, "message": message}))
    batch.errors.append(f"{f.path}: {message}")


def failed_file_rows(files: list[FileResult]) -> list[MoveResult]:
    """One ``failed`` report row per file that failed as a whole (it has no move rows).

    The row's ``line`` is the error's line only when the error is in the row's file: a program
    failed by its ``.dat`` (line 2 of the .dat) must not point at line 2 of its ``.src``; the
    reason names the file, line and column either way.
    """
    rows = []
    for fr in files:
        if fr.status != "failed" or not fr.error:
            continue
        e = fr.error
        same_file = e.get("file") is None or Path(e["file"]).name == Path(fr.file or "").name
        rows.append(MoveResult(program=Path(fr.file or "").stem, file=fr.file,
                               line=e.get("line") if same_file else None,
                               point=None, status="failed", reason=f"{where(e)}: {e.get('message')}"))
    return rows


def run_batch(paths, outdir, settings: Settings, config=None, n_jobs=None, scheduler=None,
              report_path=None, progress=True) -> Batch:
    """Plan, process and write a whole batch; krlopt errors about the batch itself are raised.

    Archives among the inputs are read in place, ``-o OUT.zip`` writes a zip
    (:mod:`krlopt.backup.archive`).
    """
    from .backup.archive import is_zip_output, run_staged

    if outdir is not None and not settings.dry_run and not is_zip_output(outdir):
        check_output(Path(outdir), [Path(p) for p in paths])
    for option, target in (("-o", outdir), ("--report", report_path)):  # also a plant's archives
        if target is not None and any(Path(p).is_dir() and _inside(Path(target).resolve(), Path(p).resolve())
                                      for p in paths):
            raise OutputError(f"{option} {target} must not be inside an input folder")
    batch = run_staged(_run_batch, [Path(p) for p in paths], outdir, settings, config=config,
                       n_jobs=n_jobs, scheduler=scheduler, report_path=report_path, progress=progress)
    if report_path is not None:  # after run_staged: its rows name archive entries, not the temp folder
        from .emit.write import write_atomic

        rows = (ranked(batch.moves) if settings.all_ptp else batch.moves) + failed_file_rows(batch.files)
        write_atomic(Path(report_path), report_csv(rows))
        _write_summary(report_path, paths, batch)
    return batch


def _write_summary(report_path, paths, batch: Batch) -> None:
    """The per-backup summary beside the report (``<stem>.summary.csv``), each root named as given."""
    from .emit.write import write_atomic
    from .report.potential import summary_csv, summary_path

    if len(batch.potential) == len(paths):  # the staged roots of archives, named as the user gave them
        for potential, given in zip(batch.potential, paths, strict=True):
            potential.root = str(given)
    write_atomic(summary_path(report_path), summary_csv(batch.potential))


def _run_batch(paths, outdir, settings: Settings, config=None, n_jobs=None, scheduler=None,
               report_path=None, progress=True) -> Batch:
    from .backup.archive import begin_output, end_output
    from .emit.write import copy_file_atomic, write_atomic

    batch = Batch()
    paths = [Path(p) for p in paths]
    out = None if settings.dry_run or outdir is None else check_output(Path(outdir), paths)
    if report_path is not None:
        report = Path(report_path).resolve()
        if any(Path(p).is_dir() and _inside(report, Path(p).resolve()) for p in paths):
            raise OutputError(f"--report {report_path} must not be inside an input folder")
    if config is not None and not Path(config).is_file():
        raise OutputError(f"--config {config}: no such file")
    files = collect_inputs(paths, batch.warnings)
    if report_path is not None and Path(report_path).resolve() in {f.path.resolve() for f in files}:
        raise OutputError(f"--report {report_path} is an input file; refusing to overwrite it")
    if out is not None and any(_inside(f.path.resolve(), out) for f in files):
        raise OutputError(f"output folder {outdir} holds an input file; choose another -o")
    if not files:
        raise KrlError("no files found in " + ", ".join(map(str, paths)) + " (empty folder?)")
    jobs = program_jobs(files, paths, Path(config) if config else None, settings.hints)
    attach_robots(jobs, paths, settings.robot, batch.warnings)  # the robot each backup tree names
    if not jobs:  # nothing krlopt can do (cli.md: exit 2), and nothing is written
        raise KrlError("no KRL programs (.src/.sub) found in " + ", ".join(map(str, paths)))
    outcomes = run_jobs(jobs, settings, n_jobs=n_jobs, scheduler=scheduler, progress=progress)
    outputs: dict[str, bytes] = {}
    for outcome in outcomes:
        batch.moves.extend(outcome.moves)
        batch.files.extend(outcome.files)
        outputs.update(outcome.outputs)
    batch.errors.extend(f"{where(f.error)}: {f.error.get('message')}" for f in batch.files if f.error)
    if out is not None:
        for fr in batch.files:
            fr.output = str(out / fr.file) if fr.file else None
        begin_output(out)  # a marker file until the last file is written
        _write_outputs(out, files, jobs, outputs, batch, copy_file_atomic, write_atomic)
        end_output(out)
    batch.summary = summary_of(batch.moves, batch.files)  # the report is written by run_batch
    if report_path is not None:
        from .report.potential import batch_potential

        batch.potential = batch_potential(paths, jobs, batch.moves, settings, config)
    failed = batch.summary["failed"] + batch.summary["files_failed"]
    done = len(batch.files) - batch.summary["files_failed"]
    batch.exit_code = 0 if not failed else (1 if done > 0 or batch.summary["optimized"] else 2)
    return batch
