"""One program file in, one result record out; never raises.

``process_program`` reads a program (.src + .dat), selects its moves (flagged, or every PTP
with ``all_ptp``), puts each into joint space, optimises a via point on the chosen motion
model (the controller's executed motion, within the cycle-time budget of ``time_tolerance``
or the move's slack; or the thesis polynomial at its fixed duration), re-checks it for safety
as written and plans the insertion into the original bytes. It returns the new file bytes instead of
writing them, so worker processes and Dask workers can run it and the client writes.
"""

from __future__ import annotations

import math
import traceback
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from .backup.identify import description_for, robot_label
from .emit import existing_via, plan_via_points, via_values
from .emit.version import before_flange_fix, stale_note, via_version
from .errors import KrlError, error_record
from .jointspace import (
    acc_percent,
    approximation,
    blend_target,
    resolve_move,
    speed_source,
    speed_unknown,
    vel_percent,
    via_approximation,
)
from .krl.config import load_config
from .krl.flow import analyse_program
from .krl.hints import move_option
from .krl.parse import parse_program
from .motion.duration import estimate_duration
from .motion.models import effective_motion, has_motion_data, motion_model
from .motion.plausible import artefact_note, saving_notes
from .motion.simulate import simulate_motion
from .motion.timing import TO_NEXT_MOTION, TO_STANDSTILL, duration_note, move_duration
from .optimize.cases import variant_cases
from .optimize.executed import MoveSpec, move_budget, time_budget
from .optimize.limits import path_deviation_mm
from .optimize.move import optimize_move
from .results import FileResult, MoveResult
from .robot.dynamics import build_dynamics
from .robot.overlay import duration_residual_s
from .robot.payload import DefaultLoadWarning
from .safety import as_written, check_written, unsafe_result
from .selection import SKIP_REASON, selected_motions, skipped_by_flag

# A via point is written only when it saves at least the larger of these. 5 J is what a move
# draws in a few ms of holding power alone; 1 % of the move is below what the motion and
# friction models resolve (the calibrated controller model misses measured durations and
# energies by a few %): a smaller saving is a figure of the model, not of the robot.
SAVING_THRESHOLD_J = 5.0
SAVING_THRESHOLD_SHARE = 0.01
AXES = tuple(f"a{i}" for i in range(1, 7))


@dataclass(frozen=True)
class Settings:
    """Everything a batch run is configured with (picklable, shared by all files)."""

    robot: str | None = None
    inertia: str | None = None
    model: str = "rigid"
    energy_model: str = "dc-bus"
    all_ptp: bool = False
    dry_run: bool = False
    update: bool = False
    compensation: bool = True
    max_deviation_mm: float | None = None
    adjust: str | None = None  # "thesis": the thesis' eq. 5.13 on axes 4-6, for reproduction
    written_only: bool = False  # flagged moves and those krlopt gave a via point (--all-ptp ones too)
    step_s: float = 0.004
    min_saving_j: float = SAVING_THRESHOLD_J
    # second wave (see ../shared/docs/cli.md)
    motion: str = "controller"  # controller|polynomial; thesis2023 implies polynomial
    friction: bool = True  # joint friction of the robot description (rigid model)
    time_tolerance: float = 0.02  # share of the duration the rewritten move may take longer
    slack_s: float = 0.0  # seconds more a move may take (--slack; ;@krlopt slack= overrides)
    cell: str | None = None  # cell.toml with obstacles and clearance
    hints: str | None = None  # --hints: the project file (default: krlopt.toml at each input root)
    given: frozenset = frozenset()  # move options the user gave on the command line ("slack", ...):
    # those win over the project file's [[defaults]]
    soft_limit_margin_deg: float = 0.0  # kept inside a backup's $SOFTN_END/$SOFTP_END [deg]
    # third wave: robust optimisation over the controller variants (docs/robust.md)
    # --nominal: the default controller model alone (robust, over every member of the variant set,
    # is the default)
    nominal: bool = False
    variants: tuple[str, ...] | None = None  # --variants a,b (None: every variant of the robot)


