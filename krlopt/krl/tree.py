"""One backup tree's index: its global points, ``$config.dat``, and routine summaries across files.

Built once per input root (:func:`build_tree`) and handed to every program of the tree (it is
picklable, so batch workers get it with their job). It holds what the start analysis of one
program needs from the others: the summaries and entry positions of every routine
(:mod:`krlopt.krl.flow`, computed over all ``.src`` files together), the point declarations of
every module (a callee can end at a point of its own ``.dat``), the ``GLOBAL`` points of any
``.dat``, and the points of ``$config.dat`` (``XHOME``, ``HOME``...), wherever it is in the tree
or given with ``--config``. :func:`find_point` looks a point up the way the controller does:
the program's own data, then global data, then ``$config.dat``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import KrlError
from .discover import backups_in, discover_all, find_config
from .flow import Engine, FlowResults, Module, Unparsed, module_id, motion_frames, tree_finder
from .hints import Hints, HintsError, apply_move_facts, find_hints, load_hints
from .model import Aggregate, Declaration, Program

POINT_TYPES = {"E6POS", "E6AXIS", "POS", "AXIS", "FRAME"}
_CONFIG_POINT = re.compile(r"^[ \t]*(?:DECL[ \t]+)?(?:GLOBAL[ \t]+)?(?:E6AXIS|E6POS|AXIS|POS|FRAME)[ \t]+"
                           r"([$A-Za-z_][\w$]*)", re.I | re.M)
_INDEXED = re.compile(r"([$A-Za-z_][\w$]*)\s*\[\s*(\d+(?:\s*,\s*\d+)*)\s*\]")


@dataclass
class TreeIndex:
    """What the start analysis and the point look-up of one program need from its tree."""

    roots: list[Path] = field(default_factory=list)
    modules: set[str] = field(default_factory=set)  # module ids (resolved .src paths)
    flow: FlowResults = field(default_factory=FlowResults)  # the flow analysis of all its .src files
    local_points: dict[str, frozenset] = field(default_factory=dict)  # module id -> its point names
    points: dict[str, dict[str, list[Declaration]]] = field(default_factory=dict)  # module id -> NAME
    global_points: dict[str, list[Declaration]] = field(default_factory=dict)  # GLOBAL in any .dat
    configs: list[Path] = field(default_factory=list)  # the $config.dat files of the tree
    config_override: Path | None = None  # --config
    config_names: frozenset = frozenset()  # point names declared in the $config.dat files
    config_points: dict[str, dict[str, list[Declaration]]] = field(default_factory=dict)  # path -> NAME
    # (file, line, message) of the project file's entries without ``backup`` that name what this
    # tree does not have (build_tree(check="scoped"): an error only when no backup has it)
    hint_problems: list = field(default_factory=list)

    @property
    def global_point_names(self) -> frozenset:
        return frozenset(self.global_points) | self.config_names

    def config_table(self, path: Path) -> dict[str, list[Declaration]]:
        """The points of one $config.dat (parsed on first use: it is the largest file)."""
        key = str(path)
        if key not in self.config_points:
            try:
                self.config_points[key] = _table(parsed_dat(path).declarations, lambda d: True)
            except (KrlError, OSError):
                self.config_points[key] = {}
        return self.config_points[key]

    def config_for(self, path) -> Path | None:
        """The $config.dat of the program at ``path``: --config, the nearest up the tree, or the
        tree's only one (backups flattened to one folder name it R1__System__$config.dat)."""
        if self.config_override is not None:
            return self.config_override
        if path is not None:
            near = find_config(Path(path), self.roots) if self.roots else None
            if near is not None:
                return near
        if len(self.configs) == 1:
            return self.configs[0]
        if self.configs and path is not None:  # several robots: the one sharing most of the path
            parts = Path(path).resolve().parts
            return max(self.configs, key=lambda c: sum(1 for a, b in zip(parts, c.resolve().parts,
                                                                         strict=False) if a == b))
        return None


_DATS: dict = {}  # (path, mtime, size) -> DatFile or the KrlError: the blockers' re-runs read each once
_DATS_KEPT = 512


def parsed_dat(path):
    """``parse_dat(path)``, kept while the file is unchanged: the ranking of the blockers builds a
    backup's tree up to ten times more, and a $config.dat or a large .dat is most of its parse
    time (the DatFile is not changed by its readers)."""
    from .parse import parse_dat

    stat = Path(path).stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key not in _DATS:
        if len(_DATS) >= _DATS_KEPT:
            _DATS.clear()
        try:
            _DATS[key] = parse_dat(path)
        except KrlError as exc:
            _DATS[key] = exc
    hit = _DATS[key]
    if isinstance(hit, KrlError):
        raise hit
    return hit


