"""`krlopt scan PATH...`: programs, motions, flags and whether start/end are known."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import click

from ..errors import KrlError, error_record, where
from ..jointspace import MAX_CHAIN, origin_motion, resolve_end, resolve_start, speed_unknown, vel_percent
from ..krl.blockers import MoveState, rank
from ..krl.blockers import describe as describe_cause
from ..krl.config import load_config
from ..krl.discover import backups_in, discover_all, find_config
from ..krl.flow import Pos, analyse_program
from ..krl.hints import Hints, HintsError, find_hints, load_hints, parse_hints
from ..krl.model import Aggregate, Motion, Program
from ..krl.parse import parse_dat, parse_src
from ..krl.tree import build_tree, find_point, trees_by_src
from ..robot.description import load_robot
from ..selection import selected_motions
from ._common import clip, json_dumps

_AXIS_TYPES = {"E6AXIS", "AXIS"}
_POSE_TYPES = {"E6POS", "POS", "FRAME"}
FIELDS = ("line", "kind", "target", "flagged", "start_known", "end_known", "end", "reason",
          "start_point", "start_line", "start_candidates")


def end_of(program: Program, motion: Motion) -> tuple[bool, str | None, str | None]:
    """(end known, "axis" | "via IK" | None, reason when not known) of a motion's target."""
    literal = motion.target_literal
    if motion.kind.endswith("_REL"):  # known where the position before it and its offset are
        value = motion.target_value
        if isinstance(value, Pos) and value.kind in ("point", "literal") and value.rel:
            return True, "relative", None
        why = f": {value.text()}" if isinstance(value, Pos) else ""
        return False, None, f"relative target{why}"
    if literal is not None:
        return _end_of_aggregate(literal, "literal target")
    if not motion.target:
        return False, None, "no target"
    value = motion.target_value
    if isinstance(value, Pos):  # the target variable is assigned in code before the move
        if value.kind == "literal":
            return _end_of_aggregate(value.literal, f"{motion.target} (= {value.label})")
        if value.kind == "composed":  # A : B of constants: a Cartesian pose
            return True, "via IK", None
        if value.kind != "point":
            return False, None, f"target {motion.target}: {value.text()}"
        decl = find_point(program, value.ref, value.scope)
    else:
        decl = find_point(program, motion.target)
    if decl is None:
        return False, None, f"target {motion.target} is not a declared point"
    if decl.type_name in _AXIS_TYPES:
        return True, "axis", None
    if decl.type_name in _POSE_TYPES:
        return True, "via IK", None
    if isinstance(decl.value, Aggregate):
        return _end_of_aggregate(decl.value, f"{decl.type_name} {decl.name}")
    return False, None, f"target {motion.target} is a {decl.type_name}, not a point"


def _end_of_aggregate(agg: Aggregate, what: str):
    if all(agg.number(f"A{i}") is not None for i in range(1, 7)):
        return True, "axis", None
    if all(agg.number(k) is not None for k in "XYZ"):
        return True, "via IK", None
    return False, None, f"{what} is incomplete"


def _joint_space(desc, program, motion, config, start_known, end_known, reasons):
    """Start/end known in joint space (IK with S/T, tool, base); reasons appended when not. The
    end resolves near the start where the start resolves, as optimize resolves the move
    (jointspace.resolve_move): a Cartesian target without Status and Turn keeps the start's
    configuration (before, scan called it ambiguous while optimize took the nearest)."""
    known = {"start": start_known, "end": end_known}
    near = None
    for what, resolve in (("start", resolve_start), ("end", resolve_end)):
        if known[what]:
            try:
                point = resolve(desc, program, motion, config) if what == "start" else resolve(
                    desc, program, motion, config, near=near)
                near = point.axes if what == "start" else near
            except KrlError as exc:
                known[what] = False
                reasons.append(f"{what}: {getattr(exc, 'message', str(exc))}")
    return known["start"], known["end"]


