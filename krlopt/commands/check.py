"""`krlopt check BEFORE AFTER --orig ORIG --out OUT`: each via point's forecast beside the robot's."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import KrlError
from ._common import CommandError, finite, format_option, json_dumps, variant_choice, variant_options

EXIT_OK, EXIT_PARTIAL, EXIT_REVERT = 0, 1, 3


@click.command("check")
@click.argument("before_trace", metavar="BEFORE_TRACE", type=click.Path(path_type=str))
@click.argument("after_trace", metavar="AFTER_TRACE", type=click.Path(path_type=str))
@click.option("--orig", type=click.Path(exists=True, path_type=Path), required=True,
              help="The programs as they were (optimize's input).")
@click.option("--out", type=click.Path(exists=True, path_type=Path), required=True,
              help="The programs optimize wrote (with the via points).")
@click.option("--robot", default=None, metavar="NAME|FILE",
              help="Built-in robot name or a robot description .toml [default: kr210-r2700-2].")
@click.option("--time-tolerance", type=click.FloatRange(0, 1), default=0.02, show_default=True,
              callback=finite, help="Share of the measured original duration a via point may cost.")
@click.option("--slack", "slack_s", type=click.FloatRange(0, 600), default=0.0, show_default=True,
              callback=finite, metavar="S", help="Seconds every move may cost (;@krlopt slack= overrides).")
@click.option("--override", "override_pct", type=click.FloatRange(min=0, min_open=True, max=100),
              default=None, metavar="PCT",
              help="The override the recordings ran at, where they do not carry it.")
@click.option("--pose-tolerance", type=click.FloatRange(min=0), default=2.0, show_default=True, metavar="DEG",
              help="Without motion info, a recorded move matches when its ends are this close.")
@click.option("--report", "report_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              metavar="FILE.json", help="Write the report (JSON) here, for `krlopt revert --from-check`.")
@variant_options
@format_option
def command(before_trace, after_trace, orig, out, robot, time_tolerance, slack_s, override_pct,
            pose_tolerance, report_path, robust, variant_names, fmt) -> None:
    """Check the via points on the robot: BEFORE_TRACE records ORIG running, AFTER_TRACE records
    OUT running (KUKA.Trace recordings by any file or prefix, or CSV/RSI logs).

    Per via point: the forecast time change and saving (the original and the rewritten program
    simulated as optimize does) beside the measured ones, and a verdict: kept, or "costs +0.12 s,
    over the 0.031 s tolerance: revert". Moves are matched by module and line of the motion
    info, else by pose; the AFTER run must then have gone through OUT's via point by its axis
    positions, else it is "re-record" (a recording of another via point of that name). Exits 3
    when a via point costs more time than its budget (the time tolerance of the measured
    original duration, or the move's slack), 1 when some via point is not recorded or to
    re-record.
    """
    from ..emit.write import write_atomic
    from ..measure.check import NOT_RECORDED, RE_RECORD, check
    from ..measure.load import load_measurement

    chosen = variant_choice(robot, robust, variant_names)
    try:
        before = load_measurement(before_trace, robot=robot, override_pct=override_pct)
        after = load_measurement(after_trace, robot=robot, override_pct=override_pct)
        report = check(before, after, orig, out, robot=robot, time_tolerance=time_tolerance,
                       slack_s=slack_s, pose_tolerance=pose_tolerance, **chosen)
    except KrlError as exc:
        raise CommandError(str(exc)) from None
    document = report.to_dict()
    if report_path is not None:
        try:
            write_atomic(report_path, (json_dumps(document) + "\n").encode("utf-8"))
        except KrlError as exc:
            raise CommandError(str(exc)) from None
    for warning in report.warnings:
        click.echo(f"Warning: {warning}", err=True)
    click.echo(json_dumps(document) if fmt == "json" else _table(report))
    if report.to_revert:
        raise SystemExit(EXIT_REVERT)
    if any(m.verdict in (NOT_RECORDED, RE_RECORD) for m in report.moves):
        raise SystemExit(EXIT_PARTIAL)


def _tail(text: str, width: int) -> str:
    return text if len(text) <= width else "..." + text[-(width - 3):]


def _f(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _range(pair) -> str:
    return "-" if pair is None else f"{pair[0]:+.3f}..{pair[1]:+.3f}"


def _table(report) -> str:
    lines = [f"{'program':<22} {'line':>5} {'via point':<16} {'fc_dt_s':>8} {'fc_save_J':>9} "
             f"{'fc_dt_range_s':>15} {'meas_dt_s':>9} {'meas_save_J':>11} {'budget_s':>8}  verdict"]
    for m in report.moves:
        lines.append(f"{_tail(m.file, 22):<22} {m.line:>5} {m.via_point[-16:]:<16} "
                     f"{m.forecast_change_s:>+8.3f} "
                     f"{m.forecast_saving_j:>9.1f} {_range(m.forecast_change_range_s):>15} "
                     f"{_f(m.measured_change_s, '+9.3f'):>9} "
                     f"{_f(m.measured_saving_j, '11.1f'):>11} {_f(m.budget_s, '8.3f'):>8}  "
                     f"{m.verdict}: {m.reason}")
    bad = report.to_revert
    from ..measure.check import KEPT, NOT_RECORDED, RE_RECORD

    kept = sum(m.verdict == KEPT for m in report.moves)
    other = [m for m in report.moves if m.verdict == RE_RECORD]
    missing = sum(m.verdict == NOT_RECORDED for m in report.moves)
    lines.append(f"{len(report.moves)} via point(s): {kept} kept, {len(bad)} to revert"
                 + (f" ({', '.join(f'{m.file}:{m.line} {m.via_point}' for m in bad)})" if bad else "")
                 + (f", {len(other)} to re-record (the after recording ran another via point: "
                    f"{', '.join(f'{m.file}:{m.line} {m.via_point}' for m in other)})" if other else "")
                 + (f", {missing} not recorded" if missing else ""))
    return "\n".join(lines)
