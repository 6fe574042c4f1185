"""`krlopt measure`: energy of moves recorded on the robot, optionally beside the model."""

from __future__ import annotations

import click

from ..errors import KrlError
from ..measure.program import program_move_next, program_segments
from ..motion.base import MOTION_MODELS
from ..motion.energy import ENERGY_MODELS
from ._common import CommandError, axes_from_option, finite, format_option, implied_motion, json_dumps


@click.command("measure")
@click.argument("log", type=click.Path(dir_okay=False, path_type=str))
@format_option
@click.option("--plot", type=click.Path(dir_okay=False, path_type=str), metavar="FILE.png",
              help="Write a PNG of the measured summed power (and the simulated one with --compare).")
@click.option("--threshold", "threshold_w", type=click.FloatRange(min=0, min_open=True), default=50.0,
              show_default=True, metavar="W",
              help="A move is found where the summed |power| of the axes rises above this (CSV, "
                   "RSI); it is then timed by its axes, from the onset to standstill.")
@click.option("--release", "release_w", type=click.FloatRange(min=0), default=None, metavar="W",
              help="Level down to which a move is widened [default: 5x the noise floor at rest, "
                   "at least 1 % of --threshold].")
@click.option("--min-duration", type=click.FloatRange(min=0), default=0.1, show_default=True,
              metavar="S", help="Shorter moves are dropped as noise.")
@click.option("--merge-gap", type=click.FloatRange(min=0), default=0.1, show_default=True, metavar="S",
              help="Moves separated by less than this are joined, unless every axis rested between "
              "them (an exact stop).")
@click.option("--cutoff", "cutoff_hz", type=click.FloatRange(min=0, min_open=True), default=10.0,
              show_default=True, metavar="HZ",
              help="Butterworth low-pass corner for speeds and accelerations.")
@click.option("--order", type=click.IntRange(1, 8), default=4, show_default=True,
              help="Butterworth filter order (run forwards and backwards: zero phase).")
@click.option("--torque-tag", default="Torque", show_default=True, metavar="NAME",
              help="RSI element holding the gear torques as attributes A1..A6.")
@click.option("--angle-tag", default="AIPos", show_default=True, metavar="NAME",
              help="RSI element holding the axis angles as attributes A1..A6.")
@click.option("--strict", is_flag=True,
              help="An unreadable RSI line is an error (default: skipped, counted, warned).")
@click.option("--override", "override_pct", type=click.FloatRange(min=0, min_open=True, max=100),
              default=None, metavar="PCT", help="KUKA.Trace: the program override the recording ran "
              "at, where it does not carry it itself [default: the recording's, else 100].")
@click.option("--compare", nargs=2, metavar="START END", default=None,
              help="Simulate START -> END (KRL axis aggregates, degrees) with the model and show it "
                   "beside the matching measured move.")
@click.option("--via", default=None, metavar="AXIS",
              help="With --compare: simulate through this via point (KRL axis aggregate) at half "
                   "the move time [default: the midpoint, i.e. the plain PTP move].")
@click.option("--duration", type=click.FloatRange(min=0.05, max=600), default=None, metavar="S",
              callback=finite,
              help="With --compare: simulated duration, and the move matched is the one whose "
                   "duration is closest [default: the move whose start/end angles are closest, "
                   "simulated with its measured duration].")
@click.option("--pose-tolerance", "pose_tolerance", type=click.FloatRange(min=0), default=2.0,
              show_default=True, metavar="DEG",
              help="With --compare/--program: a move matched by pose or duration must start and end "
                   "within this of the poses compared; otherwise an error names the closest move.")
@click.option("--move", "move_number", type=click.IntRange(min=1), default=None, metavar="N",
              help="With --compare: compare with move N (1-based).")
@click.option("--program", "program_path", type=click.Path(exists=True, dir_okay=False), default=None,
              metavar="FILE.src", help="Instead of --compare: the move at --line of this program (its "
              "start, end, duration flag and any via point krlopt wrote; tool/load from $config.dat).")
@click.option("--line", "program_line", type=click.IntRange(min=1), default=None, metavar="N",
              help="With --program: the line of the move's motion statement.")