def scan_paths(paths, all_ptp: bool = False, robot: str | None = None, config_path=None,
               warnings: list[str] | None = None, hints_path=None, blockers: bool = False) -> dict:
    """The scan document ``{"programs": [...], "errors": [...]}`` for files/folders ``paths``.

    Start and end count as known when they can be put into joint space: axis points as they
    are, Cartesian points through inverse kinematics with their Status/Turn and the tool and
    base from ``$config.dat`` (``config_path``, else found in the backup tree). ``hints_path``:
    the project file (default: each root's krlopt.toml). ``blockers``: add ``blockers`` and
    ``resolvable`` (:mod:`krlopt.krl.blockers`, re-running the analysis per hint).
    """
    from ..backup.identify import TreeRobots, description_for, robot_label

    load_robot(robot)  # a bad --robot is an error before any file is read
    found = discover_all(paths)
    trees = TreeRobots(paths, robot, warnings if warnings is not None else [])
    if warnings is not None:
        warnings.extend(f"{link}: symbolic link, not followed" for link in found.symlinks)
    configs: dict = {}
    programs, errors = [], []
    checks = []  # (program, motion, end known, end reason, desc, config) of each PTP move, for blockers
    for missing in found.missing:
        errors.append({"file": str(missing), "line": None, "column": None,
                       "message": "no such file or folder"})
    parsed = []
    for files in found.programs:
        program = None
        if files.src is not None:
            try:
                program = parse_src(files.src)
            except KrlError as exc:
                errors.append(error_record(exc, files.src))
        if files.dat is not None:
            try:
                dat = parse_dat(files.dat)
            except KrlError as exc:
                if files.src is None and files.dat.name.startswith("$") and warnings is not None:
                    warnings.append(f"{exc} (a system file: the programs are not affected)")
                else:
                    errors.append(error_record(exc, files.dat))
                dat = None
            if program is None and files.src is None:
                program = Program(name=files.name, src=None, dat=dat)
            elif program is not None:
                program.dat = dat
        if program is not None:
            parsed.append((files, program))
    hints = load_hints(hints_path) if hints_path else None
    indexes = trees_by_src(paths, config_path, [p for _, p in parsed], hints)
    labels = _backup_labels(paths, indexes)
    for files, program in parsed:
        index = indexes.get(files.src.resolve()) if files.src is not None else None
        if index is not None and program.tree is not index:  # build_tree analysed those it was given
            program.tree = index
            analyse_program(program, index)
        config = _config(files, paths, config_path, configs, errors, index)
        tree = trees.of(files.src or files.dat)  # the robot its backup names (IK with its limits)
        desc, notes = description_for(None if tree.skip_reason else tree, robot)
        motions = []
        chosen = {id(m) for m in selected_motions(program, all_ptp)}  # what optimize would work on
        for m in program.motions:
            flagged = id(m) in chosen
            if m.flag is not None and m.flag.error is not None:  # optimize fails this move alone
                errors.append(error_record(m.flag.error, files.src))
            end_known, end, end_reason = end_of(program, m)
            reasons = [r for r in (None if m.start.known else m.start.reason, end_reason) if r]
            start_known, end_known = _joint_space(desc, program, m, config, m.start.known, end_known,
                                                  reasons)
            if m.is_ptp:
                end_why = next((r for r in reasons if r.startswith("end: ")), f"end: {end_reason}")
                checks.append((files, program, m, end_known, end_why, desc, config))
            speed_why = speed_unknown(m) if m.is_ptp else None
            if speed_why:
                reasons.append(speed_why)
            motions.append({"line": m.line, "kind": m.kind, "target": m.target if m.target else _literal(m),
                            "flagged": flagged, "start_known": start_known, "end_known": end_known,
                            "end": end if end_known else None, "reason": "; ".join(reasons),
                            **start_fields(m), "speed_known": speed_why is None,
                            "vel_percent": None if speed_why or not m.is_ptp else vel_percent(program, m)})
        programs.append({"name": program.name, "src": str(files.src) if files.src else None,
                         "dat": str(files.dat) if files.dat else None, "motions": motions,
                         "data_only": files.src is None,
                         "robot": tree.label if tree.skip_reason else robot_label(desc, notes, tree),
                         "robot_skip_reason": tree.skip_reason,
                         "backup": labels.get(id(index)) if index is not None else None})
    doc = {"programs": programs, "errors": errors}
    if blockers:
        doc.update(_blockers(paths, config_path, [p for _, p in parsed], checks, hints_path, indexes))
        for entry in doc["backups"]:
            moves = [m for p in programs if p["src"] and p.get("backup") == entry["backup"]
                     and _under(p["src"], entry["folder"])
                     for m in p["motions"] if m["kind"] in ("PTP", "SPTP")]
            entry.update(moves_found=len(moves), end_known=sum(m["end_known"] for m in moves),
                         start_known=sum(m["end_known"] and m["start_known"] for m in moves))
    return doc


