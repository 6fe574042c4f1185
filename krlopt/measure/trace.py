"""KUKA.Trace recordings (domain.md section 10): DIAdem headers, ``.r64`` data, ``_PROG.TXT``.

A recording is a set of files sharing a prefix: ``<prefix>_KRCIpo.dat/.r64`` (the interpolator,
12 ms: ``AxisPos_Act1..6`` in rad with factor 57.29578 to degrees, ``GearTorq_Act<n>`` for some
axes), ``<prefix>_NextGenDrive#1..6.dat/.r64`` (one drive each, 4 ms, motor side:
``Istposition`` in 1e-6 motor degrees relative to the trace start) and ``<prefix>_PROG.TXT``
(the motion events). :func:`read_trace` takes any of those files or the prefix and gives a
:class:`TraceRecording`: one time base (the finest module that has positions), axis angles
[deg], gear torques [Nm] (NaN where an axis has no torque channel), the motion events and
the robot type.

A DIAdem header is told from a KRL ``.dat`` by its first line (``DIAEXTENDED``). A damaged
recording (a missing ``.r64``, one shorter than its header says, a channel without the keys it
needs, modules whose channels disagree in sample count) is a :class:`KrlDataError` naming the
file and what is missing. Extra channels, other channel orders, CRLF, Latin-1 or UTF-8
headers, German time channel names and modules krlopt does not know are accepted.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import KrlDataError

DIADEM_MAGIC = "DIAEXTENDED"
RAD_FACTOR = 57.29578  # KUKA.Trace stores angles in rad with this factor to degrees
IPO_MODULE = "KRCIpo"
DRIVE_MODULE = "NextGenDrive"
PROG_SUFFIX = "_PROG.TXT"
DRIVE_POSITION_UNIT_DEG = 1e-6  # Istposition counts 1e-6 motor degrees
DRIVE_SCALE_TOLERANCE = 0.05  # a drive's axis travel may differ this much from KRCIpo's
AXES = 6

_FILE = re.compile(r"^(?P<prefix>.+?)_(?P<module>KRCIpo|NextGenDrive#\d+|PROG)\.(?:dat|r64|trc|txt)$",
                   re.IGNORECASE)
_AXIS_POS = re.compile(r"^(?:AxisPos|Achspos(?:ition)?)[_ ]?(?:Act|Ist)[_ ]?A?([1-6])(?:\s*\[.*\])?$",
                       re.IGNORECASE)
_GEAR_TORQUE = re.compile(r"^(?:GearTorq(?:ue)?|Getriebemoment)[_ ]?(?:Act|Ist)[_ ]?A?([1-6])(?:\s*\[.*\])?$",
                          re.IGNORECASE)
_DRIVE_POS = re.compile(r"^(?:Ist[-_ ]?position|Act(?:ual)?[-_ ]?position|Position[-_ ]?Act(?:ual)?)"
                        r"(?:\s*\[.*\])?$", re.IGNORECASE)
_DRIVE_CMD = re.compile(r"^(?:Soll[-_ ]?position|Cmd[-_ ]?position|Position[-_ ]?Cmd|Set[-_ ]?position)"
                        r"(?:\s*\[.*\])?$", re.IGNORECASE)
_AXIS_CMD = re.compile(r"^AxisPos_?Cmd(?:Ipo)?_?([1-6])(?:\s*\[.*\])?$", re.IGNORECASE)
_OVERRIDE_CHANNEL = re.compile(r"(?:^|[_$ ])(?:OV_?PRO|Override)", re.IGNORECASE)
_OVERRIDE_KEY = re.compile(r"^\$?(?:OV[_ ]?PRO|(?:PROGRAM |PROG )?OVERRIDE)$", re.IGNORECASE)


@dataclass
class Channel:
    """One explicit channel of a DIAdem header: ``values`` are raw * [241] + [240]."""

    name: str
    comment: str
    unit: str
    keys: dict[int, str]
    values: np.ndarray


@dataclass
class TraceModule:
    """One ``.dat`` + ``.r64`` pair: ``start_s`` and ``step_s`` from its time channel."""

    name: str
    path: str
    start_s: float
    step_s: float
    samples: int
    channels: dict[str, Channel]
    global_header: dict[int, str]
    warnings: list[str] = field(default_factory=list)

    @property
    def time_s(self) -> np.ndarray:
        return self.start_s + self.step_s * np.arange(self.samples)


@dataclass
class MotionInfo:
    """One ``#BEGINMOTIONINFO`` block of ``_PROG.TXT`` (one motion event).

    ``time_s`` from the trace start; ``end_time_s`` the planned end (ENDTIME, on START events);
    ``velocities_pct``/``accelerations_pct`` per axis A1..A6 (None where not given);
    ``fields`` every key as written; ``source_line`` the block's first line in PROG.TXT.
    """

    time_s: float
    signal: str = "START"
    type: str = "PTP"
    module: str | None = None
    function: str | None = None
    line: int | None = None
    point_name: str | None = None
    point_coordinates: str | None = None
    blending: str | None = None
    velocities_pct: tuple[float, ...] | None = None
    accelerations_pct: tuple[float, ...] | None = None
    base: str | None = None
    tool: str | None = None
    load: str | None = None
    end_time_s: float | None = None
    override_pct: float | None = None
    fields: dict[str, str] = field(default_factory=dict)
    source_line: int | None = None

    @property
    def planned_duration_s(self) -> float | None:
        """ENDTIME - TIME: the controller's plan at 100 % override (START events)."""
        return None if self.end_time_s is None else self.end_time_s - self.time_s


