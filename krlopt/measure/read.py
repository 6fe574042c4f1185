"""Readers for robot recordings: a CSV table or a log of KUKA RSI XML telegrams.

Both give a :class:`Trace`: time stamps [s] (N,), axis angles [deg] (N, 6) in controller
convention and gear-output torques [Nm] (N, 6), signed like the axes (positive torque drives
the axis in its positive direction, so P = tau * qdot is the power the drive puts in).

Error policy (the thesis' logs were UDP telegrams written to a text file, where a line can be
cut off when logging stops or mangled by a lost packet):
- CSV files are written by tools, so any bad row is an error naming file and line.
- In an RSI log, complete XML elements other than ``<Rob>`` (the sensor's ``<Sen>`` replies)
  are ignored. A line that does not parse, or lacks the angle/torque/IPOC fields, is skipped
  and counted in :attr:`Trace.skipped` (line numbers), unless ``strict=True``, which makes it an
  error naming file and line. Skipping leaves a gap in time that the signal stage fills by
  interpolation (a few samples at most) or refuses.
- Time stamps that go backwards or repeat are always an error naming the line.
"""

from __future__ import annotations

import csv
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import KrlDataError, KrlEncodingError

AXES = ("A1", "A2", "A3", "A4", "A5", "A6")
ANGLE_COLUMNS = tuple(f"a{i}" for i in range(1, 7))
TORQUE_COLUMNS = tuple(f"tau{i}" for i in range(1, 7))
DEFAULT_ANGLE_TAG = "AIPos"
DEFAULT_TORQUE_TAG = "Torque"
IPOC_UNIT_S = 1e-3  # IPOC stamps count milliseconds (4 per cycle on a KR C5)


@dataclass
class Trace:
    """One recording: ``time_s`` (N,) [s], ``q_deg`` (N, 6) [deg], ``tau_nm`` (N, 6) [Nm].

    ``lines`` (N,) holds the 1-based source line of each sample (for error messages);
    ``skipped`` the lines of an RSI log that were dropped as unreadable.
    """

    path: str
    time_s: np.ndarray
    q_deg: np.ndarray
    tau_nm: np.ndarray
    lines: np.ndarray
    skipped: list[int] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.time_s)


def read_trace(
    path: str | Path,
    *,
    torque_tag: str = DEFAULT_TORQUE_TAG,
    angle_tag: str = DEFAULT_ANGLE_TAG,
    torque_attrs: tuple[str, ...] = AXES,
    strict: bool = False,
) -> Trace:
    """Read a CSV or an RSI log (told apart by a leading ``<`` or a ``<Rob`` near the start)."""
    text = _read_text(path)
    if text.lstrip("\ufeff \t\r\n")[:1] == "<" or "<Rob" in text[:4096]:
        return parse_rsi(text, path, torque_tag=torque_tag, angle_tag=angle_tag,
                         torque_attrs=torque_attrs, strict=strict)
    return parse_csv(text, path)


def _read_text(path: str | Path) -> str:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise KrlDataError(f"cannot read: {exc.strerror or exc}", path) from None
    if b"\x00" in data[:4096]:
        raise KrlEncodingError("binary file, expected a CSV or an RSI text log", path, 1)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def parse_csv(text: str, path: str | Path = "<csv>") -> Trace:
    """A table with columns ``time_s, a1..a6, tau1..tau6`` (any order, ``,`` or ``;``)."""
    lines = text.splitlines()
    header_no = next((i for i, s in enumerate(lines) if s.strip() and not s.lstrip().startswith("#")), None)
    if header_no is None:
        raise KrlDataError("empty file, expected a header time_s, a1..a6, tau1..tau6", path, 1)
    header_line = lines[header_no]
    delimiter = ";" if header_line.count(";") > header_line.count(",") else ","
    header = [h.strip().lower() for h in next(csv.reader([header_line], delimiter=delimiter))]
    wanted = ("time_s", *ANGLE_COLUMNS, *TORQUE_COLUMNS)
    missing = [c for c in wanted if c not in header]
    if missing:
        have = ", ".join(header)
        have = have if len(have) <= 80 else have[:77] + "..."
        raise KrlDataError(f"missing column(s) {', '.join(missing)} (have: {have})", path, header_no + 1)
    index = [header.index(c) for c in wanted]
    rows, numbers = [], []
    reader = csv.reader(lines[header_no + 1:], delimiter=delimiter)
    for offset, row in enumerate(reader):
        line_no = header_no + 2 + offset
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if len(row) < len(header):
            raise KrlDataError(f"{len(row)} fields, the header has {len(header)}", path, line_no)
        try:
            values = [float(row[i].replace(",", ".") if delimiter == ";" else row[i]) for i in index]
        except ValueError:
            bad = next(wanted[k] for k, i in enumerate(index) if not _is_float(row[i], delimiter))
            raise KrlDataError(f"column {bad}: not a number: {row[header.index(bad)].strip()!r}",
                               path, line_no) from None
        if not all(np.isfinite(values)):
            raise KrlDataError("non-finite value", path, line_no)
        rows.append(line_no)
        numbers.append(values)
    if not numbers:
        raise KrlDataError("no data rows", path, header_no + 1)
    table = np.asarray(numbers, dtype=float)
    trace = Trace(str(path), table[:, 0], table[:, 1:7], table[:, 7:13], np.asarray(rows))
    check_time(trace)
    return trace