def _under(path, folder) -> bool:
    inside = Path(folder).resolve()
    return inside in (Path(path).resolve(), *Path(path).resolve().parents)


def _backup_labels(paths, indexes) -> dict:
    """id(tree index) -> its backup's folder below the input root, for the trees of roots that
    hold several backups (:func:`~krlopt.krl.discover.backups_in`)."""
    out = {}
    for tree in {id(t): t for t in indexes.values()}.values():
        unit = Path(tree.roots[0])
        for root in paths:
            if Path(root).is_dir() and unit.resolve() != Path(root).resolve() and _under(unit, root):
                out[id(tree)] = unit.resolve().relative_to(Path(root).resolve()).as_posix()
    return out


def _start_proposals(tree, motions):
    """``suggest(routine)`` for the [[start]] hints: the point the program itself suggests for
    where ``routine`` is entered: the one the other paths to its unknown starts come from
    (most often), else the HOME of $config.dat, else the one point the routine ends at."""
    from collections import Counter

    from ..krl.causes import Kind

    declared = set(tree.global_point_names) | {n for names in tree.local_points.values() for n in names}
    tally: dict[str, Counter] = {}
    for m in motions:
        entries = {c.root().subject.upper() for c in m.start.causes if c.root().kind is Kind.ENTRY}
        for name in entries:
            tally.setdefault(name, Counter()).update(c for c in m.start.candidates if c.upper() in declared)
    home = next((h for h in ("XHOME", "HOME") if h in tree.config_names), None)

    def suggest(name: str):
        if tally.get(name.upper()):
            point, _ = max(tally[name.upper()].items(), key=lambda kv: (kv[1], kv[0]))
            return point, "where the other paths to its first moves come from: the program suggests it"
        if home is not None:
            return home, ("the HOME of $config.dat, where a program started by the operator or a BCO run "
                          "begins")
        if (end := _single_end(tree, name)) is not None:
            return end, "where it ends: a program run in a cycle starts where the last cycle left the robot"
        return None

    return suggest


def _single_end(tree, name: str) -> str | None:
    """The one position every routine called ``name`` of the tree ends at: a named point, or an
    axis literal ``{A1 ..,A6 ..}`` (None: several, a Cartesian literal, or not known)."""
    if tree is None:
        return None
    ends = set()
    for rid, summary in tree.flow.summaries.items():
        if rid.rsplit("::", 1)[-1] == name.upper():
            ends |= {(p.kind, p.ref or p.key, p.edits + p.rel) for p in summary}  # edited, moved: not it
    [(kind, point, edits)] = ends if len(ends) == 1 else [(None, None, None)]
    if kind == "literal" and not edits and all(f"A{i} " in point for i in range(1, 7)):
        return point  # an axis literal: the [[start]] entry gives it as axes
    declared = set(tree.global_point_names) | {n for names in tree.local_points.values() for n in names}
    return point if kind == "point" and not edits and point.split("[")[0].upper() in declared else None


