"""KRL .src/.dat text -> the records of :mod:`krlopt.krl.model` (routines, motions, declarations).

The grammars (``grammars/krl_src.lark``, ``krl_dat.lark``) give the statement structure; this
module turns the tree into records with exact spans into ``SourceFile.text``, attaches inline
forms (folds) and ``;@krlopt`` flags, and runs the start analysis (:mod:`krlopt.krl.flow`).
"""

from __future__ import annotations

import re
from pathlib import Path

from lark import Token, Tree
from lark.exceptions import UnexpectedInput

from ..errors import KrlDataError, KrlSyntaxError
from .cfg import BLOCKS, Stmt, simple_stmt
from .comments import CommentScan, LineTable, is_motion_form, scan_comments
from .fastdat import fast_declarations
from .flow import analyse_program, reanalyse_with_dat
from .grammar import caret_context, parser, syntax_error
from .model import Aggregate, DatFile, Declaration, Motion, Program, Routine, SourceFile, Span
from .source import read_source
from .values import ValueBuilder, parse_aggregate
from .values import split_top as _split_top

# the frame a relative move's Cartesian offsets are in, written last: LIN_REL {X 10} C_DIS #TOOL
_REL_FRAME = re.compile(r"[ \t]*#[ \t]*(TOOL|BASE)[ \t]*$", re.I)
_APPROX = re.compile(r"((?:[ \t]+C_(?:DIS|PTP|VEL|ORI|SPL)\b)+)[ \t]*$", re.I)
_ROUTINE = re.compile(r"(GLOBAL[ \t]+)?(DEFFCT|DEF)[ \t]+(?:[$\w]+[ \t]+(?=[$\w]+[ \t]*\())?([$\w]+)", re.I)
_SIMPLE_NAME = re.compile(r"[$A-Za-z_][\w$]*")
_FOLD_ACT = re.compile(r"^[ \t]*(PDAT_ACT|FDAT_ACT|LDAT_ACT)[ \t]*=[ \t]*([$\w]+)", re.I | re.M)
_BAS_VEL = re.compile(r"BAS[ \t]*\([ \t]*#(?:PTP|CP)_PARAMS[ \t]*,[ \t]*([-+\d.eE]+)", re.I)
_TITLE_VEL = re.compile(r"\bVel[ \t]*=[ \t]*([-+\d.eE]+)", re.I)
_SVEL = re.compile(r"SVEL_JOINT[ \t]*\([ \t]*([-+\d.eE]+)", re.I)


def _text_for_parse(text: str) -> str:
    return text if text.endswith("\n") else text + "\n"


def _parse_tree(grammar: str, src: SourceFile, what: str, text: str | None = None) -> Tree:
    """Parse ``text`` (default: the file's text; a same-length variant keeps every position)."""
    text = _text_for_parse(src.text if text is None else text)
    try:
        return parser(grammar).parse(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, src.text or "\n", src.path, what) from None


def _source(source_or_path, encoding: str | None = None) -> SourceFile:
    if isinstance(source_or_path, SourceFile):
        return source_or_path
    return read_source(source_or_path, encoding)


# ---- top-level splitting of motion arguments -------------------------------------------------

def _find_with(text: str) -> int:
    """Offset of a top-level ``WITH`` keyword in motion arguments, or -1."""
    depth, in_str = 0, False
    for m in re.finditer(r'"|[(\[{]|[)\]}]|\bWITH\b', text, re.I):
        tok = m.group(0)
        if tok == '"':
            in_str = not in_str
        elif in_str:
            continue
        elif tok in "([{":
            depth += 1
        elif tok in ")]}":
            depth -= 1
        elif depth == 0:
            return m.start()
    return -1


def split_motion_args(kind: str, args: str):
    """(target text, aux text, approximation, with clause) of a motion's arguments."""
    approx = None
    m = _APPROX.search(" " + args)
    if m:
        words = m.group(1).split()
        approx = words[-1].upper()
        args = (" " + args)[: m.start()].strip()
    with_at = _find_with(args)
    with_clause = None
    if with_at >= 0:
        with_clause = args[with_at + 4:].strip()
        args = args[:with_at]
    pieces = [p.strip() for p in _split_top(args)]
    pieces = [p for p in pieces if p and not re.match(r"CA\b", p, re.I)]
    aux = None
    if kind.startswith(("CIRC", "SCIRC")) and len(pieces) >= 2:
        aux, target = pieces[0], pieces[1]
    else:
        target = pieces[0] if pieces else None
    return target, aux, approx, with_clause


