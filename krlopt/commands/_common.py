"""Helpers shared by the commands: value parsing, output formats, the error edge."""

from __future__ import annotations

import json
import math
import re

import click

from ..errors import KrlError

AXIS_KEYS = ("A1", "A2", "A3", "A4", "A5", "A6")


class CommandError(click.ClickException):
    """One ``Error: ...`` line on stderr, exit 2: bad input, or nothing could be done."""

    exit_code = 2

POSE_KEYS = ("X", "Y", "Z", "A", "B", "C")


# what the fields of the command line's aggregates take (axes, frames, loads)
FIELD_TAKES = {**{k: "a number (degrees)" for k in AXIS_KEYS + ("A", "B", "C")},
               **{f"E{i}": "a number (an external axis: degrees or mm)" for i in range(1, 7)},
               **{k: "a number (mm)" for k in ("X", "Y", "Z")}, "M": "a number (kg)",
               **{k: "a whole number or a bit value like 'B110'" for k in ("S", "T")},
               "CM": "a frame {X ..,Y ..,Z ..,A ..,B ..,C ..}", "J": "{X ..,Y ..,Z ..} (kg m^2)"}
_FIELD_BEFORE = re.compile(r"([A-Za-z_$][A-Za-z0-9_$]*)\s*$")


def _field_error(text: str, exc: KrlError) -> str | None:
    """'A1 takes a number (degrees), got 'x'' for a value the grammar does not take after a field
    the command line knows (None for other errors: the grammar's own message stands)."""
    column = getattr(exc, "column", None)
    if getattr(exc, "line", None) != 1 or not column or "unexpected" not in str(exc):
        return None
    before, at = text[:column - 1], text[column - 1:]
    field = _FIELD_BEFORE.search(before)
    if field is None or field.group(1).upper() not in FIELD_TAKES:
        return None
    name = field.group(1).upper()
    got = re.match(r"[^,}]*", at).group(0).strip()
    where = f"{exc.path}:{exc.line}:{column}" if getattr(exc, "path", None) else f"column {column}"
    shown = f"got {got!r}" if got else "got no value"
    return f"{where}: {name} takes {FIELD_TAKES[name]}, {shown}\n{getattr(exc, 'context', '') or ''}".rstrip()


def parse_aggregate_option(text: str, option: str):
    """A KRL aggregate from the command line, parsed with the project's own grammar; a bad value
    of a known field says what the field takes."""
    from ..krl.values import parse_aggregate

    try:
        return parse_aggregate(text, source=f"option {option}")
    except KrlError as exc:
        raise click.BadParameter(_field_error(text, exc) or str(exc), param_hint=option) from None


def axes_from_option(text: str, option: str) -> list[float]:
    """``{A1 ..,...,A6 ..}`` -> six floats (degrees); a missing axis is a usage error."""
    agg = parse_aggregate_option(text, option)
    missing = [k for k in AXIS_KEYS if agg.number(k) is None]
    if missing:
        raise click.BadParameter(f"missing axes {', '.join(missing)} in {text!r}", param_hint=option)
    values = [agg.number(k) for k in AXIS_KEYS]
    if not all(math.isfinite(v) for v in values):
        raise click.BadParameter(f"non-finite axis value in {text!r}", param_hint=option)
    return values


