"""krlopt's own exceptions. The CLI turns each into one ``Error: ...`` line."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


class KrlError(Exception):
    """Base of every error krlopt raises on purpose."""


@dataclass
class Location:
    """Where in an input file something is (1-based line and column)."""

    path: Path | str | None = None
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        parts = [str(self.path) if self.path is not None else "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)


def error_record(exc: BaseException, default_file=None) -> dict:
    """``{"file", "line", "column", "message"}`` of an exception, for every output format;
    ``default_file`` where the error itself names none."""
    if isinstance(exc, LocatedError):
        record = exc.to_dict()
        record["file"] = record["file"] or (None if default_file is None else str(default_file))
        return record
    return {"file": None if default_file is None else str(default_file), "line": None, "column": None,
            "message": str(exc)}


def where(error: dict) -> str:
    """``file:line:column`` of an error record (the ``to_dict()`` shape), parts that are known."""
    return ":".join(str(error[k]) for k in ("file", "line", "column") if error.get(k) is not None)


class LocatedError(KrlError):
    """An error tied to a place in an input file; ``str()`` starts with ``file:line:col``."""

    def __init__(
        self,
        message: str,
        path: Path | str | None = None,
        line: int | None = None,
        column: int | None = None,
        context: str | None = None,
    ):
        self.message = message
        self.location = Location(path, line, column)
        self.context = context
        super().__init__(str(self))

    @property
    def path(self):
        return self.location.path

    @property
    def line(self):
        return self.location.line

    @property
    def column(self):
        return self.location.column

    def __str__(self) -> str:
        text = f"{self.location}: {self.message}"
        if self.context:
            text += "\n" + self.context
        return text

    def to_dict(self) -> dict:
        return {
            "file": str(self.path) if self.path is not None else None,
            "line": self.line,
            "column": self.column,
            "message": self.message,
        }


class KrlSyntaxError(LocatedError):
    """A KRL file does not parse; ``context`` holds the offending line and a caret."""


class KrlEncodingError(LocatedError):
    """A file is binary, truncated or in an encoding krlopt cannot read."""


class KrlDataError(LocatedError):
    """A declaration, point or flag is missing, duplicated or holds a bad value."""


class RobotError(KrlError):
    """Bad robot description, unreachable pose, axis outside its range."""


class UnreachableError(RobotError):
    """No inverse-kinematics solution for a pose (or none with the asked Status/Turn)."""


class AxisRangeError(RobotError):
    """Axis values outside the robot's software limits."""


class OptimizationError(KrlError):
    """The optimiser could not produce a safe via point."""


class OutputError(KrlError):
    """An output path is unsafe or unwritable (inside an input, not writable, ...)."""