@dataclass
class ProgramJob:
    """One program to process: its files and where its outputs go (relative paths)."""

    name: str
    src: Path | None
    dat: Path | None
    src_rel: str | None
    dat_rel: str | None
    config: Path | None = None
    tree_robot: object = None  # krlopt.backup.identify.TreeRobot: the robot its backup names
    tree: object = None  # krl.tree.TreeIndex of its input root (start analysis across files)
    workspaces: tuple = ((), ())  # the active KUKA ($WORKSPACE, $AXWORKSPACE) of its backup tree


@dataclass
class ProgramOutcome:
    """What ``process_program`` hands back: records and the bytes of changed files."""

    moves: list[MoveResult] = field(default_factory=list)
    files: list[FileResult] = field(default_factory=list)
    outputs: dict[str, bytes] = field(default_factory=dict)  # relative output path -> bytes


def _axes_dict(values, digits: int | None = 6) -> dict[str, float]:
    """``{"a1": .., ..., "a6": ..}``; ``digits=None`` keeps the values exactly (written vias)."""
    return {k: float(v) if digits is None else round(float(v), digits)
            for k, v in zip(AXES, values, strict=True)}


def _move_record(program, job: ProgramJob, motion, settings: Settings) -> MoveResult:
    return MoveResult(
        program=program.name,
        file=job.src_rel or "",
        line=motion.line,
        point=motion.target or (None if motion.target_literal is None else "literal"),
        status="skipped",
        energy_model=settings.energy_model,
    )


def _why_not_optimisable(motion) -> str | None:
    if motion.kind != "PTP":
        return f"{motion.kind} move: only PTP moves get a via point"
    if not motion.start.known:
        return f"start not known ({motion.start.reason}): name it with ;@krlopt start=POINT"
    if (why := speed_unknown(motion)) is not None:
        return why
    return None


def _optimise_move(program, job, motion, config, settings: Settings, record: MoveResult, existing):
    """Fill ``record`` for one motion; returns the via axis values to write (or None).

    A via point written before 0.2.0 between Cartesian points (start or end resolved by inverse
    kinematics) is stale: the reason says so, with and without ``--update``.
    """
    desc, backup_notes = description_for(job.tree_robot, settings.robot, settings.soft_limit_margin_deg)
    record.robot = robot_label(desc, backup_notes, job.tree_robot)
    record.notes = record.notes + list(backup_notes)
    if job.tree_robot is None or job.tree_robot.machine is None:  # a loose folder: say what was assumed
        record.notes.append(f"no machine data in the input: robot {desc.name} "
                            f"({'--robot' if settings.robot else 'the default; --robot to choose'}) with its "
                            f"own limits and speeds, {speed_source(program, motion)}")
    move = resolve_move(desc, program, motion, config, first=existing)
    stale = (existing is not None and "ik" in (move.start.source, move.end.source)
             and before_flange_fix(via_version(program, existing)))
    following = blend_target(desc, program, motion, config, near=move.end.axes)
    via = _optimise_resolved(program, motion, settings, record, existing, desc, move, job.workspaces,
                             following)
    if stale:
        note = stale_note(existing.target[1:], settings.update, rewritten=via is not None)
        record.reason = f"{note}; {record.reason}" if record.reason else note
    return via