@click.option("--root", "program_root", type=click.Path(exists=True, file_okay=False), default=None,
              metavar="DIR", help="With --program: the backup (input folder) the program belongs to, as "
              "given to optimize [default: the folder that holds the backup's KRC/ or R1/ folder if the "
              "program lies below one, else the program's own folder].")
@click.option("--hints", "hints_path", type=click.Path(exists=True, dir_okay=False), default=None,
              help="With --program: the project file with facts the code cannot show, as given to "
                   "optimize [default: krlopt.toml at --root].")
@click.option("--robot", default=None, metavar="NAME|FILE",
              help="Built-in robot name or a robot description .toml [default: kr210-r2700-2].")
@click.option("--model", type=click.Choice(["rigid", "thesis2023"]), default="rigid", show_default=True,
              help="Dynamics model for --compare.")
@click.option("--no-compensation", is_flag=True, help="With --compare: simulate without weight compensation.")
@click.option("--no-friction", is_flag=True,
              help="With --compare: simulate without the joint friction (the first-wave rigid model).")
@click.option("--energy", "energy_model", type=click.Choice(ENERGY_MODELS),
              default="dc-bus", show_default=True,
              help="With --compare: the energy model of the headline error (all are listed).")
@click.option("--motion", "motion_name", type=click.Choice(MOTION_MODELS), default=None,
              help="With --compare/--program: the motion model [default: controller, the motion the KR C "
                   "runs for the program as written, as optimize forecasts it; polynomial, the thesis' "
                   "fixed-duration polynomial, is implied by --model thesis2023 and --duration].")
def command(log, fmt, plot, threshold_w, release_w, min_duration, merge_gap, cutoff_hz, order, torque_tag,
            angle_tag, strict, override_pct, compare, via, duration, pose_tolerance, move_number,
            program_path, program_line, program_root, hints_path, robot, model, no_compensation, no_friction,
            energy_model, motion_name) -> None:
    """Energy of the moves recorded on the robot, per energy model.

    LOG is a CSV with columns time_s, a1..a6 (deg) and tau1..tau6 (gear-output torque, Nm),
    ',' or ';' separated, or a log of KUKA RSI XML telegrams, one <Rob> element per line
    (angles in <AIPos A1=.. ..>, torques in <Torque A1=.. ..> or --torque-tag, time from
    <IPOC> in ms), or a KUKA.Trace recording given by any of its files or its prefix
    (NAME_KRCIpo.dat, NAME_NextGenDrive#1.dat, NAME_PROG.TXT, or NAME). Speeds come from the
    difference quotient, filtered by a zero-phase Butterworth low pass (--cutoff, --order);
    power P = tau * speed per axis; moves are found where the summed |power| exceeds --threshold
    (KUKA.Trace: one move per motion of its PROG.TXT, else by axis motion), and every format
    times a move alike by its axes, from the onset to standstill (docs/commissioning.md 2.2).
    Energies: dc-bus, per-axis and regen (J), summed over that time.

    With --compare START END the model simulates that move and its figures are shown beside
    the matched measured move, with the error in % ((simulated - measured) / measured).
    --program FILE.src --line N takes the move from a program instead, as krlopt wrote it; its
    start comes from the start analysis of the whole backup (--root), as in optimize, and the
    controller's motion runs it with the program's VEL, ACC and blends (the via's own PDAT).
    Its duration is timed as optimize and check time it: until the next motion starts where the
    move's end blends into a motion optimize knows, else to standstill (JSON
    forecast_duration_kind: to_next_motion or to_standstill).
    """
    if (program_path is None) != (program_line is None):
        raise click.UsageError("--program and --line go together")
    if program_root is not None and program_path is None:
        raise click.UsageError("--root needs --program FILE --line N")
    if hints_path is not None and program_path is None:
        raise click.UsageError("--hints needs --program FILE --line N")
    if program_path is not None and (compare is not None or via is not None):
        raise click.UsageError("give either --compare START END or --program FILE --line N")
    if (duration is not None or move_number is not None or via is not None) and compare is None \
            and program_path is None:
        raise click.UsageError("--via, --duration and --move need --compare START END (or --program)")
    start = end = via_deg = payload = segments = None
    motion_name = implied_motion(motion_name, model, duration)
    if compare is not None:
        start = axes_from_option(compare[0], "--compare START")
        end = axes_from_option(compare[1], "--compare END")
        via_deg = axes_from_option(via, "--via") if via is not None else None
    try:
        if program_path is not None:
            root = _program_root(program_path, program_root)
            written, next_motion = program_move_next(program_path, program_line, robot, root, hints_path)
            start, end, via_deg, payload = written.start, written.end, written.via, written.context.load
            if motion_name == "polynomial" and duration is None:
                duration = written.duration_s  # the flag's duration=, if any
            segments = program_segments(written, next_motion)  # a blended end: into the next motion
        document, text, warnings = _run(log, plot, threshold_w, release_w, min_duration, merge_gap,
                                        cutoff_hz, order, torque_tag, angle_tag, strict, start, end,
                                        via_deg, duration, move_number, robot, model, not no_compensation,
                                        payload, by_pose=program_path is not None, override_pct=override_pct,
                                        pose_tolerance=pose_tolerance,
                                        friction=not no_friction, energy_model=energy_model,
                                        motion_name=motion_name, segments=segments)
    except KrlError as exc:
        raise CommandError(str(exc)) from None
    for warning in warnings:
        click.echo(f"Warning: {warning}", err=True)
    click.echo(json_dumps(document) if fmt == "json" else text)