@dataclass
class TraceRecording:
    """A KUKA.Trace recording on one time base.

    ``t`` (N,) [s from the trace start], ``q_deg`` (N, 6), ``tau_nm`` (N, 6) with NaN where an
    axis has no torque channel; ``motion_info`` the PROG.TXT events in time order;
    ``robot_type`` from PROG.TXT's header (or the DIAdem global header's 102); ``files`` what
    was read; ``sources`` where each axis' angle came from; ``override_pct`` the override the
    recording carries (PROG.TXT or an override channel; None: not recorded).
    """

    prefix: str
    t: np.ndarray
    q_deg: np.ndarray
    tau_nm: np.ndarray
    motion_info: list[MotionInfo]
    robot_type: str | None
    files: list[str]
    sources: list[str]
    modules: dict[str, TraceModule] = field(default_factory=dict)
    override_pct: float | None = None
    override_source: str | None = None
    prog_header: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    override_t: np.ndarray | None = None
    override_values: np.ndarray | None = None
    q_cmd_deg: np.ndarray | None = None  # (N, 6) the commanded angles, where every axis has them
    command_source: str | None = None

    @property
    def step_s(self) -> float:
        return float(np.median(np.diff(self.t))) if len(self.t) > 1 else 0.0

    @property
    def torque_axes(self) -> list[int]:
        """The axes (1-based) with a torque channel."""
        return [j + 1 for j in range(AXES) if np.isfinite(self.tau_nm[:, j]).any()]

    def override_at(self, time_s: float) -> float | None:
        """The override [%] at ``time_s``: the channel's value there, else the recording's."""
        if self.override_values is not None and len(self.override_values):
            k = int(np.clip(np.searchsorted(self.override_t, time_s), 0, len(self.override_t) - 1))
            return float(self.override_values[k])
        return self.override_pct

    def to_trace(self):
        """The recording as a :class:`~krlopt.measure.read.Trace` (torques NaN -> 0)."""
        from .read import Trace

        tau = np.where(np.isfinite(self.tau_nm), self.tau_nm, 0.0)
        return Trace(self.prefix, self.t - self.t[0], self.q_deg, tau, np.arange(1, len(self.t) + 1))


# --------------------------------------------------------------------------- files