def _blockers(paths, config_path, programs, checks, hints_path, indexes) -> dict:
    """``blockers`` (ranked, :func:`krlopt.krl.blockers.rank`), ``resolvable`` (PTP moves with
    start, end and speed known) and ``backups`` (the same per backup, :func:`backup_blockers`)
    of the input roots."""
    out, resolvable, backups = [], 0, []
    for root in paths:
        for entry in backup_blockers(root, config_path, programs, checks, hints_path, indexes):
            backups.append(entry)
            resolvable += entry["resolvable"]
            extra = {**({"root": str(root)} if len(paths) > 1 else {}),
                     **({"backup": entry["backup"]} if entry["backup"] is not None else {})}
            out += [{**b, **extra} for b in entry["blockers"]]
    return {"blockers": out, "resolvable": resolvable, "backups": backups}


def _start_key(program, m) -> tuple:
    """What resolving ``m``'s start in joint space depends on: its start and, for a start
    without Status and Turn, those of the motions it is resolved near (jointspace.MAX_CHAIN)."""
    out, seen = [], set()
    while m is not None and id(m) not in seen and len(out) <= MAX_CHAIN:
        seen.add(id(m))
        info = m.start
        out.append((id(m), info.known, info.point, info.label, info.scope, info.edits, info.relative,
                    info.composed))
        m = origin_motion(program, m) if info.known and not info.relative else None
    return tuple(out)


def _state(m, program, desc, config, suggest, cache: dict, backup: str | None = None) -> MoveState:
    """One PTP move after a run: resolvable, or every cause blocking its start, speed and end
    (``backup``: the proposed entries name it). Start and end are put into joint space as scan
    does (the end near the start), again after each run: an end without Status and Turn is known
    once its start is."""
    def describe(cause, suggest):
        key, text, hint = describe_cause(cause, suggest)
        return key, text, _scope(hint, backup)

    causes = [describe(c, suggest) for c in (m.start.causes if not m.start.known else ())]
    if not m.start.known and not m.start.causes:
        causes.append((("start", m.start.reason.split(":")[0]), m.start.reason, None))
    axes = None
    if m.start.known:
        key = _start_key(program, m)
        if key not in cache:
            try:
                cache[key] = (resolve_start(desc, program, m, config).axes, None)
            except KrlError as exc:
                cache[key] = (None, f"start: {getattr(exc, 'message', str(exc))}")
        axes, why = cache[key]
        if why:
            causes.append((("start in joint space", why), why, None))
    if speed_unknown(m) is not None:
        causes += [describe(c, suggest) for c in m.speed.causes] or [(("speed", m.speed.reason),
                                                                    m.speed.reason, None)]
    end_known, _, end_reason = end_of(program, m)
    end_why = f"end: {end_reason}"
    if end_known:
        key = ("end", id(m), m.target_value, None if axes is None else tuple(axes))
        if key not in cache:
            try:
                resolve_end(desc, program, m, config, near=axes)
                cache[key] = None
            except KrlError as exc:
                cache[key] = f"end: {getattr(exc, 'message', str(exc))}"
        end_known, end_why = cache[key] is None, cache[key]
    if not end_known:
        causes.append((("end", end_why), end_why, None))
    return MoveState(not causes, causes, bool(end_known and axes is not None))


def _scope(hint: str | None, backup: str | None) -> str | None:
    """A proposed entry that holds in one backup of several: ``backup = "..."`` after its header."""
    if hint is None or backup is None:
        return hint
    head, rest = hint.split("\n", 1)
    return f'{head}\nbackup = "{backup}"\n{rest}'