def _optimise_resolved(program, motion, settings: Settings, record: MoveResult, existing, desc, move,
                       workspaces=((), ()), following=(None, "")):
    start, end, ctx_end = move.start, move.end, move.context
    record.start, record.end = _axes_dict(start.axes), _axes_dict(end.axes)
    vel = vel_percent(program, motion)
    flag_opts = motion.flag.options if motion.flag is not None else {}
    duration = float(flag_opts["duration"]) if "duration" in flag_opts else None
    if duration is None:
        duration = estimate_duration(desc, start.axes, end.axes, vel_percent=vel,
                                     acc_percent=acc_percent(program, motion))
    record.duration_s = round(duration, 6)
    max_dev, max_dev_from = _move_option(program, motion, "max_deviation", settings.max_deviation_mm,
                                         settings)
    max_dev = float(max_dev or 0) or None
    if max_dev_from:
        record.notes.append(f"max_deviation {max_dev:g} mm ({max_dev_from})")
    with warnings.catch_warnings():  # said in the record instead, for every move it concerns
        warnings.simplefilter("ignore", DefaultLoadWarning)
        dyn = build_dynamics(desc, inertia=settings.inertia, payload=ctx_end.load,
                             compensation=settings.compensation, model=settings.model,
                             friction=settings.friction)
    note = ""
    if ctx_end.load is not None and float(ctx_end.load.mass_kg) == -1.0:
        note = f"LOAD_DATA M -1: the rated payload of {desc.rated_payload_kg:g} kg was assumed"
    if np.allclose(start.axes, end.axes, atol=1e-6):
        record.status, record.reason = "unchanged", "start and end coincide: nothing to optimise"
        return None
    motion_name = effective_motion(settings.motion, settings.model)
    if motion_name == "controller" and not has_motion_data(desc):
        motion_name = "polynomial"
        record.notes.append(f"{desc.name} has no [motion] data for the controller's motion: the "
                            "polynomial was used (--motion polynomial)")
    model = motion_model(motion_name, duration)
    spec = MoveSpec(vel, acc_percent(program, motion), approximation(program, motion),
                    via_approximation(program, motion), next_motion=following[0])
    if motion_name != "polynomial":  # the polynomial's duration is the flag's, to standstill
        _fill_duration_kind(record, spec, following)
    record.motion = motion_name
    if existing is not None and not settings.update:
        _record_existing_via(program, existing, desc, dyn, start.axes, end.axes, model, spec,
                             ctx_end.tool, settings, record)
        return None
    cell, limits = _cell_limits(settings, workspaces, desc, ctx_end.tool)
    original = None
    if limits:  # a move whose original path already breaks the cell is skipped, naming what
        from .cell import skip_reason
        from .optimize.evaluate import run_and_evaluate

        original = run_and_evaluate(dyn, model, start.axes, spec.original(end.axes), ctx_end.tool,
                                    settings.step_s)
        _fill_clearance(record, cell, desc, original.motion.q, ctx_end.tool)
        why = skip_reason(limits, original)
        if why:
            record.status, record.reason = "skipped", why
            return None
    slack, slack_from = _move_option(program, motion, "slack", settings.slack_s, settings)
    slack = float(slack)
    if slack_from:
        record.notes.append(f"slack {slack:g} s ({slack_from})")
    margin = 0.0 if motion_name == "polynomial" else duration_residual_s(desc)
    if margin > 0:
        record.notes.append(f"time budget less {margin:.4f} s, the most the calibration missed a "
                            f"recorded duration by")
    # a lower VEL/ACC of the via needs a PDAT of its own: only inline forms get one
    slow_via = slack > 0 and motion.inline_form is not None and motion.kind == "PTP" and existing is None
    cases = None if motion_name == "polynomial" else model_cases(desc, dyn, model, settings, ctx_end.load)
    result = optimize_move(dyn, model, start.axes, end.axes, spec, step=settings.step_s,
                           energy_model=settings.energy_model,
                           time_tolerance=settings.time_tolerance, slack_s=slack, time_margin_s=margin,
                           slow_via=slow_via,
                           tool=ctx_end.tool, max_deviation_mm=max_dev, adjust=settings.adjust,
                           extra_limits=limits, written=as_written, original=original, cases=cases)
    original = result.original  # the optimiser's evaluation of the original program (executed motions)
    before = simulate_motion(dyn, model, start.axes, spec.original(end.axes), settings.step_s,
                             settings.energy_model, ctx_end.tool,
                             run=None if original is None else original.motion)
    if settings.energy_model == "grid" and motion_name == "polynomial":
        # the polynomial's SLSQP minimised the DC-link part: report the grid energies
        result.energy_initial_j = before.energy_j
        result.energy_optimized_j = simulate_motion(dyn, model, start.axes, spec.rewritten(
            result.via_deg, end.axes, result.via_vel_percent, result.via_acc_percent), settings.step_s,
            "grid", ctx_end.tool).energy_j
    status = str(getattr(result.status, "value", result.status))
    record.optimizer = {
        "iterations": int(result.iterations),
        "evaluations": int(result.evaluations),
        "wall_s": round(float(result.wall_s), 4),
        "status": status,
    }
    _fill_energies(record, result.energy_initial_j, result.energy_optimized_j)
    _fill_durations(record, result.duration_before_s, result.duration_before_s)
    record.speed_margin_min_deg_s = _round(result.speed_margin_deg_s, 3)
    record.max_tcp_deviation_mm = _round(result.max_tcp_deviation_mm, 2)
    via = np.asarray(result.via_deg, dtype=float)
    if status in ("failed", "infeasible-start"):
        record.status, record.reason, record.via = "skipped", result.message, None
        return None
    if status == "no-improvement" and motion_name != "polynomial":  # the original program is kept
        record.status, record.via = "unchanged", None
        record.reason = "; ".join(n for n in (note, result.message) if n)
        return None
    problem = unsafe_result(desc, result, via, max_dev)
    if not problem:
        tol = settings.time_tolerance
        budget = None if result.duration_before_s is None or motion_name == "polynomial" else \
            move_budget(original.motion, tol, slack, margin) if original is not None else \
            time_budget(result.duration_before_s, tol, slack, margin)
        written = check_written(dyn, model, start.axes, end.axes, result, spec, settings.step_s, ctx_end.tool,
                                max_dev, budget, extra_limits=limits, energy_model=settings.energy_model,
                                original=None if original is None else original.motion)
        via, problem = written.via, written.problem
    if problem:
        record.status, record.reason, record.via = "skipped", problem, None
        record.energy_optimized_j, record.saving_j, record.saving_pct = record.energy_initial_j, 0.0, 0.0
        return None
    record.via = _axes_dict(via, digits=None)
    checked = written.sim
    if cell is not None:
        _fill_clearance(record, cell, desc, checked.q, ctx_end.tool)
    _fill_energies(record, result.energy_initial_j, checked.energies[settings.energy_model])
    record.speed_margin_min_deg_s = _round(written.speed_margin_min_deg_s, 3)
    notes = saving_notes(before, checked, settings.energy_model)
    why_not = _not_worth_writing(record, before, checked, settings)
    if why_not:
        record.status, record.via = "unchanged", None
        record.reason = "; ".join([n for n in [note] if n] + [why_not])
        record.energy_optimized_j, record.saving_j, record.saving_pct = record.energy_initial_j, 0.0, 0.0
        return None
    _fill_durations(record, result.duration_before_s, written.duration_s)
    _fill_ranges(record, result.variants)
    record.status = "optimized"
    record.reason = "; ".join([n for n in [note] if n] + notes)
    if written.vel_percent is not None or written.acc_percent is not None:
        record.notes.append(f"via PDAT VEL {written.vel_percent or spec.vel_percent:g} %, "
                            f"ACC {written.acc_percent or spec.acc_percent:g} % (slack {slack:g} s)")
    return via, written.vel_percent, written.acc_percent


