"""`krlopt revert OUT`: take krlopt's via points out again, giving back the moves' original bytes."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import KrlError, error_record, where
from ._common import CommandError, format_option, json_dumps

EXIT_OK, EXIT_PARTIAL = 0, 1


def _programs(out: Path, program: str | None) -> list[Path]:
    """The .src files of OUT (a folder or one .src), narrowed to ``--program``."""
    if out.is_file():
        files = [out]
    else:
        files = sorted(p for p in out.rglob("*") if p.is_file() and p.suffix.lower() == ".src")
    if program is None:
        return files
    wanted = Path(program)
    hits = [p for p in files if p.resolve() == (out / wanted).resolve() or p.resolve() == wanted.resolve()
            or p.stem.lower() == wanted.stem.lower() and wanted.parent == Path(".")]
    if not hits:
        raise click.UsageError(f"--program {program}: no such .src in {out}")
    return hits


def _check_entries(report: Path) -> list[dict]:
    """The moves a `krlopt check` report (JSON) says to revert: ``{"file", "via_point"}``."""
    try:
        doc = json.loads(report.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CommandError(f"{report}: not a krlopt check report: {exc}") from None
    if not isinstance(doc, dict) or doc.get("report") != "krlopt check":
        raise CommandError(f"{report}: not a krlopt check report (no \"report\": \"krlopt check\")")
    return [m for m in doc.get("moves", []) if m.get("verdict") == "revert" and m.get("via_point")]


def _select(program, vias, path: Path, line, point, everything, entries, rel: str):
    """The via points of one program to take out."""
    from ..emit.revert import RevertError, check_via

    if everything:
        return vias
    if line is not None:
        for v in vias:
            if line in (v.line, v.following.line):
                return [v]
        motion = next((m for m in program.motions if m.line == line), None)
        if motion is None:
            raise RevertError(f"no motion at line {line}", path=path, line=line)
        check_via(program, motion)  # raises with the reason
    if point is not None:
        key = point.upper()
        chosen = [v for v in vias if key in (v.name.upper(), "X" + v.name.upper())
                  or (v.following.target or "").upper() == key]
        return chosen
    names = {e["via_point"].upper() for e in entries
             if Path(e.get("file", "")).as_posix().lower() in (rel.lower(), path.name.lower())}
    return [v for v in vias if "X" + v.name.upper() in names]


@click.command("revert")
@click.argument("out", type=click.Path(exists=True, path_type=Path))
@click.option("--program", default=None, metavar="P",
              help="Only this program of OUT (a path relative to OUT, or its name).")
@click.option("--line", type=click.IntRange(min=1), default=None, metavar="N",
              help="The via point at line N of the program in OUT, or the one before the motion at line N.")
@click.option("--point", default=None, metavar="NAME",
              help="The via point NAME (XViaJustOptUp2 or ViaJustOptUp2), or the one before the motion "
              "to NAME.")
@click.option("--all", "everything", is_flag=True, help="Every via point krlopt wrote.")
@click.option("--from-check", "from_check", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              default=None, metavar="REPORT",
              help="The via points a `krlopt check --report` file marks 'revert'.")
@click.option("--dry-run", is_flag=True, help="Say what would be taken out; write nothing.")
@format_option
def command(out, program, line, point, everything, from_check, dry_run, fmt) -> None:
    """Take the via points krlopt wrote out of the programs in OUT (its output folder or a .src),
    giving back the original bytes of those moves and their .dat.

    Exactly one of --line, --point, --all, --from-check says which. Only via points krlopt wrote
    are taken out (named XViaJustOptUp..., in the form krlopt writes, with its ';krlopt ...: via
    point' record in the .dat); any other line is refused with an error naming file and line.
    Each program's .src and .dat are rewritten atomically; the result is re-parsed and checked.
    """
    from ..emit.revert import revert, via_points
    from ..emit.write import write_atomic
    from ..krl.parse import parse_program

    chosen_modes = sum(x is not None and x is not False for x in (line, point, from_check)) + bool(everything)
    if chosen_modes != 1:
        raise click.UsageError("give exactly one of --line N, --point NAME, --all, --from-check REPORT")
    files = _programs(out, program)
    if line is not None and len(files) != 1:
        raise click.UsageError("--line needs one program: give --program P (or OUT as a .src)")
    entries = _check_entries(from_check) if from_check is not None else []
    results, errors = [], []
    for path in files:
        rel = path.name if out.is_file() else path.relative_to(out).as_posix()
        try:
            prog = parse_program(path)
            vias = via_points(prog, strict=bool(everything or from_check))
            chosen = _select(prog, vias, path, line, point, everything, entries, rel)
            if not chosen:
                if line is not None or (point is not None and len(files) == 1):
                    raise KrlError(f"{path}: no via point krlopt wrote matches "
                                   f"{'line ' + str(line) if line is not None else point!r}")
                continue
            done = revert(prog, chosen)
            if not dry_run:
                write_atomic(prog.src.path, done.src_bytes)  # the .src first: a .dat left behind
                write_atomic(prog.dat.source.path, done.dat_bytes)  # holds only unused data
            results += [{"file": rel, **v.to_dict()} for v in done.removed]
        except KrlError as exc:
            errors.append(error_record(exc, path))
    if point is not None and not results and not errors:
        errors.append({"file": str(out), "line": None, "column": None,
                       "message": f"no via point krlopt wrote matches {point!r}"})
    document = {"removed": results, "dry_run": dry_run, "errors": errors}
    if fmt == "json":
        click.echo(json_dumps(document))
    else:
        verb = "would remove" if dry_run else "removed"
        for r in results:
            click.echo(f"{r['file']}:{r['line']}: {verb} {r['via_point']} (before line {r['move_line']}, "
                       f"{r['move_target'] or 'a literal'})")
        for e in errors:
            click.echo(f"Error: {where(e)}: {e['message']}", err=True)
        click.echo(f"{len(results)} via point(s) {verb}, {len(errors)} error(s)", err=True)
    if errors:
        raise SystemExit(EXIT_PARTIAL if results else 2)