def backup_blockers(root, config_path, programs, checks, hints_path, indexes) -> list[dict]:
    """Per backup of the input ``root`` (:func:`~krlopt.krl.discover.backups_in`): ``{"backup":
    its folder below the root (None when the root is one backup), "moves_found", "end_known",
    "start_known" (of those), "resolvable", "blockers": [...]}``, ranked on the backup alone (its
    re-runs analyse only its own tree). In a root of several backups each proposed entry names
    its ``backup``, so the entries of all backups concatenate into one project file."""
    units = backups_in(root)
    path = hints_path or find_hints(root)
    base = Path(path).read_text(encoding="utf-8") if path else ""
    name = str(path or Path(root) / "krlopt.toml")
    several = len(units) > 1
    out = []
    for unit in units:
        inside = Path(unit).resolve()
        mine = [c for c in checks if c[0].src is not None and indexes.get(c[0].src.resolve()) is not None
                and inside in (c[0].src.resolve(), *c[0].src.resolve().parents)]
        label = Path(unit).relative_to(root).as_posix() if several else None
        own = base
        if several and not path and (found := find_hints(unit)) is not None:  # the backup's own file
            own, name = found.read_text(encoding="utf-8"), str(found)
        cache: dict = {}

        def run(text, unit=unit, mine=mine, name=name, cache=cache, label=label):
            hints = parse_hints(text, name) if text.strip() else Hints()
            if several:
                tree = build_tree([unit], config_path, programs, hints.for_backup(unit) if hints else None,
                                  check="scoped")
            else:
                tree = build_tree([unit], config_path, programs, hints)
            suggest = _start_proposals(tree, [c[2] for c in mine])
            return [_state(c[2], c[1], c[5], c[6], suggest, cache, label) for c in mine]

        ranked, before = rank(run, own)
        out.append({"backup": label, "folder": str(unit), "resolvable": before,
                    "blockers": [b.to_dict() for b in ranked]})
    return out


def start_fields(m: Motion) -> dict:
    """``start_point``, ``start_line`` (None unless known) and ``start_candidates`` of a motion."""
    info = m.start
    point = (info.point or (info.label if info.literal is not None else None)) if info.known else None
    if info.known and info.relative:  # "XP1 moved by {Z 100} (line 5)": not the point XP1 itself
        point = info.label
    return {"start_point": point, "start_line": info.line if info.known else None,
            "start_candidates": list(info.candidates)}


def _config(files, paths, override, cache: dict, errors: list, tree=None):
    """The program's ControllerConfig (None when there is none or it does not read)."""
    path = override or (find_config(files.src or files.dat, paths) if (files.src or files.dat) else None)
    if path is None and tree is not None:
        path = tree.config_for(files.src or files.dat)
    if path is None:
        return None
    if path not in cache:
        try:
            cache[path] = load_config(path)
        except KrlError as exc:
            cache[path] = None
            errors.append(error_record(exc, path))
    return cache[path]


def _literal(m: Motion) -> str | None:
    """The literal target as written, ``{Z 300}`` of ``SLIN_REL {Z 300} C_SPL`` (without the
    approximation or anything else after its closing brace)."""
    if m.target_literal is None:
        return None
    start = m.text.find("{")
    if start < 0:
        return None
    depth, quoted = 0, False
    for i in range(start, len(m.text)):
        ch = m.text[i]
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in "{}":
            depth += 1 if ch == "{" else -1
            if depth == 0:
                return m.text[start:i + 1]
    return m.text[start:].strip()


def _table(doc: dict) -> str:
    rows = [("PROGRAM", "LINE", "KIND", "TARGET", "FLAG", "START", "END", "REASON")]
    for prog in doc["programs"]:
        if prog.get("data_only"):
            rows.append((prog["name"], "-", "DATA", "", "", "", "",
                         f"data only: no .src beside {prog['dat']}"))
        for m in prog["motions"]:
            end = m["end"] if m["end_known"] else "no"
            rows.append((prog["name"], str(m["line"]), m["kind"], clip(m["target"] or "", 32),
                         "yes" if m["flagged"] else "", "yes" if m["start_known"] else "no", end,
                         m["reason"]))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    text = "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths, strict=True)) + "  " + r[-1]
                     for r in rows).rstrip() + "\n"
    return text + blocker_table(doc)