# ---- .src -------------------------------------------------------------------------------------

class _SrcWalker:
    """Walks a krl_src tree in document order, building routines, motions and statement trees."""

    def __init__(self, src: SourceFile, lines: LineTable, comments: CommentScan):
        self.src, self.lines, self.comments = src, lines, comments
        self.values = ValueBuilder()
        self.routines: list[Routine] = []
        self.declarations: list[Declaration] = []

    def span_of_token(self, tok: Token) -> Span:
        text = str(tok).rstrip()
        return self.lines.span(tok.start_pos, tok.start_pos + len(text))

    def walk(self, tree: Tree) -> None:
        for child in tree.children:
            if isinstance(child, Tree) and child.data == "routine":  # & headers carry nothing
                self.routine(child)

    def routine(self, tree: Tree) -> None:
        head, end = tree.children[0], tree.children[-1]
        m = _ROUTINE.match(str(head))
        if m is None:
            raise KrlSyntaxError("DEF/DEFFCT without a routine name (write DEF NAME( ))", path=self.src.path,
                                 line=head.line, column=head.column,
                                 context=caret_context(self.src.text, head.line, head.column))
        name = m.group(3)
        kind = m.group(2).upper()
        span = self.lines.span(head.start_pos, end.end_pos)
        routine = Routine(name, kind, span, is_global=bool(m.group(1)))
        self.routines.append(routine)
        routine.body = self.body(tree.children[1:-1], routine)

    def body(self, children, routine: Routine) -> list[Stmt]:
        """The statements of a routine body or block part, nested as :class:`Stmt`."""
        out: list[Stmt] = []
        for child in children:
            if child is None or isinstance(child, Token):
                continue
            data = child.data
            if data == "motion":
                out.append(Stmt("motion", child.meta.line, motion=self.motion(child, routine)))
            elif data == "src_declaration":
                self.declarations.extend(declarations_of(child, self.lines, self.values))
            elif data in BLOCKS:
                out.append(self.block(BLOCKS[data], child, routine))
            elif data not in ("trigger", "type_decl", "signal_decl", "ext_decl"):
                tok = child.children[0]
                stmt = simple_stmt(data, str(tok).strip(), tok.line)
                if stmt is not None:
                    out.append(stmt)
        return out

    def block(self, kind: str, tree: Tree, routine: Routine) -> Stmt:
        """A control-flow block: its head line, parts (IF/ELSE, CASE..., body) and end line."""
        kids = tree.children
        head, end = kids[0], kids[-1]
        stmt = Stmt(kind, head.line, str(head).strip(), end_line=end.line if isinstance(end, Token) else None,
                    end_text=str(end).strip() if kind == "repeat" else "")
        if kind in ("if", "switch"):
            inner = [c for c in kids[1:-1] if isinstance(c, Tree) and c.data in ("else_part", "case_part",
                                                                                 "default_part")]
            if kind == "if":
                stmt.parts.append((head.line, "IF", self.body([c for c in kids[1:-1] if c not in inner],
                                                             routine)))
            for part in inner:
                tok = part.children[0]
                stmt.parts.append((tok.line, str(tok).strip(), self.body(part.children[1:], routine)))
        else:
            stmt.parts.append((head.line, str(head).split()[0].upper(), self.body(kids[1:-1], routine)))
        return stmt

    def motion(self, tree: Tree, routine: Routine) -> Motion:
        kw, rest = tree.children
        kind = str(kw).upper()
        args = str(rest) if rest is not None else ""
        end_tok = rest if rest is not None else kw
        stmt = self.span_of_token(Token("X", self.src.text[kw.start_pos:end_tok.end_pos], kw.start_pos))
        rel_frame = None
        if kind.endswith("_REL") and (m := _REL_FRAME.search(args)):  # LIN_REL {X 10} C_DIS #TOOL
            rel_frame, args = m.group(1).upper(), args[:m.start()]
        target, aux, approx, with_clause = split_motion_args(kind, args)
        literal = None
        if target and target.startswith("{"):
            try:
                literal = parse_aggregate(target, str(self.src.path))
            except KrlSyntaxError:
                literal = None
        if target and not literal and not _SIMPLE_NAME.fullmatch(target):
            target = re.sub(r"\s+", " ", target)
        fold = self.enclosing_form(stmt.line)
        inline = fold.inline_form if fold else None
        block = fold.span if fold else self.lines.lines_span(stmt.line, stmt.end_line)
        pdat = fdat = None
        vel = None
        if fold:
            body = self.src.text[fold.span.start:fold.span.end]
            acts = {k.upper(): v for k, v in _FOLD_ACT.findall(body)}
            pdat, fdat = acts.get("PDAT_ACT"), acts.get("FDAT_ACT")
            if m := _TITLE_VEL.search(inline.title):
                vel = float(m.group(1))
            elif m := _BAS_VEL.search(body):
                vel = float(m.group(1))
        if vel is None and with_clause and (m := _SVEL.search(with_clause)):
            vel = float(m.group(1))
        motion = Motion(
            kind=kind,
            target=None if literal is not None else target,
            target_literal=literal,
            aux_point=aux,
            approximation=approx,
            vel_percent=vel,
            pdat=pdat,
            fdat=fdat,
            inline_form=inline,
            statement=stmt,
            block=block,
            routine=routine.name,
            flag=self.comments.flags.pop(block.line - 1, None),
            text=self.src.text[stmt.start:stmt.end],
            rel_frame=rel_frame,
        )
        routine.motions.append(motion)
        return motion

    def enclosing_form(self, line: int):
        """The innermost inline-form fold around ``line`` holding exactly this one motion."""
        best = None
        for fold in self.comments.folds:
            if fold.span.line > line:
                break
            if fold.contains(line) and is_motion_form(fold):
                best = fold
        return best