_FAILED: dict = {}  # (path, mtime, size) -> the KrlError of a .src that does not parse


def _parse_src(path) -> Program:
    """``parse_src(path)``; a file that does not parse is not read again while it is unchanged
    (the ranking of the blockers builds a backup's tree up to ten times more)."""
    from .parse import parse_src

    stat = Path(path).stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key in _FAILED:
        raise _FAILED[key]
    try:
        return parse_src(path)
    except KrlError as exc:
        if len(_FAILED) >= _DATS_KEPT:
            _FAILED.clear()
        _FAILED[key] = exc
        raise


def _table(decls, keep) -> dict[str, list[Declaration]]:
    types: dict[str, str] = {}
    out: dict[str, list[Declaration]] = {}
    for d in decls:
        if d.type_name:
            types.setdefault(d.name.upper(), d.type_name)
    for d in decls:
        type_name = d.type_name or types.get(d.name.upper(), "")
        if type_name.upper() not in POINT_TYPES or not keep(d):
            continue
        if not d.type_name:
            d = Declaration(d.name, type_name, d.value, d.text, d.span, d.is_global, d.is_const,
                            d.array_dims, d.index)
        key = d.name.upper() if d.index is None else f"{d.name.upper()}[{','.join(map(str, d.index))}]"
        out.setdefault(key, []).append(d)
    return out


def build_tree(paths, config: Path | None = None, programs: list[Program] | None = None,
               hints: Hints | None = None, check: str = "all") -> TreeIndex:
    """The index of the trees below ``paths``; ``programs`` already parsed are used as they are
    (scan parses every file anyway) and get their starts analysed with the whole tree (and
    ``tree`` set), the others are parsed here. A .src that does not parse is left out of the
    analysis (the command reports it where it parses it), but the routines it names may be
    called from it: they are entered from a place not known (flow.Unparsed). ``hints``: the
    project file's facts (default: the krlopt.toml of the only root, when there is one), checked
    against the tree (:class:`~krlopt.krl.hints.HintsError`); ``check="scoped"``: only the
    entries naming a ``backup`` must fit this tree, the problems of the others are kept in
    ``hint_problems`` (one backup of several: such an entry may be about another)."""

    found = discover_all(paths)
    index = TreeIndex(roots=[Path(p) for p in paths], configs=list(found.configs),
                      config_override=Path(config) if config else None)
    by_src = {str(Path(p.src.path).resolve()): p for p in programs or [] if p.src is not None}
    parsed: list[Program] = []
    unparsed: list[Unparsed] = []
    for files in found.programs:
        program = by_src.get(str(files.src.resolve())) if files.src is not None else None
        if program is None:
            try:
                program = _parse_src(files.src) if files.src is not None else Program(files.name, None, None)
                if files.dat is not None:
                    program.dat = parsed_dat(files.dat)
            except KrlError as exc:
                if files.src is not None:
                    unparsed.append(Unparsed.read(files.src, _short(exc)))
                continue
        parsed.append(program)
    globals_: list[Declaration] = []
    for program in parsed:
        decls = (program.dat.declarations if program.dat is not None else []) + program.src_declarations
        globals_ += [d for d in decls if d.is_global]
        if program.src is not None:
            mid = module_id(program)
            table = _table(decls, lambda d: True)
            index.points[mid] = table
            index.local_points[mid] = frozenset(k.split("[")[0] for k in table) | frozenset(
                d.name.upper() for d in decls)
    index.global_points = _table(globals_, lambda d: True)
    config_names = set()
    for path in ([index.config_override] if index.config_override else index.configs):
        try:
            config_names |= {m.group(1).upper() for m in _CONFIG_POINT.finditer(
                Path(path).read_text(encoding="latin-1"))}
        except OSError:
            continue
    index.config_names = frozenset(config_names)
    names = index.global_point_names
    modules = [Module(module_id(p), p.name, p.routines, index.local_points.get(module_id(p)), names,
                      motion_frames(p, tree_finder(index, p))) for p in parsed if p.src is not None]
    if hints is None and len(paths) == 1 and (found_hints := find_hints(paths[0])) is not None:
        hints = load_hints(found_hints)
    engine = Engine(modules, in_tree=True, unparsed=tuple(unparsed), hints=hints or None)
    if hints:
        problems = tree_problems(hints, engine, index, parsed)
        if check == "scoped":
            index.hint_problems = [(hints.path, f.cause.line, m) for f, m in problems if f.backup is None]
            problems = [(f, m) for f, m in problems if f.backup is not None]
        if problems:
            raise HintsError([(hints.path, f.cause.line, m) for f, m in problems])
    index.modules = {m.id for m in modules}
    index.flow = engine.results()
    engine.analyse(index.flow.entries)  # the starts of every program parsed here, with the whole tree
    for program in parsed:
        program.tree = index
        apply_move_facts(program, hints)
    return index