def _is_float(text: str, delimiter: str) -> bool:
    try:
        float(text.replace(",", ".") if delimiter == ";" else text)
        return True
    except ValueError:
        return False


_ROB = re.compile(r"<Rob\b.*?</Rob>", re.DOTALL)


def parse_rsi(
    text: str,
    path: str | Path = "<rsi>",
    *,
    torque_tag: str = DEFAULT_TORQUE_TAG,
    angle_tag: str = DEFAULT_ANGLE_TAG,
    torque_attrs: tuple[str, ...] = AXES,
    strict: bool = False,
) -> Trace:
    """One ``<Rob>`` telegram per line: ``<AIPos A1=..>``, ``<{torque_tag} A1=..>``, ``<IPOC>`` [ms]."""
    if len(torque_attrs) != 6:
        raise ValueError("torque_attrs needs six attribute names")
    stamps, angles, torques, line_nos, skipped = [], [], [], [], []
    for line_no, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip().lstrip("\ufeff")
        if not stripped or stripped.startswith("<?xml"):
            continue
        if "<Rob" not in stripped and _other_element(stripped):
            continue  # e.g. the sensor's <Sen> replies logged in between
        try:
            match = _ROB.search(stripped)
            if match is None:
                raise ValueError("no complete <Rob>...</Rob> telegram")
            ipoc, q, tau = _telegram(match.group(0), angle_tag, torque_tag, torque_attrs)
        except (ValueError, ET.ParseError) as exc:
            if strict:
                raise KrlDataError(f"unreadable RSI telegram: {exc}", path, line_no) from None
            skipped.append(line_no)
            continue
        stamps.append(ipoc)
        angles.append(q)
        torques.append(tau)
        line_nos.append(line_no)
    if not stamps:
        raise KrlDataError("no readable <Rob> telegram", path, 1)
    time_s = (np.asarray(stamps, dtype=float) - stamps[0]) * IPOC_UNIT_S
    trace = Trace(str(path), time_s, np.asarray(angles), np.asarray(torques), np.asarray(line_nos), skipped)
    check_time(trace)
    return trace


def _other_element(line: str) -> bool:
    """Whether ``line`` is a complete XML element (of a tag other than Rob)."""
    try:
        ET.fromstring(line)
    except ET.ParseError:
        return False
    return True


def _telegram(xml: str, angle_tag: str, torque_tag: str, torque_attrs) -> tuple[int, list, list]:
    root = ET.fromstring(xml)
    ipoc_el = root.find("IPOC")
    if ipoc_el is None or not (ipoc_el.text or "").strip():
        raise ValueError("no <IPOC> stamp")
    ipoc = int(ipoc_el.text.strip())
    return ipoc, _attrs(root, angle_tag, AXES), _attrs(root, torque_tag, torque_attrs)


def _attrs(root: ET.Element, tag: str, names) -> list[float]:
    element = root.find(tag)
    if element is None:
        raise ValueError(f"no <{tag}> element")
    try:
        values = [float(element.attrib[n]) for n in names]
    except KeyError as exc:
        raise ValueError(f"<{tag}> lacks attribute {exc.args[0]}") from None
    if not all(np.isfinite(values)):
        raise ValueError(f"non-finite value in <{tag}>")
    return values


def check_time(trace: Trace) -> None:
    """Time stamps must strictly increase; otherwise an error naming the offending line."""
    step = np.diff(trace.time_s)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        what = "repeats" if step[k - 1] == 0 else "goes backwards"
        raise KrlDataError(
            f"time stamp {what}: {trace.time_s[k]:.6g} s after {trace.time_s[k - 1]:.6g} s "
            f"(line {int(trace.lines[k - 1])})", trace.path, int(trace.lines[k]))