def blocker_table(doc: dict) -> str:
    """"What blocks the most moves": each cause, the moves it blocks, what its hint unlocks;
    per backup when an input root holds several (:func:`backup_blockers`)."""
    if "blockers" not in doc:
        return ""
    total = sum(1 for p in doc["programs"] for m in p["motions"] if m["kind"] in ("PTP", "SPTP"))
    lines = ["", f"What blocks the most moves ({doc['resolvable']} of {total} PTP moves have start, end "
             "and speed known):"]
    backups = [b for b in doc.get("backups", []) if b["backup"] is not None]
    if not backups:
        lines += _blocker_lines(doc["blockers"])
        return "\n".join(lines) + "\n"
    lines.append(f"  ranked per backup ({len(backups)} backups below the input root; each proposed entry "
                 "names its backup, so the entries of all of them go into one krlopt.toml)")
    for b in backups:
        lines += ["", f"  backup {b['backup']}: {b['resolvable']} of {b['moves_found']} PTP moves "
                  f"resolvable; of the {b['end_known']} with a known end, {b['start_known']}"
                  " with a known start"]
        lines += _blocker_lines(b["blockers"])
    return "\n".join(lines) + "\n"


def _blocker_lines(blockers) -> list[str]:
    lines = [] if blockers else ["  nothing"]
    for i, b in enumerate(blockers, start=1):
        after = f", with this and the hints above: {b['unlocks_after']} resolvable" if b["unlocks_after"] \
            is not None else ""
        lines.append(f"{i:3d}. {b['moves']} move(s){after}: {b['cause']}")
        if b["hint"]:
            lines += ["       " + h for h in b["hint"].rstrip("\n").splitlines()]
        else:
            lines.append("       (no project-file entry lifts it)")
    return lines


def _csv(doc: dict) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("program", "src") + FIELDS)
    for prog in doc["programs"]:
        for m in prog["motions"]:
            writer.writerow([prog["name"], prog["src"]] + [
                " ".join(m[k]) if isinstance(m[k], list) else m[k] for k in FIELDS])
    return out.getvalue()


@click.command("scan")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=str))
@click.option("--all-ptp", is_flag=True, help="Select every PTP/SPTP move, not only flagged ones.")
@click.option("--format", "fmt", type=click.Choice(["table", "json", "csv"]), default="table",
              show_default=True, help="Output format on stdout.")
@click.option("--robot", default=None, metavar="NAME|FILE", help="Robot for inverse kinematics.")
@click.option("--config", "config_path", default=None, type=click.Path(exists=True, dir_okay=False),
              help="$config.dat with TOOL_DATA/BASE_DATA [default: found in the backup tree].")
@click.option("--hints", "hints_path", default=None, type=click.Path(exists=True, dir_okay=False),
              help="Project file with facts the code cannot show [default: krlopt.toml at the input root].")
@click.option("--blockers/--no-blockers", default=True, show_default=True,
              help="Rank what blocks the most moves, with the project-file entry that lifts each.")
def command(paths, all_ptp, fmt, robot, config_path, hints_path, blockers) -> None:
    """List the programs under PATH... (files or folders), their motions, which are flagged
    (';@krlopt' above a motion, or all PTP with --all-ptp) and whether each move's start and
    end are known in joint space, with the reason when not. Exit 1 when some files failed.
    """
    from ..backup.archive import stage_inputs

    warnings: list[str] = []
    staged = stage_inputs(paths)  # archives are read in place (unpacked into a private temp folder)
    try:
        try:
            doc = staged.display_all(scan_paths(staged.paths, all_ptp, robot=robot, config_path=config_path,
                                                warnings=warnings, hints_path=hints_path, blockers=blockers))
        except HintsError as exc:
            click.echo(f"Error: {exc}", err=True)
            raise click.exceptions.Exit(2) from None
        warnings = staged.display_all(warnings)
    finally:
        staged.cleanup()
    if fmt == "json":
        click.echo(json_dumps(doc))
    elif fmt == "csv":
        click.echo(_csv(doc), nl=False)
    elif doc["programs"]:  # no header above "no KRL programs found"
        click.echo(_table(doc), nl=False)
    for err in doc["errors"]:
        click.echo(f"Error: {where(err)}: {err['message']}", err=True)
    for warning in warnings:
        click.echo(f"Warning: {warning}", err=True)
    if not doc["programs"]:
        if not doc["errors"]:
            click.echo("Error: no KRL programs found", err=True)
        raise click.exceptions.Exit(2)
    if doc["errors"]:
        raise click.exceptions.Exit(1)