def check_against_tree(hints: Hints, engine: Engine, index: TreeIndex, parsed: list[Program]) -> None:
    """Every routine, point, interrupt and move the project file names exists in the tree."""
    problems = tree_problems(hints, engine, index, parsed)
    if problems:
        raise HintsError([(hints.path, f.cause.line, m) for f, m in problems])


def tree_problems(hints: Hints, engine: Engine, index: TreeIndex, parsed: list[Program]) -> list:
    """(fact, message) of every routine, point, interrupt and move the project file names that
    the tree does not have."""
    from .cfg import build_cfg, called_in
    from .hints import _path_ends_with

    routines = {r.name.upper() for _, r in engine.routines.values()}
    called = set()
    for mod, r in engine.routines.values():
        for node in build_cfg(r.name, r.body, r.span.line, r.span.end_line).nodes:
            text = called_in(node.stmt) if node.stmt is not None and node.kind != "motion" else ""
            called |= {name for name, *_ in engine.calls_in(mod, text, node.line)}
    handlers = {(n, h.upper()) for table in engine.handlers.values() for n, h in table.items()}
    called |= {h for _, h in handlers}
    points = set(index.global_point_names) | {n for names in index.local_points.values() for n in names}
    problems = []

    def bad(fact, message):
        problems.append((fact, message))

    def point_ok(name):
        return name.split("[")[0].strip().upper() in points

    for fact in hints.calls:
        if fact.name not in called and fact.name not in routines:
            bad(fact, f"[[call]] {fact.name}: no routine of that name is called in the tree")
        if fact.ends and not point_ok(fact.ends):
            bad(fact, f"[[call]] {fact.name}: ends = {fact.ends!r} is not a point declared in the tree")
    for fact in hints.starts:
        mods = [mod.id for mod, r in engine.routines.values() if r.name.upper() == fact.routine
                and (fact.file is None or _path_ends_with(mod.id, fact.file))]
        if not mods:
            where = f" in a file ending with {fact.file!r}" if fact.file else ""
            bad(fact, f"[[start]] {fact.routine}: no routine of that name{where} is in the tree")
        if fact.point and not point_ok(fact.point):
            bad(fact, f"[[start]] {fact.routine}: point = {fact.point!r} is not a point declared in the tree")
    for fact in hints.interrupts:
        numbers = {n for n, _ in handlers}
        if fact.number not in numbers:
            bad(fact, f"[[interrupt]] {fact.number}: no INTERRUPT DECL {fact.number} is in the tree")
        elif fact.routine and (fact.number, fact.routine) not in handlers:
            bad(fact, f"[[interrupt]] {fact.number}: its handler in the tree is not {fact.routine}()")
    for fact in hints.speeds:
        if fact.routine not in called and fact.routine not in routines:
            bad(fact, f"[[speed]] {fact.routine}: no routine of that name is called in the tree")
    for fact in hints.moves:
        found = [p for p in parsed if p.src is not None
                 and _path_ends_with(str(Path(p.src.path).resolve()), fact.file)]
        if not found:
            bad(fact, f"[[move]] file = {fact.file!r}: no .src of the tree ends with it")
        elif not any(m.line == fact.line for p in found for m in p.motions):
            bad(fact, f"[[move]] {fact.file}:{fact.line}: no motion at that line")
    return problems


def _short(exc: KrlError) -> str:
    """Why a file does not parse, for a reason: its line and the message's first line."""
    message = getattr(exc, "message", str(exc)).splitlines()[0] if str(exc) else type(exc).__name__
    line = getattr(getattr(exc, "location", None), "line", None)
    return f"line {line}: {message}" if line else message