def clip(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters for a table cell, the cut marked with an ellipsis."""
    return text if len(text) <= width else text[:width - 1] + "\u2026"


def json_dumps(document) -> str:
    """One JSON document with plain numbers (NaN/inf become null)."""
    return json.dumps(_finite(document), indent=2, ensure_ascii=False)


def _finite(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _finite(obj.tolist())
    return obj


format_option = click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "json"]),
    default="table",
    show_default=True,
    help="Output format on stdout.",
)


robot_option = click.option(
    "--robot", default=None, metavar="NAME|FILE",
    help="Built-in robot name or a robot description .toml [default: kr210-r2700-2].")
inertia_option = click.option(
    "--inertia", default=None, metavar="SET", help="Inertial data set of the robot (cad, urdf).")
model_option = click.option(
    "--model", type=click.Choice(["rigid", "thesis2023"]), default="rigid", show_default=True,
    help="Dynamics model; thesis2023 reproduces the thesis' flawed model, for validation only.")
compensation_option = click.option(
    "--no-compensation", is_flag=True, help="Ignore the axis-2 weight compensation.")
friction_option = click.option(
    "--no-friction", is_flag=True,
    help="Leave out the joint friction of the robot description (the first-wave rigid model).")


def energy_option(help_text: str = "Energy model."):
    """``--energy dc-bus|per-axis|regen`` stored as ``energy_model``."""
    from ..motion.energy import ENERGY_MODELS

    return click.option("--energy", "energy_model", type=click.Choice(ENERGY_MODELS), default="dc-bus",
                        show_default=True, help=help_text)


def dynamics_options(energy_help: str = "Energy model."):
    """--robot, --inertia, --model, --energy, --no-compensation and --no-friction, as every
    simulating command has."""

    def decorate(func):
        for option in reversed((robot_option, inertia_option, model_option, energy_option(energy_help),
                                compensation_option, friction_option)):
            func = option(func)
        return func

    return decorate


def finite(ctx, param, value):
    """click callback: reject NaN and inf (click's FloatRange lets NaN through)."""
    if value is not None and not math.isfinite(value):
        raise click.BadParameter(f"must be a finite number, got {value}")
    return value


def motion_options(func):
    """--motion, --time-tolerance and --slack, as every optimising command has."""
    from ..motion.base import DEFAULT_MOTION, MOTION_MODELS

    options = (
        click.option("--motion", type=click.Choice(MOTION_MODELS), default=DEFAULT_MOTION, show_default=True,
                     help="Motion model: controller (what the KR C executes for the program as written) or "
                          "polynomial (the thesis' fixed-duration polynomial, for reproduction; "
                          "--model thesis2023 implies it)."),
        click.option("--time-tolerance", type=click.FloatRange(0, 1), default=0.02, show_default=True,
                     callback=finite,
                     help="Share of its duration the rewritten move may take longer than the original "
                          "(a calibrated --robot: less the most its fit missed a recorded duration by)."),
        click.option("--slack", "slack_s", type=click.FloatRange(0, 600), default=0.0, show_default=True,
                     callback=finite, metavar="S",
                     help="Seconds more every selected move may take (;@krlopt slack= overrides); with "
                          "slack the via's PDAT may lower VEL/ACC."),
    )
    for option in reversed(options):
        func = option(func)
    return func


def variant_options(func):
    """--robust/--nominal and --variants: the controller variants a command runs (docs/robust.md)."""
    options = (
        click.option("--robust/--nominal", default=True, show_default=True,
                     help="--robust: run every controller variant of the robot description (a via point "
                          "must keep its time budget and every limit, and save energy, in each; objective: "
                          "the smallest saving); --nominal: the default controller model alone."),
        click.option("--variants", "variant_names", default=None, metavar="A,B",
                     help="The controller variants to run (default: every member of the description's "
                          "set; 'default' is always one; a variant outside the set only by name). "
                          "Implies --robust."),
    )
    for option in reversed(options):
        func = option(func)
    return func


def variant_choice(robot, robust: bool, variant_names: str | None) -> dict:
    """``nominal`` and ``variants`` for :class:`~krlopt.pipeline.Settings` from --robust/--nominal and
    --variants; an unknown variant is a usage error before any file is read."""
    if variant_names is None:
        return {"nominal": not robust, "variants": None}
    from ..motion.variants import motion_variants
    from ..robot.description import load_robot

    variants = tuple(n.strip() for n in variant_names.split(",") if n.strip())
    try:
        motion_variants(load_robot(robot), variants)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    return {"nominal": False, "variants": variants}


def given_on_command_line(**options) -> frozenset:
    """The move options (``slack="slack_s"``: option name = parameter) the user gave on the
    command line or in the environment: those win over a project file's [[defaults]]."""
    from click.core import ParameterSource

    ctx = click.get_current_context()
    return frozenset(name for name, param in options.items()
                     if ctx.get_parameter_source(param) not in (None, ParameterSource.DEFAULT))


def implied_motion(name: str | None, model: str, duration) -> str:
    """The motion model of a command: explicit, or implied (--model thesis2023 and --duration:
    the polynomial; else the controller's)."""
    implied = [why for why, yes in (("--model thesis2023", model == "thesis2023"),
                                    ("--duration", duration is not None)) if yes]
    if name is None:
        return "polynomial" if implied else "controller"
    if name == "controller" and implied:
        raise click.UsageError(f"{implied[0]} needs --motion polynomial (the controller's motion sets "
                               "its own duration)")
    return name