def is_diadem_header(path: str | Path) -> bool:
    """Whether ``path`` is a DIAdem header (first non-blank line ``DIAEXTENDED``), not KRL."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(256)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(DIADEM_MAGIC.encode())


def is_trace_path(path: str | Path) -> bool:
    """Whether ``path`` names a KUKA.Trace recording: one of its files, or a prefix of some."""
    p = Path(path)
    if p.is_file():
        if p.suffix.lower() == ".dat":
            return is_diadem_header(p)
        return bool(_FILE.match(p.name)) and p.suffix.lower() in (".r64", ".trc", ".txt")
    return bool(_prefix_files(p))


def recording_prefix(path: str | Path) -> Path:
    """The prefix of the recording ``path`` belongs to (``dir/name`` of ``dir/name_KRCIpo.dat``)."""
    p = Path(path)
    match = _FILE.match(p.name)
    if match:
        return p.with_name(match.group("prefix"))
    if p.suffix.lower() == ".dat" and p.is_file() and is_diadem_header(p) and "_" in p.stem:
        return p.with_name(p.stem.rsplit("_", 1)[0])
    return p


def _prefix_files(prefix: Path) -> dict[str, Path]:
    """``{name in lower case: path}`` of the files ``<prefix>_*`` beside ``prefix``."""
    folder = prefix.parent if str(prefix.parent) else Path(".")
    if not folder.is_dir():
        return {}
    start = prefix.name.lower() + "_"
    # <prefix>_<module>.<ext>, the module without "_": rec_KRCIpo.dat, not rec_2_KRCIpo.dat
    return {p.name.lower(): p for p in sorted(folder.iterdir())
            if p.is_file() and p.name.lower().startswith(start) and "_" not in p.stem[len(start):]}


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


# --------------------------------------------------------------------------- DIAdem

def _key_lines(lines: list[str], first: int, path, end_marker: str) -> tuple[dict[int, str], int]:
    """``{key: value}`` of ``key,value`` lines from ``first`` to ``end_marker``; the end's index."""
    keys: dict[int, str] = {}
    for k in range(first, len(lines)):
        text = lines[k].strip()
        if text.upper() == end_marker:
            return keys, k
        if not text:
            continue
        number, sep, value = text.partition(",")
        if not sep or not number.strip().isdigit():
            raise KrlDataError(f"expected 'key,value' in a DIAdem header, found {text[:40]!r}", path, k + 1)
        keys[int(number)] = value.strip()
    raise KrlDataError(f"{end_marker} missing (header cut off?)", path, first)


def parse_diadem_header(text: str, path: str | Path) -> tuple[dict[int, str], list[tuple[dict, int]]]:
    """The global header and each channel header's keys (with the 1-based line it starts on)."""
    lines = text.splitlines()
    first = next((i for i, s in enumerate(lines) if s.strip()), None)
    if first is None or not lines[first].strip().upper().startswith(DIADEM_MAGIC):
        shown = "" if first is None else lines[first].strip()[:40]
        raise KrlDataError(f"not a DIAdem header: the first line is {shown!r}, not {DIADEM_MAGIC} "
                           "(a KRL .dat is read by optimize/scan, not measure)", path, (first or 0) + 1)
    global_header: dict[int, str] = {}
    channels: list[tuple[dict[int, str], int]] = []
    k = first + 1
    while k < len(lines):
        marker = lines[k].strip().upper()
        if marker == "#BEGINGLOBALHEADER":
            global_header, k = _key_lines(lines, k + 1, path, "#ENDGLOBALHEADER")
        elif marker == "#BEGINCHANNELHEADER":
            keys, end = _key_lines(lines, k + 1, path, "#ENDCHANNELHEADER")
            channels.append((keys, k + 1))
            k = end
        k += 1
    return global_header, channels


def _number(keys: dict[int, str], key: int, path, line: int, what: str) -> float:
    try:
        return float(keys[key].replace(",", "."))
    except KeyError:
        raise KrlDataError(f"channel {what!r}: key {key} missing", path, line) from None
    except ValueError:
        raise KrlDataError(f"channel {what!r}: key {key} is not a number: {keys[key]!r}",
                           path, line) from None