def trees_by_src(paths, config: Path | None = None, programs: list[Program] | None = None,
                 hints: Hints | None = None) -> dict:
    """The tree index of each backup (:func:`~krlopt.krl.discover.backups_in`: an input root, or
    each of the backups one root holds, built once each), by the resolved path of the .src
    files below it: what scan and the batch hand to each program. ``hints`` (--hints) applies
    to every root; without it each root's own krlopt.toml does (else each backup's own). In a
    root of several backups an entry holds in the backups its ``backup`` names (all without
    it), and is an error only when it fits none."""
    out: dict[Path, TreeIndex] = {}
    for root in paths:
        for unit, tree in backup_trees(root, config, programs, hints):
            for files in discover_all([unit]).programs:
                if files.src is not None:
                    out.setdefault(files.src.resolve(), tree)
    return out


def root_hints(root, hints: Hints | None = None) -> Hints | None:
    """The facts for an input root: ``hints`` (--hints), else the root's krlopt.toml, else None."""
    if hints is not None:
        return hints
    found = find_hints(root)
    return load_hints(found) if found is not None else None


def backup_trees(root, config: Path | None = None, programs: list[Program] | None = None,
                 hints: Hints | None = None) -> list[tuple[Path, TreeIndex]]:
    """(backup folder, its tree index) of each backup of one input root (see :func:`trees_by_src`)."""
    units = backups_in(root)
    if len(units) == 1:
        return [(Path(root), build_tree([root], config, programs, hints))]
    facts = root_hints(root, hints)
    if facts:
        names = [str(u.resolve()) for u in units]
        from .hints import _path_ends_with

        stray = [f for f in facts.scoped() if not any(_path_ends_with(n, f.backup) for n in names)]
        if stray:
            known = ", ".join(repr(u.relative_to(root).as_posix()) for u in units)
            raise HintsError([(facts.path, f.cause.line, f"backup = {f.backup!r} is not a backup of "
                               f"{root} (its backups: {known})") for f in stray])
    out = []
    for unit in units:
        if facts:
            out.append((unit, build_tree([unit], config, programs, facts.for_backup(unit), check="scoped")))
        else:  # no file at the root: each backup's own krlopt.toml, if it has one
            out.append((unit, build_tree([unit], config, programs)))
    if facts:
        lines = [{(p[1], p[2]) for p in tree.hint_problems} for _, tree in out]
        unused = set.intersection(*lines) if lines else set()
        if unused:
            raise HintsError([(facts.path, line, message) for line, message in sorted(unused, key=str)])
    return out


def _split(name: str) -> tuple[str, tuple[int, ...] | None]:
    m = _INDEXED.fullmatch(name.strip())
    if m:
        return m.group(1).upper(), tuple(int(x) for x in m.group(2).replace(" ", "").split(","))
    return name.strip().upper(), None


def _pick(table: dict[str, list[Declaration]] | None, key: str) -> Declaration | None:
    hits = (table or {}).get(key) or []
    with_value = [d for d in hits if isinstance(d.value, Aggregate)]
    return (with_value or hits or [None])[-1]


def find_point(program: Program, name: str, scope: str | None = None) -> Declaration | None:
    """The declaration of point ``name`` (``XP1``, ``P[3]``) as the controller finds it: in the
    module ``scope`` (default: the program's own .dat and .src), then ``GLOBAL`` data of the
    tree, then the program's ``$config.dat``."""
    base, idx = _split(name)
    key = base if idx is None else f"{base}[{','.join(map(str, idx))}]"
    tree: TreeIndex | None = program.tree
    own = scope is None or scope == module_id(program)
    if own:
        if idx is None:
            decl = program.find_point(base)
            if decl is not None:
                return decl
        else:
            decls = (program.dat.declarations if program.dat is not None else []) + program.src_declarations
            hit = _pick(_table(decls, lambda d: d.index == idx and d.name.upper() == base), key)
            if hit is not None:
                return hit
    elif tree is not None and (hit := _pick(tree.points.get(scope), key)) is not None:
        return hit
    if tree is None:
        return None
    if (hit := _pick(tree.global_points, key)) is not None:
        return hit
    config = tree.config_for(program.src.path if program.src is not None else None)
    return _pick(tree.config_table(config), key) if config is not None else None


def with_edits(agg: Aggregate, edits: tuple, type_name: str | None) -> Aggregate:
    """A copy of ``agg`` with the fields assigned in code (``xP.Z = 500``) replaced."""
    fields = dict(agg.fields)
    for name, value in edits:
        key = next((k for k in fields if k.upper() == name), name)
        fields[key] = value
    return Aggregate(fields, agg.type_name or type_name, agg.span)