def model_cases(desc, dyn, model, settings: Settings, payload):
    """The controller variants the via must hold on (nominal first), or None with --nominal: each
    a :class:`ModelCase` of the variant's dynamics (the run's inertia, ``payload``, compensation,
    model and friction) and ``model`` (a ControllerMotion reads its variant's [motion] from the
    dynamics' description). The review runs the same cases."""
    if settings.nominal:
        return None
    return variant_cases(dyn, model, settings.variants, inertia=settings.inertia, payload=payload,
                         compensation=settings.compensation, model=settings.model, friction=settings.friction)


def _fill_ranges(record: MoveResult, variants) -> None:
    """[min, max] over the controller variants of saving %, time change and energy after; the
    worst time change is the move's ``time_change_s``."""
    if len(variants) < 2:
        return
    saving = [100.0 * (1.0 - v["energy_optimized_j"] / v["energy_initial_j"]) if v["energy_initial_j"] > 0
              else 0.0 for v in variants]
    change = [v["duration_after_s"] - v["duration_before_s"] for v in variants]
    after = [v["energy_optimized_j"] for v in variants]
    record.saving_pct_range = [round(min(saving), 3), round(max(saving), 3)]
    record.time_change_range_s = [round(min(change), 4), round(max(change), 4)]
    record.energy_optimized_range_j = [round(min(after), 3), round(max(after), 3)]
    saved = [v["energy_initial_j"] - v["energy_optimized_j"] for v in variants]
    record.saving_range_j = [round(min(saved), 3), round(max(saved), 3)]
    record.variants = [v["name"] for v in variants]
    record.variant_results = [{k: (round(x, 4) if isinstance(x, float) else x) for k, x in v.items()}
                              for v in variants]
    record.time_change_s = round(max(max(change), record.time_change_s or 0.0), 4)