def read_module(dat: str | Path) -> TraceModule:
    """One module: its DIAdem header and the explicit channels' values from the ``.r64``."""
    dat = Path(dat)
    try:
        text = _decode(dat.read_bytes())
    except OSError as exc:
        raise KrlDataError(f"cannot read: {exc.strerror or exc}", dat) from None
    global_header, blocks = parse_diadem_header(text, dat)
    time_keys = None
    explicit = []
    for keys, line in blocks:
        name = keys.get(200)
        if name is None:
            raise KrlDataError("channel header without key 200 (name)", dat, line)
        kind = keys.get(210, "").upper()
        if kind == "IMPLIZIT":
            if time_keys is None:
                time_keys = (keys, line)
        elif kind == "EXPLIZIT":
            explicit.append((keys, line))
        elif not kind:
            raise KrlDataError(f"channel {name!r}: key 210 (IMPLIZIT/EXPLIZIT) missing", dat, line)
        # other kinds (e.g. a DIAdem text channel) carry no samples krlopt reads
    module_name = dat.stem.rsplit("_", 1)[-1] if "_" in dat.stem else dat.stem
    if time_keys is None:
        raise KrlDataError("no time channel (a channel header with 210,IMPLIZIT)", dat)
    tkeys, tline = time_keys
    tname = tkeys[200]
    step = _number(tkeys, 241, dat, tline, tname)
    start = _number(tkeys, 240, dat, tline, tname) if 240 in tkeys else 0.0
    if tkeys.get(202, "").strip().lower() == "ms":
        step, start = step / 1000.0, start / 1000.0
    if not step > 0:
        raise KrlDataError(f"time channel {tname!r}: sample period (241) {step} is not positive", dat, tline)
    counts = {}
    for keys, line in [time_keys, *explicit]:
        counts[keys[200]] = int(_number(keys, 220, dat, line, keys[200]))
    if len(set(counts.values())) > 1:
        shown = ", ".join(f"{n} {c}" for n, c in counts.items())
        raise KrlDataError(f"inconsistent sample counts (220): {shown}", dat)
    samples = next(iter(counts.values()))
    warnings: list[str] = []
    channels = _read_channels(dat, explicit, samples, warnings)
    return TraceModule(module_name, str(dat), start, step, samples, channels, global_header, warnings)


def _read_channels(dat: Path, explicit: list, samples: int, warnings: list[str]) -> dict[str, Channel]:
    by_file: dict[str, list] = {}
    for keys, line in explicit:
        name = keys[200]
        for key, what in ((211, "the .r64 file"), (221, "the column")):
            if key not in keys:
                raise KrlDataError(f"channel {name!r}: key {key} ({what}) missing", dat, line)
        fmt = keys.get(214, "REAL64").upper()
        if fmt != "REAL64":
            raise KrlDataError(f"channel {name!r}: value type (214) {fmt}, krlopt reads REAL64", dat, line)
        by_file.setdefault(keys[211], []).append((keys, line))
    channels: dict[str, Channel] = {}
    for file_name, members in by_file.items():
        r64 = _data_file(dat, file_name)
        raw = np.frombuffer(r64.read_bytes(), dtype="<f8")
        storage = {m[0].get(213, "BLOCK").upper() for m in members}
        width = len(members)
        need = samples * width
        if raw.size < need:
            raise KrlDataError(f"short .r64: {raw.size * 8} bytes, the header {dat.name} needs {need * 8} "
                               f"({samples} samples x {width} channels x 8)", r64)
        if storage == {"BLOCK"} and raw.size > need:
            warnings.append(f"{r64}: {(raw.size - need) * 8} bytes more than the header {dat.name} "
                            f"describes ({samples} samples x {width} channels); the rest is not read")
        members = sorted(members, key=lambda m: int(_number(m[0], 221, dat, m[1], m[0][200])))
        if storage == {"BLOCK"}:
            table = raw[:need].reshape(samples, width)
            columns = [table[:, c] for c in range(width)]
        else:  # channel-wise: 221 is the 1-based index of the channel's first value
            columns = []
            for keys, line in members:
                first = int(_number(keys, 221, dat, line, keys[200])) - 1
                if first < 0 or first + samples > raw.size:
                    raise KrlDataError(f"channel {keys[200]!r}: values {first + 1}..{first + samples} lie "
                                       f"outside the .r64 ({raw.size} values)", r64)
                columns.append(raw[first:first + samples])
        for (keys, line), column in zip(members, columns, strict=True):
            factor = _number(keys, 241, dat, line, keys[200]) if 241 in keys else 1.0
            offset = _number(keys, 240, dat, line, keys[200]) if 240 in keys else 0.0
            channels[keys[200]] = Channel(keys[200], keys.get(201, ""), keys.get(202, ""), keys,
                                          column * factor + offset)
    return channels