def _run(log, plot, threshold_w, release_w, min_duration, merge_gap, cutoff_hz, order, torque_tag,
         angle_tag, strict, start, end, via_deg, duration, move_number, robot, model, compensation,
         payload=None, by_pose=False, friction=True, energy_model="dc-bus", motion_name="controller",
         segments=None, override_pct=None, pose_tolerance=2.0):
    from ..measure.compare import compare as compare_move
    from ..measure.load import load_measurement
    from ..measure.segment import Segmentation
    from ..report.measurement_plot import plot_measurement
    from ..robot.dynamics import build_dynamics

    settings = Segmentation(threshold_w=threshold_w, release_w=release_w, min_duration_s=min_duration,
                            merge_gap_s=merge_gap)
    result = load_measurement(log, settings, cutoff_hz=cutoff_hz, order=order, robot=robot,
                              override_pct=override_pct, torque_tag=torque_tag, angle_tag=angle_tag,
                              strict=strict)
    document = result.to_dict()
    comparison = None
    if start is not None:
        dyn = build_dynamics(robot, payload=payload, compensation=compensation, model=model,
                             friction=friction)
        motion = None
        if motion_name == "controller":
            from ..motion.controller import ControllerMotion

            motion = ControllerMotion.from_description(dyn.desc)
        comparison = compare_move(result, start, end, via_deg=via_deg, duration=duration, number=move_number,
                                  dynamics=dyn, by_pose=by_pose, motion=motion, segments=segments,
                                  pose_tolerance_deg=pose_tolerance)
        document["compare"] = comparison.to_dict()
        document["compare"]["energy_model"] = energy_model
        document["compare"]["motion"] = motion_name
    if plot:
        plot_measurement(result, plot, comparison)
    return document, _table(document), result.warnings


def _program_root(path, root):
    """The backup root of ``path``: ``root`` (checked to hold it) or :func:`backup_root`."""
    from pathlib import Path

    from ..krl.discover import backup_root

    if root is None:
        return backup_root(Path(path))
    if not Path(path).resolve().is_relative_to(Path(root).resolve()):
        raise click.UsageError(f"--program {path} does not lie inside --root {root}")
    return Path(root)


# how the simulated duration is timed (JSON forecast_duration_kind, krlopt.motion.timing), in the table
_DURATION_KIND_TEXT = {"to_standstill": "to standstill", "to_next_motion": "until the next motion starts"}


def _fmt(value, spec=".1f") -> str:
    return "-" if value is None else format(value, spec)