def _not_worth_writing(record: MoveResult, before, after, settings: Settings) -> str | None:
    """Why the checked via point is not written (its saving is a model artefact, or below
    ``--min-saving`` J and :data:`SAVING_THRESHOLD_SHARE` of the move), or None."""
    saving = record.saving_j or 0.0
    artefact = artefact_note(before, after, settings.energy_model)
    if artefact:
        return f"{artefact}: the original path is kept"
    threshold = max(settings.min_saving_j, SAVING_THRESHOLD_SHARE * (record.energy_initial_j or 0.0))
    if saving < threshold:
        return (f"the via point saves {saving:.1f} J, below the {threshold:.1f} J worth writing "
                f"(--min-saving {settings.min_saving_j:g} J, {100 * SAVING_THRESHOLD_SHARE:g} % of the "
                "move): the original path is kept")
    return None


def _move_option(program, motion, key: str, given, settings: Settings):
    """(value, "krlopt.toml:LINE" or None) of a move option: flag, [[move]], command line, [[defaults]]."""
    tree = getattr(program, "tree", None)
    hints = tree.flow.hints if tree is not None else None
    return move_option(motion, key, hints, given, key in settings.given)


def _record_existing_via(program, via_motion, desc, dyn, start, end, model, spec, tool, settings,
                         record: MoveResult) -> None:
    """A move krlopt gave a via point before: report it unchanged, with its figures."""
    via = np.asarray(via_values(program, via_motion), dtype=float)
    name = via_motion.target[1:]
    step, energy_model = settings.step_s, settings.energy_model
    before = simulate_motion(dyn, model, start, spec.original(end), step, energy_model, tool)
    segments = spec.rewritten(via, end, vel_percent(program, via_motion), acc_percent(program, via_motion))
    after = simulate_motion(dyn, model, start, segments, step, energy_model, tool)
    record.status = "unchanged"
    record.reason = f"via point {name} already written by krlopt (use --update to re-optimise)"
    record.via, record.via_name = _axes_dict(via, digits=None), name
    _fill_energies(record, before.energy_j, after.energy_j)
    _fill_durations(record, move_duration(before), move_duration(after))
    record.speed_margin_min_deg_s = round(after.speed_margin_min_deg_s, 3)
    record.max_tcp_deviation_mm = round(path_deviation_mm(desc, after.q, before.q, tool), 2)


@lru_cache(maxsize=4)
def _cached_cell(path: str, stamp):
    from .cell import load_cell

    return load_cell(path)


def _load_run_cell(path: str):
    """The run's ``--cell``, read once per process and file version (a worker handles many programs)."""
    stat = Path(path).stat()
    return _cached_cell(path, (stat.st_mtime_ns, stat.st_size))