def _data_file(dat: Path, name: str) -> Path:
    """The ``.r64`` a header names (a Windows path reduced to its name, matched without case)."""
    base = re.split(r"[\\/]", name.strip())[-1]
    candidate = dat.with_name(base)
    if candidate.is_file():
        return candidate
    for p in dat.parent.iterdir():
        if p.name.lower() == base.lower():
            return p
    raise KrlDataError(f"the data file {base} the header names (211) is missing", dat)


# --------------------------------------------------------------------------- PROG.TXT

_PAIRS = re.compile(r"([A-Za-z]\w*)\s*[ =:]\s*([-+]?\d+(?:[.,]\d*)?(?:[eE][-+]?\d+)?)")


def _float(text: str) -> float:
    return float(text.strip().replace(",", "."))


def axis_percent(text: str | None) -> tuple[float, ...] | None:
    """``{ a1 100.0, a2 50.0, ... }`` -> (100.0, 50.0, ...) for A1..A6; None if not all six."""
    if not text:
        return None
    pairs = {k.lower(): v for k, v in _PAIRS.findall(text)}
    try:
        return tuple(_float(pairs[f"a{i}"]) for i in range(1, AXES + 1))
    except KeyError:
        return None


def parse_prog(text: str, path: str | Path) -> tuple[dict[str, str], list[MotionInfo], list[str]]:
    """PROG.TXT -> header keys, motion events, warnings. ``KEY: VALUE`` lines in both."""
    header: dict[str, str] = {}
    events: list[MotionInfo] = []
    warnings: list[str] = []
    block: dict[str, str] | None = None
    in_header = False
    block_line = 0
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        upper = line.upper()
        if upper == "#BEGINHEADER":
            in_header = True
        elif upper == "#ENDHEADER":
            in_header = False
        elif upper == "#BEGINMOTIONINFO":
            if block is not None:
                warnings.append(f"{path}:{block_line}: motion info without #ENDMOTIONINFO, dropped")
            block, block_line = {}, no
        elif upper == "#ENDMOTIONINFO":
            if block is None:
                continue
            events.append(_motion_info(block, path, block_line))
            block = None
        elif ":" in line:
            key, _, value = line.partition(":")
            target = block if block is not None else (header if in_header else None)
            if target is not None:
                target[key.strip().upper()] = value.strip()
    if block is not None:
        warnings.append(f"{path}:{block_line}: the last motion info has no #ENDMOTIONINFO (recording "
                        "cut off?), dropped")
    events.sort(key=lambda e: e.time_s)
    return header, events, warnings