def declarations_of(tree: Tree, lines: LineTable, values: ValueBuilder) -> list[Declaration]:
    """Declaration records of one ``declaration`` statement (one per declared name)."""
    decl = tree.children[0] if tree.data in ("src_declaration", "dat_declaration") else tree
    mods = {str(t).upper() for t in decl.children if isinstance(t, Token)}
    type_tree = next(c for c in decl.children if isinstance(c, Tree) and c.data.endswith("type_name"))
    type_name = str(type_tree.children[0]).upper()
    start, end = decl.meta.start_pos, decl.meta.end_pos
    span = lines.span(start, end)
    text = lines.text[start:end]
    out = []
    for item in decl.children:
        if not (isinstance(item, Tree) and item.data.endswith("decl_item")):
            continue
        name_tok, dims, value = item.children
        dims_t = None
        if dims is not None:
            dims_t = tuple(int(d) for d in dims.children if isinstance(d, Token) and str(d).isdigit())
        val = values.transform(value) if isinstance(value, Tree) else (_scalar(value) if value else None)
        out.append(Declaration(str(name_tok), type_name, val, text, span,
                               is_global="GLOBAL" in mods, is_const="CONST" in mods, array_dims=dims_t))
    return out


def _scalar(tok: Token):
    return ValueBuilder().transform(Tree("value", [tok])).children[0]


def parse_src(source, encoding: str | None = None) -> Program:
    """A ``.src``/``.sub`` file (SourceFile or path) -> :class:`Program` without a .dat."""
    src = _source(source, encoding)
    tree = _parse_tree("krl_src", src, "KRL source")
    lines = LineTable(src.text)
    comments = scan_comments(lines, src.path)
    walker = _SrcWalker(src, lines, comments)
    walker.walk(tree)
    if comments.flags:
        line, flag = min(comments.flags.items())
        raise KrlDataError(";@krlopt flag is not directly above a motion statement or its fold",
                           path=src.path, line=line, column=flag.span.column)
    folds_used = any(m.inline_form is not None for r in walker.routines for m in r.motions)
    name = Path(src.path).stem if src.path else (walker.routines[0].name if walker.routines else "")
    program = Program(name=name, src=src, dat=None,
                      routines=walker.routines, src_declarations=walker.declarations, folds_used=folds_used)
    analyse_program(program)
    return program


# ---- .dat -------------------------------------------------------------------------------------

