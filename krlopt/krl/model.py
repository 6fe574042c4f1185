"""Plain records the KRL front end hands to the later stages.

Offsets are *character* offsets into ``SourceFile.text`` (the decoded original with its
newlines untouched); ``SourceFile.byte_offset()`` turns one into an offset into the original
bytes, so the emit stage can splice new text in and copy everything else verbatim.
Lines and columns are 1-based.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

Value = "float | int | str | bool | Aggregate | list"


@dataclass(frozen=True)
class Span:
    """A slice ``text[start:end]`` of a source file, with its first and last line."""

    start: int
    end: int
    line: int
    end_line: int
    column: int = 1


@dataclass
class SourceFile:
    """A file's bytes and what it takes to write an edit back byte-exact."""

    path: Path
    raw: bytes
    text: str
    encoding: str  # Python codec name: "utf-8", "utf-8-sig", "cp1252", "latin-1", "cp1250", "ascii"
    newline: str  # "\r\n" or "\n": the dominant style, used for inserted text
    mixed_newlines: bool = False
    final_newline: bool = True
    bom: bool = False

    def byte_offset(self, char_offset: int) -> int:
        """Offset into ``raw`` of character offset ``char_offset`` of ``text``."""
        prefix = self.text[:char_offset].encode(self.encoding.replace("-sig", ""), "strict")
        return len(prefix) + (3 if self.bom else 0)

    def encode(self, text: str) -> bytes:
        """Encode inserted text the way the file is encoded (no BOM)."""
        return text.encode(self.encoding.replace("-sig", ""), "strict")


@dataclass
class Aggregate:
    """A KRL aggregate literal ``{X 1,Y 2,...}``; ``type_name`` for ``{E6POS: X 1,...}``."""

    fields: dict[str, object]
    type_name: str | None = None
    span: Span | None = None

    def number(self, key: str) -> float | None:
        """Field ``key`` (case-insensitive) as float, or None when absent/not numeric."""
        for k, v in self.fields.items():
            if k.upper() == key.upper():
                return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None
        return None

    def get(self, key: str, default=None):
        for k, v in self.fields.items():
            if k.upper() == key.upper():
                return v
        return default


@dataclass
class Declaration:
    """One ``DECL`` (or DECL-less) declaration in a ``.dat`` (or ``.src``) file.

    ``value`` is an :class:`Aggregate` for structured types, a number/str/bool for simple ones,
    ``None`` when there is no initialiser or the value is kept only as ``text``.
    """

    name: str  # as written, e.g. "XP1"; look-ups are case-insensitive
    type_name: str  # upper-case: "E6POS", "E6AXIS", "POS", "AXIS", "FRAME", "FDAT", "PDAT", "LDAT", ...
    value: object
    text: str  # the declaration's source text
    span: Span
    is_global: bool = False
    is_const: bool = False
    array_dims: tuple[int, ...] | None = None
    index: tuple[int, ...] | None = None  # for ``TOOL_DATA[3]={...}`` assignments in $config.dat


@dataclass
class Flag:
    """A ``;@krlopt key=value ...`` comment line flagging the motion below it."""

    options: dict[str, str]
    span: Span
    error: Exception | None = None  # a KrlDataError when the flag does not parse: its move fails alone
    sources: dict[str, str] = field(default_factory=dict)  # option -> "krlopt.toml:7" ([[move]] entries)
    written: bool = True  # a ;@krlopt line in the program (False: only a [[move]] entry selects it)


@dataclass
class InlineForm:
    """The metadata of a teach-pendant inline form (the fold's first line)."""

    title: str  # text after ';FOLD ' up to ';%{', e.g. "PTP P1 CONT Vel=100 % PDAT1 Tool[1] Base[0]"
    marker: str  # "PE", "E", "H", "h", ...
    metadata: str  # everything after ';%{PE}' on the first line, e.g. "%R 8.3.48,%MKUKATPBASIS,..."
    version: str | None  # "8.3.48" from "%R 8.3.48"
    point_name: str | None  # "P1" (fold name; data names are X<name>, F<name>, P<pdat>)
    params: dict[str, str] = field(default_factory=dict)  # "%P 1:PTP, 2:P1, ..." -> {"1": "PTP", ...}


@dataclass
class StartInfo:
    """Whether a motion's start is known (:mod:`krlopt.krl.flow`), and from which point."""

    known: bool
    point: str | None = None  # data name of the point the robot starts at, e.g. "XP3"
    literal: Aggregate | None = None  # when it starts at a literal aggregate
    reason: str | None = None  # why not known ("paths disagree: ...", "after CALL foo() ...")
    from_flag: bool = False  # named by ``;@krlopt start=...``
    line: int | None = None  # line of the motion it comes from (None: from a flag)
    candidates: list[str] = field(default_factory=list)  # the starts the paths lead to, when several
    scope: str | None = None  # module (src path) whose data holds ``point``; None: this program's
    edits: tuple = ()  # ((field, value), ...) assigned onto ``point`` in code before the move
    label: str | None = None  # how the start is written for people: "XP3", "xP (= XST2)", "{A1 0,...}"
    causes: tuple = ()  # every krl.causes.Cause on the paths to the move when not known
    relative: tuple = ()  # model.Shift steps: relative moves from ``point``/``literal`` to the start
    composed: tuple = ()  # model.Operand: a frame expression ``A : B`` of constants the start is at


@dataclass(frozen=True)
class Operand:
    """One operand of a geometric expression ``A : B : ...`` (frames composed left to right):
    ``$NULLFRAME``, a literal aggregate, or a point name looked up in ``scope``."""

    text: str  # canonical: "$NULLFRAME", "{X 10}", "BASE_DATA[1]", "XP1"
    point: str | None = None  # the name as written (None: a literal or $NULLFRAME)
    scope: str | None = None
    literal: Aggregate | None = field(default=None, compare=False)
    edits: tuple = ()