def _motion_info(block: dict[str, str], path, line: int) -> MotionInfo:
    def number(key):
        if key not in block or not block[key]:
            return None
        try:
            return _float(block[key])
        except ValueError:
            raise KrlDataError(f"motion info {key}: not a number: {block[key]!r}", path, line) from None

    time_s = number("TIME")
    if time_s is None:
        raise KrlDataError("motion info without TIME", path, line)
    program_line = number("LINE")
    override = next((number(k) for k in block if _OVERRIDE_KEY.match(k)), None)
    return MotionInfo(
        time_s=time_s,
        signal=block.get("SIGNAL", "").upper() or "START",
        type=block.get("TYPE", "").upper() or "PTP",
        module=block.get("MODULE"),
        function=block.get("FUNCTION/PROCEDURE"),
        line=None if program_line is None else int(program_line),
        point_name=block.get("POINT NAME"),
        point_coordinates=block.get("POINT COORDINATES"),
        blending=block.get("BLENDING"),
        velocities_pct=axis_percent(block.get("VELOCITIES")),
        accelerations_pct=axis_percent(block.get("ACCELERATIONS")),
        base=block.get("BASE"),
        tool=block.get("TOOL"),
        load=block.get("LOAD"),
        end_time_s=number("ENDTIME"),
        override_pct=override,
        fields=dict(block),
        source_line=line,
    )


# --------------------------------------------------------------------------- recording

def _angle_deg(channel: Channel) -> np.ndarray:
    """A channel's angle in degrees (values after factor/offset; a unit 'rad' is converted)."""
    unit = channel.unit.strip().lower()
    return np.degrees(channel.values) if unit in ("rad", "[rad]") else channel.values


def _axis_channels(module: TraceModule, pattern: re.Pattern) -> dict[int, Channel]:
    found = {}
    for name, channel in module.channels.items():
        match = pattern.match(name.strip())
        if match:
            found.setdefault(int(match.group(1)), channel)
    return found


def read_trace(path: str | Path, *, gear_ratio=None, robot=None) -> TraceRecording:
    """Read a KUKA.Trace recording given by any of its files or its prefix.

    ``gear_ratio`` (6,) motor -> output converts the NextGenDrive positions; default: the
    robot description ``robot`` (name, path or description; None: the default robot). The
    drives' 4 ms positions are preferred for timing; axes without a usable drive come from
    KRCIpo, interpolated onto that grid. Torques come from KRCIpo's ``GearTorq_Act<n>``.
    """
    prefix = recording_prefix(path)
    files = _prefix_files(prefix)
    if not files:
        raise KrlDataError("no KUKA.Trace file found for this prefix (expected <prefix>_KRCIpo.dat, "
                           "<prefix>_NextGenDrive#1.dat ... or <prefix>_PROG.TXT)", path)
    warnings: list[str] = []
    ipo = drives = None
    modules: dict[str, TraceModule] = {}
    for lower, p in files.items():
        if not lower.endswith(".dat") or not is_diadem_header(p):
            continue
        module = read_module(p)
        modules[module.name] = module
        warnings += module.warnings
    ipo = next((m for n, m in modules.items() if n.lower() == IPO_MODULE.lower()), None)
    drives = {}
    for name, module in modules.items():
        match = re.fullmatch(rf"{DRIVE_MODULE}#(\d+)", name, re.IGNORECASE)
        if match and 1 <= int(match.group(1)) <= AXES:
            drives[int(match.group(1))] = module
    prog_path = files.get(prefix.name.lower() + PROG_SUFFIX.lower())
    header, events = {}, []
    if prog_path is not None:
        header, events, prog_warnings = parse_prog(_decode(prog_path.read_bytes()), prog_path)
        warnings += prog_warnings
    if ipo is None and not drives:
        raise KrlDataError(f"no {IPO_MODULE}.dat and no {DRIVE_MODULE}#n.dat in the recording: no axis "
                           "positions", prefix)
    ipo_pos = _axis_channels(ipo, _AXIS_POS) if ipo is not None else {}
    ipo_tau = _axis_channels(ipo, _GEAR_TORQUE) if ipo is not None else {}
    if ipo is not None and len(ipo_pos) < AXES and not drives:
        missing = [f"AxisPos_Act{j}" for j in range(1, AXES + 1) if j not in ipo_pos]
        raise KrlDataError(f"channel(s) {', '.join(missing)} missing and no {DRIVE_MODULE} files", ipo.path)
    drive_pos = {}
    for j, module in sorted(drives.items()):
        channel = next((c for n, c in module.channels.items() if _DRIVE_POS.match(n.strip())), None)
        if channel is None:
            warnings.append(f"{module.path}: no Istposition channel; axis {j} from {IPO_MODULE}")
        else:
            drive_pos[j] = (module, channel)
    ratio = _gear_ratio(gear_ratio, robot) if drive_pos else None
    t, q, sources, offsets = _positions(ipo, ipo_pos, drive_pos, ratio, warnings)
    tau = np.full((len(t), AXES), np.nan)
    if ipo is not None:
        for j, channel in ipo_tau.items():
            tau[:, j - 1] = np.interp(t, ipo.time_s, channel.values)
    robot_type = header.get("ROBOT TYPE") or header.get("ROBOTTYPE")
    if not robot_type:
        robot_type = next((m.global_header.get(102) for m in modules.values() if m.global_header.get(102)),
                          None)
    recording = TraceRecording(str(prefix), t, q, tau, events, robot_type,
                               [str(p) for p in files.values()], sources, modules, prog_header=header,
                               warnings=warnings)
    _attach_override(recording, ipo, header, events)
    recording.q_cmd_deg, recording.command_source = _commands(t, ipo, drives, sources, offsets, ratio)
    return recording