def parse_dat(source_or_path, encoding: str | None = None, fast: bool = True) -> DatFile:
    """A ``.dat`` file (SourceFile or path) -> :class:`DatFile` with every declaration.

    ``fast`` reads flat point/FDAT/PDAT/LDAT lines with :mod:`krlopt.krl.fastdat` (same records,
    several times faster); ``fast=False`` gives every line to the grammar.
    """
    src = _source(source_or_path, encoding)
    lines = LineTable(src.text)
    quick, text = fast_declarations(src.text, lines) if fast else ([], None)
    tree = _parse_tree("krl_dat", src, "KRL data file", text)
    values = ValueBuilder()
    decls: list[Declaration] = []
    types: dict[str, str] = {}
    name, public, enddat = Path(src.path).stem, False, None
    pending = quick[::-1]  # fast records, next one last

    def take_quick(before: int | None):
        while pending and (before is None or pending[-1].span.start < before):
            d = pending.pop()
            types[d.name.upper()] = d.type_name
            decls.append(d)

    def items(children):
        for child in children:
            if not isinstance(child, Tree):
                continue
            if pending:
                take_quick(_start_of(child))
            if child.data == "dat_declaration":
                for d in declarations_of(child, lines, values):
                    types[d.name.upper()] = d.type_name
                    decls.append(d)
            elif child.data == "assignment":
                decls.append(_assignment(child, lines, values, types))
            elif child.data in ("type_decl", "signal_decl", "ext_decl", "channel_decl"):
                decls.append(_opaque(child, lines))

    for child in tree.children:
        if isinstance(child, Tree) and child.data == "defdat":
            head = child.children[0]
            words = str(head).split()
            name = words[1] if len(words) > 1 else name
            public = any(w.upper() == "PUBLIC" for w in words[2:])
            items(child.children[1:-1])
            take_quick(child.children[-1].children[0].start_pos)
            end_tok = child.children[-1].children[0]
            enddat = lines.lines_span(end_tok.line, end_tok.line)
        elif isinstance(child, Tree):
            items([child])
    take_quick(None)
    if enddat is None:
        n = len(src.text)
        enddat = Span(n, n, lines.line_of(n), lines.line_of(n), 1)
    return DatFile(source=src, name=name, declarations=decls, enddat=enddat, is_public=public)


def _start_of(tree: Tree) -> int:
    """Character offset where a .dat item starts."""
    if not tree.meta.empty:
        return tree.meta.start_pos
    tok = next(t for t in tree.scan_values(lambda v: isinstance(v, Token)))
    return tok.start_pos


def _assignment(tree: Tree, lines: LineTable, values: ValueBuilder, types: dict) -> Declaration:
    name = str(tree.children[0])
    index = None
    first_index = tree.children[1]
    if isinstance(first_index, Tree):
        index = tuple(int(d) for d in first_index.children if isinstance(d, Token) and str(d).isdigit())
    value = tree.children[-1]
    val = values.transform(value) if isinstance(value, Tree) else _scalar(value)
    start, end = tree.meta.start_pos, tree.meta.end_pos
    dotted = any(isinstance(c, Token) and c.type == "NAME" for c in tree.children[1:-1])
    type_name = "" if dotted else types.get(name.upper(), "")
    return Declaration(name, type_name, val, lines.text[start:end], lines.span(start, end), index=index)


def _opaque(tree: Tree, lines: LineTable) -> Declaration:
    tok = tree.children[0]
    text = str(tok).rstrip()
    words = text.split()
    if words and words[0].upper() == "GLOBAL":
        words = words[1:]
    kind = words[0].upper() if words else ""
    name = re.split(r"[\s(]", text.split(None, 2 if text.upper().startswith("GLOBAL") else 1)[-1].strip())[0]
    return Declaration(name, kind, None, text, lines.span(tok.start_pos, tok.start_pos + len(text)),
                       is_global=text.upper().startswith("GLOBAL"))


# ---- program ----------------------------------------------------------------------------------

def find_dat(src_path: Path) -> Path | None:
    """The ``.dat`` beside ``src_path`` with the same stem (case-insensitive), if any."""
    src_path = Path(src_path)
    try:
        siblings = list(src_path.parent.iterdir())
    except OSError:
        return None
    stem = src_path.stem.lower()
    hits = sorted(p for p in siblings if p.suffix.lower() == ".dat" and p.stem.lower() == stem)
    return hits[0] if hits else None


def parse_program(src_path, dat_path=None, encoding: str | None = None) -> Program:
    """``NAME.src`` (+ its ``.dat``: given, or found beside it case-insensitively) -> Program.

    ``src_path`` may be None for a data-only program (then ``dat_path`` is required).
    """
    if src_path is None:
        dat = parse_dat(dat_path, encoding)
        return Program(name=Path(dat_path).stem, src=None, dat=dat)
    program = parse_src(src_path, encoding)
    if dat_path is None and Path(src_path).suffix.lower() == ".src":
        dat_path = find_dat(Path(src_path))
    if dat_path is not None:
        program.dat = parse_dat(dat_path, encoding)
        reanalyse_with_dat(program)  # its FDATs' tools and bases are part of where the robot is
    return program


__all__ = ["parse_program", "parse_src", "parse_dat", "split_motion_args", "find_dat", "Aggregate"]