@dataclass(frozen=True)
class Shift:
    """One relative move (``PTP_REL``, ``LIN_REL``, ...) applied onto a known position: the
    offset (a literal, or a point name looked up in ``scope``), the frame of a Cartesian offset
    ("BASE" or "TOOL"), and the motion statement's ``line`` in the module ``module``."""

    line: int
    module: str
    frame: str = "BASE"
    literal: Aggregate | None = field(default=None, compare=False)
    literal_key: str = ""  # the literal's canonical text (its identity)
    point: str | None = None
    scope: str | None = None
    edits: tuple = ()

    def text(self) -> str:
        what = self.point or self.literal_key
        return f"{what}{' #TOOL' if self.frame == 'TOOL' else ''} (line {self.line})"


@dataclass
class SpeedInfo:
    """The PTP speed in force at a motion as the flow analysis follows it (:mod:`krlopt.krl.flow`):
    ``BAS(#PTP_PARAMS, v)``, ``$VEL_AXIS[i] = v`` and inline forms, also set in a routine called
    before or in the callers. ``vel_percent`` None: nothing sets it on any path (the written
    default: the motion's own routine or 100 %)."""

    known: bool
    vel_percent: float | None = None
    reason: str = ""  # where it is set, or why it is not known
    causes: tuple = ()  # krl.causes.Cause when not known


@dataclass
class Motion:
    """One motion statement (PTP, LIN, CIRC, SPTP, SLIN, SCIRC, and _REL forms)."""

    kind: str  # upper-case keyword: "PTP", "LIN", "PTP_REL", "SPTP", ...
    target: str | None  # data name of the target, e.g. "XP1" (None when a literal)
    target_literal: Aggregate | None  # literal target ``PTP {A1 0,...}``
    aux_point: str | None  # CIRC's auxiliary point
    approximation: str | None  # "C_DIS", "C_PTP", "C_VEL", "C_ORI", "C_SPL" (upper), None
    vel_percent: float | None  # from BAS(#PTP_PARAMS,100) / the inline form's Vel=
    pdat: str | None  # "PPDAT1" (PDAT_ACT=...)
    fdat: str | None  # "FP1" (FDAT_ACT=...)
    inline_form: InlineForm | None
    statement: Span  # the motion statement itself
    block: Span  # the whole fold for inline forms, else == statement; insert before block.start
    routine: str  # name of the DEF/DEFFCT holding it
    flag: Flag | None = None
    start: StartInfo = field(default_factory=lambda: StartInfo(False, reason="not analysed"))
    text: str = ""  # statement source text
    target_value: object = None  # flow.Pos when the target variable was assigned in code before
    speed: SpeedInfo | None = None  # the PTP speed the flow analysis follows to it (None: not analysed)
    rel_frame: str | None = None  # a _REL move's "TOOL" / "BASE" (#TOOL / #BASE written; None: BASE)

    @property
    def line(self) -> int:
        return self.statement.line

    @property
    def is_ptp(self) -> bool:
        return self.kind in ("PTP", "SPTP")


@dataclass
class Routine:
    name: str
    kind: str  # "DEF" or "DEFFCT"
    span: Span
    is_global: bool = False
    motions: list[Motion] = field(default_factory=list)
    body: list = field(default_factory=list, repr=False)  # cfg.Stmt statements, nested


@dataclass
class DatFile:
    source: SourceFile
    name: str  # DEFDAT name
    declarations: list[Declaration]
    enddat: Span  # the ENDDAT line; the pendant inserts new declarations before it
    is_public: bool = False

    def find(self, name: str) -> Declaration | None:
        key = name.upper()
        for decl in self.declarations:
            if decl.name.upper() == key:
                return decl
        return None


@dataclass
class Program:
    """A ``.src`` with its ``.dat`` (either may be absent for .sub/.dat-only files)."""

    name: str
    src: SourceFile | None
    dat: DatFile | None
    routines: list[Routine] = field(default_factory=list)
    src_declarations: list[Declaration] = field(default_factory=list)
    folds_used: bool = False  # the .src has inline-form folds (write via points as folds too)
    tree: object = None  # tree.TreeIndex of the backup it belongs to (global points, summaries)

    @property
    def motions(self) -> list[Motion]:
        return [m for r in self.routines for m in r.motions]

    def find_point(self, name: str) -> Declaration | None:
        """A point declared in the .dat or the .src (case-insensitive)."""
        if self.dat is not None and (decl := self.dat.find(name)) is not None:
            return decl
        key = name.upper()
        return next((d for d in self.src_declarations if d.name.upper() == key), None)


@dataclass
class Frame:
    """A KUKA frame X, Y, Z [mm], A, B, C [deg]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    a: float = 0.0
    b: float = 0.0
    c: float = 0.0


@dataclass
class Load:
    """``LOAD_DATA[n]``: mass [kg] (-1: the rated load), centre of mass frame, inertia [kg m^2]."""

    mass_kg: float
    cm: Frame
    inertia: tuple[float, float, float]  # J X, Y, Z about the cm frame's axes


@dataclass
class ControllerConfig:
    """Tools, bases and loads from ``$config.dat``."""

    path: Path | None
    tools: dict[int, Frame] = field(default_factory=dict)
    bases: dict[int, Frame] = field(default_factory=dict)
    loads: dict[int, Load] = field(default_factory=dict)
    tool_names: dict[int, str] = field(default_factory=dict)
    base_names: dict[int, str] = field(default_factory=dict)
