"""krlopt.emit: the KRL text krlopt adds (templates), spliced into the original bytes, written safely."""

from .plan import (
    EmitError,
    PlannedVia,
    ProgramEdit,
    existing_via,
    is_via,
    plan_via_point,
    plan_via_points,
    update_via_point,
    verify,
    via_values,
)
from .splice import Insertion, Patch, apply
from .write import copy_file_atomic, write_atomic

__all__ = [
    "EmitError", "Insertion", "Patch", "PlannedVia", "ProgramEdit", "apply", "copy_file_atomic",
    "existing_via", "is_via",
    "plan_via_point", "plan_via_points", "update_via_point", "verify", "via_values", "write_atomic",
]