def _cell_limits(settings: Settings, workspaces, desc, tool):
    """The cell of the move (``--cell`` plus the KUKA workspaces of its backup, ``workspaces`` =
    (cartesian, axis)) and its limits on this move (clearance, workspaces) as
    :class:`~krlopt.optimize.limits.Limit` objects for the optimiser and the safety re-check."""
    cell = _load_run_cell(settings.cell) if settings.cell else None
    if cell is None and not any(workspaces):
        return None, []
    from .cell import Cell, cell_limits

    cell = (cell or Cell(None)).with_workspaces(*workspaces)
    return cell, cell_limits(cell, desc, tool)


def _fill_clearance(record: MoveResult, cell, desc, q_deg, tool) -> None:
    from .cell import clearance_summary

    clearance, obstacle = clearance_summary(cell, desc, q_deg, tool)
    record.min_clearance_mm = None if clearance is None else round(float(clearance), 1)
    record.closest_obstacle = obstacle


def _fill_duration_kind(record: MoveResult, spec: MoveSpec, following) -> None:
    """Say how the move's durations are timed (krlopt.motion.timing): ``duration_kind`` and a note."""
    nxt, why = following
    kind = TO_NEXT_MOTION if spec.approx.blends and nxt is not None else TO_STANDSTILL
    record.duration_kind = kind
    if spec.approx.blends:
        record.notes.append(duration_note(spec.approx, kind, nxt.label if nxt is not None else why))


def _fill_durations(record: MoveResult, before, after) -> None:
    if before is None or after is None:
        return
    record.duration_before_s = round(float(before), 4)
    record.duration_after_s = round(float(after), 4)
    record.time_change_s = round(float(after) - float(before), 4)


def _round(value, digits):
    return None if value is None or not math.isfinite(float(value)) else round(float(value), digits)


def _fill_energies(record: MoveResult, before: float, after: float) -> None:
    record.energy_initial_j = round(float(before), 3)
    record.energy_optimized_j = round(float(after), 3)
    record.saving_j = round(float(before) - float(after), 3)
    record.saving_pct = round(100.0 * record.saving_j / before, 3) if before > 0 else 0.0


def process_program(job: ProgramJob, settings: Settings) -> ProgramOutcome:
    """Process one program; every failure becomes a record, nothing is raised.

    BLAS runs single-threaded here: a multi-threaded sum changes the last bits of results,
    and the optimiser would then find other via points in a Dask worker (which limits BLAS
    to one thread) than in this process. Batches run in parallel per file instead.
    """
    with threadpool_limits(limits=1, user_api="blas"):
        try:
            return _process_program(job, settings)
        except Exception as exc:  # the start analysis, planning, ...: this file fails, the batch goes on
            main_rel = job.src_rel or job.dat_rel
            if not isinstance(exc, KrlError):
                exc = RuntimeError(f"internal error: {exc!r}\n{traceback.format_exc(limit=3)}")
            return ProgramOutcome(files=[FileResult(main_rel, "failed", error=error_record(exc, main_rel))])


