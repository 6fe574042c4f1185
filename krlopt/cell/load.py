"""Read a ``cell.toml`` into a :class:`~.model.Cell`; errors name the file, line and column.

The format (docs/cell.md)::

    clearance_mm = 50                  # default 50
    [tool]
    radius_mm = 60                     # the tool: a capsule flange -> TCP (default 50)
    [[obstacle]]
    name = "fence"
    box = { min = [x, y, z], max = [x, y, z] }         # axis-aligned, ROBROOT [mm]
    # or box = { size = [dx, dy, dz], frame = [x, y, z, a, b, c] }   (centred on the frame)
    # cylinder = { radius = r, length = l, frame = [...] }  (axis = frame z, centred)
    # cylinder = { radius = r, from = [x, y, z], to = [x, y, z] }
    # sphere = { centre = [x, y, z], radius = r }
    # mesh = { file = "part.stl", frame = [...], scale = 1.0 }  (relative to the cell file)
    [[workspace]]
    name = "cell"
    box = { min = [...], max = [...] }  # the TCP must stay inside (also with size/frame)
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import numpy as np

from ..errors import LocatedError
from .model import (
    DEFAULT_CLEARANCE_MM,
    DEFAULT_TOOL_RADIUS_MM,
    SHAPES,
    Cell,
    Obstacle,
    Workspace,
    pose_matrix,
)


class CellError(LocatedError):
    """A cell file that cannot be used (syntax or meaning), with its place in the file."""


class _Locator:
    """Finds the line and column of a key in the text (tomllib reports none for valid TOML)."""

    def __init__(self, path: Path, text: str):
        self.path, self.lines = path, text.splitlines()

    def _header(self, array: str, index: int) -> int | None:
        """The line index of the ``index``-th ``[[array]]`` (or ``[array]``, or ``array = {``) header."""
        pattern = re.compile(r"^\s*\[\[?\s*" + re.escape(array) + r"\s*\]\]?")
        hits = [i for i, line in enumerate(self.lines) if pattern.match(line)]
        if not hits:
            inline = re.compile(r"^\s*" + re.escape(array) + r"\s*=")
            hits = [i for i, line in enumerate(self.lines) if inline.match(line)]
        return hits[index] if index < len(hits) else None

    def find(self, key: str, array: str | None = None, index: int = 0) -> tuple[int | None, int | None]:
        start = 0
        if array is not None:
            head = self._header(array, index)
            if head is None:
                return None, None
            start = head
            if key is None:
                return head + 1, 1
        pattern = re.compile(r"^(\s*)" + re.escape(key) + r"\s*=")
        for i in range(start, len(self.lines)):
            if i > start and array is not None and self.lines[i].lstrip().startswith("["):
                break
            m = pattern.match(self.lines[i])
            if m:
                return i + 1, len(m.group(1)) + 1
        return (start + 1, 1) if array is not None else (None, None)

    def error(self, message: str, key: str | None, array: str | None = None, index: int = 0) -> CellError:
        line, column = self.find(key, array, index)
        return CellError(message, self.path, line, column)


def _numbers(value, n: int, what: str, loc: _Locator, key, array, index) -> np.ndarray:
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        out = None
    if out is None or out.shape != (n,) or not np.all(np.isfinite(out)):
        raise loc.error(f"{what} must be {n} numbers, got {value!r}", key, array, index)
    return out


def _positive(value, what: str, loc, key, array, index) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value) or value <= 0:
        raise loc.error(f"{what} must be a positive number [mm], got {value!r}", key, array, index)
    return float(value)


def _frame(spec: dict, loc, key, array, index) -> np.ndarray:
    if "frame" not in spec:
        return np.eye(4)
    return pose_matrix(*_numbers(spec["frame"], 6, f"{key}.frame (x, y, z [mm], a, b, c [deg])",
                                 loc, key, array, index))


# the keys each table may have: a misspelt or misplaced one (``frmae``, ``frame`` beside the shape
# instead of inside it, ``frame`` with ``from``/``to``) would otherwise put the obstacle elsewhere
_KEYS = {"obstacle": ("name",) + SHAPES, "workspace": ("name", "box"), "tool": ("radius_mm",),
         "box": ("min", "max", "size", "frame"), "cylinder": ("radius", "length", "frame", "from", "to"),
         "sphere": ("centre", "center", "radius"), "mesh": ("file", "frame", "scale")}


def _known_keys(table: dict, what: str, loc, key, array, index) -> None:
    """Refuse a key ``what`` (a table of :data:`_KEYS`) does not have, naming the known ones."""
    unknown = [k for k in table if k not in _KEYS[what]]
    if unknown:
        raise loc.error(f"{what}: unknown key {unknown[0]!r} (known: {', '.join(_KEYS[what])})",
                        key if key is not None else unknown[0], array, index)


def _box(spec, loc, key, array, index) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pose, lo, hi) of a box given by min/max (axis-aligned, or in ``frame``) or size/frame."""
    if not isinstance(spec, dict):
        raise loc.error(f"{key} must be a table {{ min = [x, y, z], max = [x, y, z] }}", key, array, index)
    _known_keys(spec, "box", loc, key, array, index)
    if "size" in spec and ("min" in spec or "max" in spec):
        raise loc.error(f"{key}: either size (and frame) or min and max, not both", key, array, index)
    pose = _frame(spec, loc, key, array, index)
    if "size" in spec:
        size = _numbers(spec["size"], 3, f"{key}.size", loc, key, array, index)
        if np.any(size <= 0):
            raise loc.error(f"{key}.size must be positive, got {size.tolist()}", key, array, index)
        return pose, -size / 2.0, size / 2.0
    if "min" not in spec or "max" not in spec:
        raise loc.error(f"{key} needs min = [x, y, z] and max = [x, y, z] (or size and frame)",
                        key, array, index)
    lo = _numbers(spec["min"], 3, f"{key}.min", loc, key, array, index)
    hi = _numbers(spec["max"], 3, f"{key}.max", loc, key, array, index)
    if np.any(hi <= lo):
        raise loc.error(f"{key}: max must exceed min on every axis (min {lo.tolist()}, max {hi.tolist()})",
                        key, array, index)
    return pose, lo, hi


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of a binary or ASCII STL file (at least one
    triangle, finite coordinates)."""
    data = path.read_bytes()
    v = None
    if len(data) >= 84:
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if 84 + 50 * count == len(data):
            rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            v = np.frombuffer(data, rec, count, 84)["v"].astype(float).reshape(-1, 3)
    if v is None:
        text = data.decode("ascii", errors="replace")
        num = r"([-+0-9.eE]+)"
        verts = re.findall(r"vertex\s+" + r"\s+".join([num] * 3), text)
        if not verts or len(verts) % 3:
            raise ValueError("neither a binary STL nor an ASCII STL with facets of three vertices")
        v = np.array(verts, dtype=float)
    if not len(v):
        raise ValueError("the STL has no triangles")
    if not np.all(np.isfinite(v)):
        raise ValueError("the STL has vertices that are not finite numbers (NaN or infinite)")
    return v, np.arange(len(v)).reshape(-1, 3)


def _obstacle(entry, i: int, loc: _Locator, base: Path) -> Obstacle:
    arr = "obstacle"
    if not isinstance(entry, dict):
        raise loc.error("each [[obstacle]] must be a table", None, arr, i)
    name = entry.get("name")
    if not isinstance(name, str) or not name.strip():
        raise loc.error("an obstacle needs a name = \"...\"", "name", arr, i)
    _known_keys(entry, "obstacle", loc, None, arr, i)
    kinds = [k for k in SHAPES if k in entry]
    if len(kinds) != 1:
        raise loc.error(f"obstacle {name!r} needs exactly one of {', '.join(SHAPES)}"
                        + (f" (got {', '.join(kinds)})" if kinds else ""), "name", arr, i)
    kind = kinds[0]
    spec = entry[kind]
    line, _ = loc.find(kind, arr, i)
    source = f"{loc.path.name}:{line}"
    if not isinstance(spec, dict):
        raise loc.error(f"{kind} must be a table {{ ... }}", kind, arr, i)
    _known_keys(spec, kind, loc, kind, arr, i)
    if kind == "box":
        pose, lo, hi = _box(spec, loc, kind, arr, i)
        centre = np.eye(4)
        centre[:3, 3] = (lo + hi) / 2.0
        return Obstacle(name, "box", pose @ centre, size=hi - lo, source=source)
    if kind == "sphere":
        if "centre" not in spec and "center" not in spec:
            raise loc.error("sphere needs centre = [x, y, z] and radius", kind, arr, i)
        pose = np.eye(4)
        pose[:3, 3] = _numbers(spec.get("centre", spec.get("center")), 3, "sphere.centre", loc, kind, arr, i)
        return Obstacle(name, "sphere", pose, radius=_positive(spec.get("radius"), "sphere.radius",
                                                                loc, kind, arr, i), source=source)
    if kind == "cylinder":
        radius = _positive(spec.get("radius"), "cylinder.radius", loc, kind, arr, i)
        if "from" in spec or "to" in spec:
            if "frame" in spec or "length" in spec:
                raise loc.error("cylinder: either from and to (in ROBROOT) or length and frame, not both",
                                kind, arr, i)
            a = _numbers(spec.get("from"), 3, "cylinder.from", loc, kind, arr, i)
            b = _numbers(spec.get("to"), 3, "cylinder.to", loc, kind, arr, i)
            if np.linalg.norm(b - a) <= 0:
                raise loc.error("cylinder: from and to are the same point", kind, arr, i)
            return Obstacle(name, "cylinder", segment_pose(a, b), radius=radius,
                            length=float(np.linalg.norm(b - a)), source=source)
        length = _positive(spec.get("length"), "cylinder.length", loc, kind, arr, i)
        return Obstacle(name, "cylinder", _frame(spec, loc, kind, arr, i), radius=radius, length=length,
                        source=source)
    # mesh
    file = spec.get("file")
    if not isinstance(file, str):
        raise loc.error("mesh needs file = \"PART.stl\" (relative to the cell file)", kind, arr, i)
    scale = spec.get("scale", 1.0)
    scale = _positive(scale, "mesh.scale", loc, kind, arr, i)
    stl = (base / file)
    try:
        vertices, triangles = read_stl(stl)
    except (OSError, ValueError) as exc:
        raise loc.error(f"mesh {stl}: {exc}", kind, arr, i) from None
    return Obstacle(name, "mesh", _frame(spec, loc, kind, arr, i), vertices=vertices * scale,
                    triangles=triangles, source=source)


def segment_pose(a, b) -> np.ndarray:
    """(4, 4) frame at the midpoint of a -> b with its z axis along b - a."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    z = (b - a) / np.linalg.norm(b - a)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, (a + b) / 2.0
    return out


def _workspace(entry, i: int, loc: _Locator) -> Workspace:
    arr = "workspace"
    if not isinstance(entry, dict):
        raise loc.error("each [[workspace]] must be a table", None, arr, i)
    name = entry.get("name", f"workspace {i + 1}")
    _known_keys(entry, "workspace", loc, None, arr, i)
    if "box" not in entry:
        raise loc.error("a workspace needs box = { min = [...], max = [...] } (the TCP stays inside)",
                        None, arr, i)
    pose, lo, hi = _box(entry["box"], loc, "box", arr, i)
    line, _ = loc.find("box", arr, i)
    return Workspace(str(name), "in", pose, lo, hi, source=f"{loc.path.name}:{line}")


def load_cell(path: Path | str) -> Cell:
    """Read and check a cell file; raises :class:`CellError` with file, line and column."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CellError(f"cannot read the cell file: {exc}", path) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
        raise CellError(f"not valid TOML: {message}", path, *(map(int, m.groups()) if m else (None, None))) \
            from None
    loc = _Locator(path, text)
    known = {"clearance_mm", "tool", "obstacle", "workspace", "name", "source"}
    for key in data:
        if key not in known:
            raise loc.error(f"unknown key {key!r} (known: {', '.join(sorted(known))})", key)
    clearance = data.get("clearance_mm", DEFAULT_CLEARANCE_MM)
    if isinstance(clearance, bool) or not isinstance(clearance, int | float) or not clearance > 0:
        raise loc.error(f"clearance_mm must be a positive number, got {clearance!r}", "clearance_mm")
    tool = data.get("tool", {})
    if isinstance(tool, dict):
        _known_keys(tool, "tool", loc, None, "tool", 0)
    radius = tool.get("radius_mm", DEFAULT_TOOL_RADIUS_MM) if isinstance(tool, dict) else None
    if isinstance(radius, bool) or not isinstance(radius, int | float) or radius < 0:
        raise loc.error(f"[tool] radius_mm must be a number >= 0, got {radius!r}", "radius_mm")
    obstacles = data.get("obstacle", [])
    workspaces = data.get("workspace", [])
    if not isinstance(obstacles, list) or not isinstance(workspaces, list):
        raise loc.error("obstacles are [[obstacle]] entries, workspaces [[workspace]] entries",
                        "obstacle" if not isinstance(obstacles, list) else "workspace")
    obs = tuple(_obstacle(e, i, loc, path.parent) for i, e in enumerate(obstacles))
    names = [o.name for o in obs]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise loc.error(f"two obstacles are named {name!r}", "name", "obstacle", i)
    return Cell(path=path, clearance_mm=float(clearance), obstacles=obs,
                workspaces=tuple(_workspace(e, i, loc) for i, e in enumerate(workspaces)),
                tool_radius_mm=float(radius))