def _commands(t, ipo, drives, sources, offsets, ratio):
    """The commanded angles (N, 6) [deg] and where they came from: each axis' drive Sollposition
    (where its Istposition is used), else KRCIpo's AxisPos_CmdIpo<n>; None unless all six have one."""
    ipo_cmd = _axis_channels(ipo, _AXIS_CMD) if ipo is not None else {}
    q = np.full((len(t), AXES), np.nan)
    used = set()
    for j in range(1, AXES + 1):
        module = drives.get(j)
        channel = None if module is None or j not in offsets else next(
            (c for n, c in module.channels.items() if _DRIVE_CMD.match(n.strip())), None)
        if channel is not None:
            values = channel.values * DRIVE_POSITION_UNIT_DEG * ratio[j - 1]
            q[:, j - 1] = np.interp(t, module.time_s, values) + offsets[j]
            used.add(f"{DRIVE_MODULE} Sollposition")
        elif j in ipo_cmd:
            q[:, j - 1] = np.interp(t, ipo.time_s, _angle_deg(ipo_cmd[j]))
            used.add(f"{IPO_MODULE} AxisPos_CmdIpo")
        else:
            return None, None
    return q, " and ".join(sorted(used))


def _gear_ratio(gear_ratio, robot) -> np.ndarray:
    if gear_ratio is not None:
        return np.asarray(gear_ratio, dtype=float)
    from ..robot.description import RobotDescription, load_robot

    desc = robot if isinstance(robot, RobotDescription) else load_robot(robot)
    if desc.gear_ratio is None:
        raise KrlDataError(f"the robot description {desc.path} has no [gears] ratio to convert the "
                           f"{DRIVE_MODULE} motor positions")
    return desc.gear_ratio