def _process_program(job: ProgramJob, settings: Settings) -> ProgramOutcome:
    outcome = ProgramOutcome()
    main_rel = job.src_rel or job.dat_rel
    try:
        program = parse_program(job.src, job.dat) if job.src else None
    except KrlError as exc:
        outcome.files.append(FileResult(main_rel, "failed", error=error_record(exc, main_rel)))
        return outcome
    except Exception as exc:  # a bug: report it as a failure of this file, go on with others
        outcome.files.append(FileResult(main_rel, "failed", error=error_record(
            RuntimeError(f"internal error: {exc!r}\n{traceback.format_exc(limit=3)}"), main_rel)))
        return outcome
    if program is None:
        return outcome
    config_path = job.config
    if job.tree is not None:  # the start analysis with the routines and points of the whole tree
        program.tree = job.tree
        analyse_program(program, job.tree)
        config_path = config_path or job.tree.config_for(job.src)
    try:
        config = load_config(config_path) if config_path is not None else None
    except KrlError as exc:
        config = None
        config_error = str(exc).splitlines()[0]  # file:line:column: message, not the caret lines
    else:
        config_error = None
    to_write = []
    skipped = {id(m) for m in skipped_by_flag(program)} if not settings.written_only else set()
    chosen = {id(m) for m in selected_motions(program, settings.all_ptp, settings.written_only)}
    for motion in [m for m in program.motions if id(m) in chosen or id(m) in skipped]:
        record = _move_record(program, job, motion, settings)
        outcome.moves.append(record)
        if id(motion) in skipped:
            record.reason = SKIP_REASON
            continue
        if motion.flag is not None and motion.flag.error is not None:  # this move fails, the others go on
            record.status, record.reason = "failed", str(motion.flag.error).splitlines()[0]
            continue
        robot_skip = getattr(job.tree_robot, "skip_reason", None)  # a robot krlopt has no data of
        if robot_skip:
            record.status, record.reason, record.robot = "skipped", robot_skip, job.tree_robot.label
            continue
        reason = _why_not_optimisable(motion)
        if reason:
            # a flagged move is a request: not being able to do it is a failure to fix;
            # an unflagged one (--all-ptp) is only passed over
            record.status = "failed" if motion.flag is not None else "skipped"
            record.reason = reason
            continue
        try:
            existing = existing_via(program, motion)
            via = _optimise_move(program, job, motion, config, settings, record, existing)
        except KrlError as exc:  # failed when the programmer asked for the move, else skipped
            record.status = "failed" if motion.flag is not None else "skipped"
            record.reason = str(exc).splitlines()[0]
            if config_error:
                record.reason += f" ($config.dat: {config_error})"
            continue
        except Exception as exc:  # pragma: no cover - a bug, reported not raised
            record.status, record.reason = "failed", f"internal error: {exc!r}"
            continue
        if via is not None:  # (axes, via VEL or None, via ACC or None)
            to_write.append((motion, record, via, existing))
    _plan_writes(program, job, settings, to_write, outcome)
    return outcome


def _plan_writes(program, job, settings, to_write, outcome: ProgramOutcome) -> None:
    """Plan the insertions of one program; a failed plan leaves its files unchanged."""
    main_rel = job.src_rel or job.dat_rel
    optimized = [r for _, r, _, _ in to_write]
    result = FileResult(main_rel, "unchanged", moves=len(outcome.moves), optimized=len(optimized))
    outcome.files.append(result)
    if not to_write:
        return
    if settings.dry_run:
        result.status = "dry-run"
        return
    inserts = [(m, r, v) for m, r, v, e in to_write if e is None]
    updates = [(e, r, v) for _, r, v, e in to_write if e is not None]
    try:
        edit = plan_via_points(program, [(m, v[0]) for m, _, v in inserts],
                               updates=[(e, v[0]) for e, _, v in updates],
                               speeds=[v[1:] for _, _, v in inserts])
    except KrlError as exc:
        for record in optimized:
            record.status, record.reason = "failed", f"not written: {str(exc).splitlines()[0]}"
            record.via = None
        result.status, result.error = "failed", error_record(exc, main_rel)
        return
    # the edit lists the inserted vias first, then the updated ones, each in the order given
    for record, planned in zip([r for _, r, _ in inserts] + [r for _, r, _ in updates], edit.vias,
                               strict=True):
        record.via_name = planned.name
        record.via = _axes_dict(planned.via_deg, digits=None)
    src_bytes, dat_bytes = edit.src_bytes, edit.dat_bytes
    if src_bytes != program.src.raw:
        outcome.outputs[job.src_rel] = src_bytes
    if job.dat_rel and dat_bytes is not None and dat_bytes != program.dat.source.raw:
        outcome.outputs[job.dat_rel] = dat_bytes
    result.status = "written"