def _table(doc: dict) -> str:
    if doc.get("format") == "kuka-trace":
        lines = [_trace_table(doc)]
    else:
        lines = [f"{doc['file']}: {doc['samples']} samples every {doc['step_s'] * 1e3:.3g} ms, "
                 f"{len(doc['moves'])} move(s) above {doc['threshold_w']:g} W"]
        lines.append(f"{'move':>4} {'start_s':>8} {'end_s':>8} {'dur_s':>6} {'dc-bus_J':>9} "
                     f"{'per-axis_J':>10} {'regen_J':>9} {'peak_W':>8}")
        for m in doc["moves"]:
            e = m["energy_j"]
            lines.append(f"{m['move']:>4} {m['start_s']:>8.3f} {m['end_s']:>8.3f} {m['duration_s']:>6.3f} "
                         f"{e['dc-bus']:>9.1f} {e['per-axis']:>10.1f} {e['regen']:>9.1f} "
                         f"{round(m['peak_power_w']):>8d}")
    cmp = doc.get("compare")
    if cmp:
        lines.append("")
        which = f"move {cmp['move']}" + (f"+{cmp['joined_with']} (a via and its move)"
                                          if cmp.get("joined_with") else "")
        lines.append(f"compare with {which} (matched by {cmp['matched_by']}; measured "
                     f"{cmp['measured_duration_s']:.3f} s, simulated {cmp['simulated_duration_s']:.3f} s "
                     f"{_DURATION_KIND_TEXT[cmp['forecast_duration_kind']]}, "
                     f"ends differ by up to {cmp['pose_error_deg']:.2f} deg)")
        lines.append(f"{'model':>9} {'measured_J':>11} {'simulated_J':>12} {'error_%':>8}")
        for model, measured in cmp["measured_j"].items():
            lines.append(f"{model:>9} {measured:>11.1f} {cmp['simulated_j'][model]:>12.1f} "
                         f"{_fmt(cmp['error_pct'][model], '+.1f'):>8}")
        lines.append(f"{'peak W':>9} {round(cmp['measured_peak_power_w']):>11d} "
                     f"{round(cmp['simulated_peak_power_w']):>12d}")
        model = cmp.get("energy_model", "dc-bus")
        lines.append(f"{model}: simulated {cmp['simulated_j'][model]:.1f} J against measured "
                     f"{cmp['measured_j'][model]:.1f} J ({_fmt(cmp['error_pct'][model], '+.1f')} %)")
        lines.append(f"friction: {cmp['friction_j']:.1f} J in the model "
                     f"({_fmt(cmp['friction_share_pct'])} % of its dc-bus energy), "
                     f"{cmp['friction_measured_j']:.1f} J on the measured speeds "
                     f"({_fmt(cmp['friction_measured_share_pct'])} % of the measured)")
    return "\n".join(lines)


def _trace_table(doc: dict) -> str:
    """The moves of a KUKA.Trace recording: where in the program, planned and measured time."""
    torque = doc["torque_axes"]
    covered = "all axes" if len(torque) == 6 else ("no torques" if not torque else
                                                   "axes " + ",".join(map(str, torque)))
    lines = [f"{doc['file']} (KUKA.Trace, {doc['robot_type'] or 'robot type not recorded'}): "
             f"{doc['samples']} samples every {doc['step_s'] * 1e3:.3g} ms, {len(doc['moves'])} move(s) "
             f"by {doc['segmented_by']}; energies from {covered}"]
    lines.append(f"{'move':>4} {'module':<18} {'line':>5} {'type':<4} {'start_s':>8} {'plan_s':>7} "
                 f"{'ovr_%':>5} {'expect_s':>8} {'dur_s':>6} {'dc-bus_J':>9} {'peak_W':>7}")
    for m in doc["moves"]:
        plan, expect = _fmt(m["planned_duration_s"], ".3f"), _fmt(m["expected_duration_s"], ".3f")
        lines.append(f"{m['move']:>4} {(m['module'] or '-')[:18]:<18} {m['line'] or '-':>5} "
                     f"{(m['type'] or '-')[:4]:<4} {m['start_s']:>8.3f} {plan:>7} "
                     f"{_fmt(m['override_pct'], '.0f'):>5} {expect:>8} {m['duration_s']:>6.3f} "
                     f"{m['energy_j']['dc-bus']:>9.1f} {round(m['peak_power_w']):>7d}")
    if doc.get("timing_check"):
        lines.append(doc["timing_check"]["summary"])
    lines += [f"assumed: {text}" for text in doc.get("assumptions", [])]
    return "\n".join(lines)