def _positions(ipo, ipo_pos, drive_pos, ratio, warnings):
    """The time grid (the drives' where they exist), axis angles [deg] and each axis' source."""
    if drive_pos:
        grid_module = drive_pos[min(drive_pos)][0]
        t = grid_module.time_s
        lo = max(m.time_s[0] for m, _ in drive_pos.values())
        hi = min(m.time_s[-1] for m, _ in drive_pos.values())
        if ipo is not None:
            lo, hi = max(lo, ipo.time_s[0]), min(hi, ipo.time_s[-1])
        t = t[(t >= lo - 1e-9) & (t <= hi + 1e-9)]
    else:
        t = ipo.time_s
    if len(t) < 2:
        raise KrlDataError("the modules' time ranges do not overlap: no common samples",
                           ipo.path if ipo else "")
    q = np.full((len(t), AXES), np.nan)
    sources = [""] * AXES
    offsets: dict[int, float] = {}  # axis -> added to a drive's relative angle
    for j in range(1, AXES + 1):
        ipo_deg = _angle_deg(ipo_pos[j]) if j in ipo_pos else None
        if j in drive_pos:
            module, channel = drive_pos[j]
            rel = np.interp(t, module.time_s, channel.values * DRIVE_POSITION_UNIT_DEG * ratio[j - 1])
            if ipo_deg is None:
                q[:, j - 1] = rel
                offsets[j] = 0.0
                sources[j - 1] = f"{module.name} (relative to the trace start: no {IPO_MODULE} angle)"
                warnings.append(f"axis {j}: {module.name} only, angle relative to the trace start")
                continue
            on_grid = np.interp(t, ipo.time_s, ipo_deg)
            problem = _drive_disagrees(rel, on_grid)
            if problem is None:
                resting = np.abs(np.gradient(on_grid)) < 1e-3
                diff = (on_grid - rel)[resting] if resting.sum() >= 3 else on_grid - rel
                offsets[j] = float(np.median(diff))
                q[:, j - 1] = rel + offsets[j]
                sources[j - 1] = module.name
                continue
            warnings.append(f"{module.path}: axis {j} {problem}; using {IPO_MODULE}'s angle")
        if ipo_deg is None:
            raise KrlDataError(f"axis {j}: no AxisPos_Act{j} and no {DRIVE_MODULE}#{j} position",
                               ipo.path if ipo is not None else "")
        q[:, j - 1] = np.interp(t, ipo.time_s, ipo_deg)
        sources[j - 1] = IPO_MODULE
    return t, q, sources, offsets


def _drive_disagrees(rel: np.ndarray, ipo_deg: np.ndarray) -> str | None:
    """Why a drive's axis angle (gear ratio applied) does not match KRCIpo's (None: it does)."""
    span_ipo = float(np.ptp(ipo_deg))
    span_drive = float(np.ptp(rel))
    if span_ipo < 1.0 and span_drive < 1.0:
        return None
    if span_ipo < 1e-9 or abs(span_drive / span_ipo - 1.0) > DRIVE_SCALE_TOLERANCE:
        return (f"travels {span_drive:.4g} deg through the gear ratio where {IPO_MODULE} has "
                f"{span_ipo:.4g} deg (gear ratio or unit wrong?)")
    if np.corrcoef(rel, ipo_deg)[0, 1] < 0.9:
        return "moves against its KRCIpo angle (gear ratio sign?)"
    return None


def _attach_override(recording: TraceRecording, ipo, header: dict, events: list[MotionInfo]) -> None:
    for key, value in header.items():
        if _OVERRIDE_KEY.match(key):
            try:
                recording.override_pct = _float(value.split()[0])
                recording.override_source = f"PROG.TXT {key}"
                return
            except (ValueError, IndexError):
                pass
    if ipo is not None:
        for name, channel in ipo.channels.items():
            if _OVERRIDE_CHANNEL.search(name):
                recording.override_t = ipo.time_s
                recording.override_values = channel.values
                recording.override_pct = float(np.median(channel.values))
                recording.override_source = f"{IPO_MODULE} channel {name}"
                return
    known = [e.override_pct for e in events if e.override_pct is not None]
    if known:
        recording.override_pct = float(np.median(known))
        recording.override_source = "PROG.TXT motion info"


def _normalised_type(name: str) -> str:
    return re.sub(r"[^A-Z0-9]", "", str(name).upper())


def robot_type_mismatch(recording: TraceRecording, desc) -> str | None:
    """Why the recording's ROBOT TYPE is not the description ``desc`` (None: it is, or unknown)."""
    if not recording.robot_type:
        return None
    names = [desc.name, desc.title, *desc.raw.get("controller_names", [])]
    have = _normalised_type(recording.robot_type)
    for name in names:
        want = _normalised_type(name).removeprefix("KUKA")
        if want and want in have:
            return None
    listed = ", ".join(desc.raw.get("controller_names", [])) or "no controller_names"
    return (f"the recording's robot type {recording.robot_type!r} is not the robot description "
            f"{desc.name!r} (it lists {listed})")
