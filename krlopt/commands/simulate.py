"""`krlopt simulate`: one move as the optimiser sees it."""

from __future__ import annotations

import warnings

import click
import numpy as np

from ..errors import KrlError
from ..krl.model import Frame, Load
from ..motion.timing import TO_NEXT_MOTION
from ..robot.payload import DefaultLoadWarning
from ._common import (
    axes_from_option,
    dynamics_options,
    finite,
    format_option,
    implied_motion,
    json_dumps,
    parse_aggregate_option,
    variant_choice,
    variant_options,
)


def _frame(agg, option: str) -> Frame:
    values = {}
    for key in ("X", "Y", "Z", "A", "B", "C"):
        v = agg.number(key) if agg is not None else None
        values[key.lower()] = 0.0 if v is None else v
    return Frame(**values)


def _load_option(text: str | None) -> Load | None:
    """``{M 150,CM {X 0,...,C 0},J {X 5,Y 5,Z 5}}`` -> Load (kg, mm/deg, kg m^2)."""
    if text is None:
        return None
    agg = parse_aggregate_option(text, "--payload")
    mass = agg.number("M")
    if mass is None:
        raise click.BadParameter(f"no mass M in {text!r}", param_hint="--payload")
    cm, j = agg.get("CM"), agg.get("J")
    if cm is not None and not hasattr(cm, "number"):
        raise click.BadParameter("CM must be a frame {X ..,Y ..,Z ..,A ..,B ..,C ..}", param_hint="--payload")
    if j is not None and not hasattr(j, "number"):
        raise click.BadParameter("J must be {X ..,Y ..,Z ..}", param_hint="--payload")
    inertia = tuple((j.number(k) or 0.0) if j is not None else 0.0 for k in ("X", "Y", "Z"))
    return Load(mass_kg=mass, cm=_frame(cm, "--payload"), inertia=inertia)


def _end_blend(text, next_text, motion_name, vel_percent, acc_percent):
    """(the end's Approximation, the NextMotion or None) of ``--end-blend`` and ``--next``."""
    from ..jointspace import DEFAULT_CDIS_MM, DEFAULT_CPTP_PERCENT
    from ..motion.base import EXACT_STOP, Approximation, NextMotion, PtpSegment

    if text is None:
        if next_text is not None:
            raise click.UsageError("--next needs --end-blend (an exact stop blends into nothing)")
        return EXACT_STOP, None
    if motion_name != "controller":
        raise click.UsageError("--end-blend needs the controller motion (the polynomial ends at rest)")
    defaults = {"C_PTP": DEFAULT_CPTP_PERCENT, "C_DIS": DEFAULT_CDIS_MM, "C_VEL": 100.0}  # as a program's
    kind, _, value = text.strip().upper().partition("=")
    if kind not in defaults:
        raise click.BadParameter(f"{text!r}: C_PTP, C_DIS or C_VEL, optionally =VALUE",
                                 param_hint="--end-blend")
    try:
        number = float(value) if value else defaults[kind]
    except ValueError:
        raise click.BadParameter(f"{value!r} is not a number", param_hint="--end-blend") from None
    if not (np.isfinite(number) and number > 0):
        raise click.BadParameter("the value must be positive", param_hint="--end-blend")
    approx = Approximation("c" + kind[2:].lower(), number)
    if next_text is None:
        return approx, None
    target = np.array(axes_from_option(next_text, "--next"))
    return approx, NextMotion("--next", PtpSegment(target, vel_percent, acc_percent))


def _tool_option(text: str | None) -> Frame | None:
    return None if text is None else _frame(parse_aggregate_option(text, "--tool"), "--tool")


def _power_timed(dyn, sim) -> float | None:
    """The duration as the thesis timed its moves: between the crossings of the description's
    ``thesis_timing_power_share`` of the peak rigid-body power (None without that share)."""
    from ..motion.controller import threshold_timed

    share = dyn.desc.raw.get("motion", {}).get("thesis_timing_power_share")
    if share is None:
        return None
    qd = np.radians(sim.qd)  # the calibration times the rigid-body power (friction fitted after)
    rigid = (sim.power - dyn.friction_torques(qd) * qd).sum(axis=1)
    return float(threshold_timed(sim.t, rigid, float(share)))


def _variant_figures(dyn, variant_dyn, run_variant, names=None) -> dict:
    """Each controller variant's duration (to standstill, and power-timed) and energy, and their
    ranges: ``variants`` and ``duration_range_s``, ``duration_power_timed_range_s``, ``energy_range_j``."""
    from ..motion.controller import ControllerMotion
    from ..motion.timing import move_duration
    from ..motion.variants import motion_variants

    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DefaultLoadWarning)
        for v in motion_variants(dyn.desc, names):
            vdyn = dyn if v.desc is dyn.desc else variant_dyn(v.desc)
            vsim = run_variant(vdyn, ControllerMotion.from_description(v.desc))
            rows.append({"name": v.name, "duration_s": move_duration(vsim),
                         "duration_power_timed_s": _power_timed(vdyn, vsim),
                         "energy_j": float(vsim.energy_j)})

    def span(key):
        values = [r[key] for r in rows if r[key] is not None]
        return [min(values), max(values)] if values else None

    return {"variants": rows, "duration_range_s": span("duration_s"),
            "duration_power_timed_range_s": span("duration_power_timed_s"),
            "energy_range_j": span("energy_j")}


def _kind_text(summary: dict) -> str:
    """How a blended end's duration is timed (krlopt.motion.timing), for the table; an exact stop
    runs to standstill, as it always did (nothing said)."""
    if summary.get("duration_kind") == TO_NEXT_MOTION:
        return f", until the next motion starts; to standstill {summary['duration_to_standstill_s']:.3f} s"
    if summary.get("next_motion_start_s") is not None:
        return (f", to standstill: the end blends into an unknown motion, which would start at "
                f"{summary['next_motion_start_s']:.3f} s")
    return ""


def _table(summary: dict) -> str:
    lines = [
        f"energy        {summary['energy_j']:10.1f} J ({summary['energy_model']})",
        "energies      " + ", ".join(f"{k} {v:.1f} J" for k, v in summary["energies_j"].items()),
        f"friction      {summary['friction_j']:10.1f} J dissipated in the joints",
        f"duration      {summary['duration_s']:10.3f} s ({summary['samples']} samples, "
        f"{summary.get('motion', 'polynomial')} motion{_kind_text(summary)})",
    ]
    if "duration_power_timed_s" in summary:
        lines.append(f"timed         {summary['duration_power_timed_s']:10.3f} s between the crossings of "
                     f"{100 * summary['power_timing_share']:.0f} % of the peak rigid-body power (how "
                     "the thesis timed its measured moves; the calibration's measure)")
    if len(summary.get("variants", [])) > 1:
        next_motion = summary.get("duration_kind") == TO_NEXT_MOTION
        head = "to next motion [s]" if next_motion else " to standstill [s]"
        lines.append(f"variant                  {head}  power-timed [s]  energy [J]")
        for v in summary["variants"]:
            timed = "-" if v["duration_power_timed_s"] is None else f"{v['duration_power_timed_s']:.3f}"
            lines.append(f"  {v['name']:<24}{v['duration_s']:17.3f}  {timed:>15}  {v['energy_j']:10.1f}")
        lo, hi = summary["duration_range_s"]
        elo, ehi = summary["energy_range_j"]
        timed = summary.get("duration_power_timed_range_s")
        lines.append(f"  {'range':<24}{lo:8.3f}-{hi:.3f}  "
                     + ("" if timed is None else f"{timed[0]:.3f}-{timed[1]:.3f}  ")
                     + f"{elo:.1f}-{ehi:.1f}")
    rows = [
        ("axis", [f"A{i}" for i in range(1, 7)]),
        ("energy J", summary["energy_per_axis_j"]),
        ("speed deg/s", summary["peak_speed_deg_s"]),
        ("acc deg/s2", summary["peak_acc_deg_s2"]),
        ("torque Nm", summary["peak_torque_nm"]),
    ]
    if summary["via_deg"] is not None:
        rows.append(("via deg", summary["via_deg"]))
    source = summary.get("via_source")
    if source == "midpoint":
        polynomial = summary.get("motion", "polynomial") == "polynomial"
        lines.append("via           the midpoint of start and end, put in by default (no --via given; "
                     + ("the polynomial's point at half the move time, the move as written; " if polynomial
                        else "written as PTP ... C_DIS; ") + "--no-via: the move without a via point)")
    elif source == "none":
        lines.append("via           none (the move as written)")
    for name, values in rows:
        cells = [v if isinstance(v, str) else f"{v:.2f}" for v in values]
        lines.append(f"{name:<12}" + "".join(f"{c:>11}" for c in cells))
    lines.append(f"speed margin  {summary['speed_margin_min_deg_s']:10.2f} deg/s")
    opt = summary.get("optimization")
    if opt:
        via = ", ".join(f"{v:.3f}" for v in opt["via"].values())
        lines += [
            f"optimised     {opt['status']}: {opt['energy_optimized_j']:.1f} J "
            f"(saving {opt['saving_j']:.1f} J, {opt['saving_pct']:.1f} %)",
            f"optimised via {via}",
            f"max TCP deviation {opt['max_tcp_deviation_mm']:.1f} mm, "
            f"{opt['optimizer']['iterations']} iterations, {opt['optimizer']['wall_s']:.3f} s",
        ]
        if opt.get("time_change_s") is not None:
            lines.append(f"time          {opt['duration_before_s']:.3f} s -> {opt['duration_after_s']:.3f} s "
                         f"({opt['time_change_s']:+.3f} s, {opt['motion']} motion)")
    if summary.get("tradeoff"):
        lines.append("time budget   slack [s]  duration [s]  best energy [J]  saving %")
        for p in summary["tradeoff"]:
            lines.append(f"{'':14}{p['slack_s']:9.3f}  {p['duration_s']:12.3f}  {p['energy_j']:15.1f}  "
                         f"{p['saving_pct']:8.1f}")
    return "\n".join(lines)


@click.command("simulate")
@click.option("--start", "start_text", required=True, help="Start axes {A1 ..,...,A6 ..} [deg].")
@click.option("--end", "end_text", required=True, help="End axes {A1 ..,...,A6 ..} [deg].")
@click.option("--via", "via_text", default=None,
              help="Via axes (default: midpoint): the polynomial's point at half the move time; "
                   "for the controller a PTP ... C_DIS before the end.")
@click.option("--no-via", is_flag=True, help="The move as the original program has it (no via point).")
@click.option("--motion", "motion_name", type=click.Choice(["controller", "polynomial"]), default=None,
              help="Motion model: the controller's executed motion (default) or the thesis' "
                   "polynomial (implied by --model thesis2023 and --duration; --optimize keeps the motion).")
@click.option("--cdis", "cdis_mm", type=click.FloatRange(0, min_open=True), default=500.0, show_default=True,
              callback=finite, help="Controller motion: the via's APO_DIST [mm] with #CDIS (with "
                   "--optimize: the one the optimised via is written and simulated with).")
@click.option("--end-blend", "end_blend_text", default=None, metavar="C_PTP|C_DIS|C_VEL[=VALUE]",
              help="Controller motion: the end is approximated into the next motion (C_PTP % of "
                   "$APO_DIS_PTP, C_DIS mm, C_VEL %; default value 50, 500, 100); its duration then runs "
                   "until the next motion starts when --next names it, else to standstill.")
@click.option("--next", "next_text", default=None, metavar="AXIS",
              help="With --end-blend: the next PTP's target axes {A1 ..,...} (at the move's VEL/ACC).")
@click.option("--duration", type=click.FloatRange(0.05, 600), default=None, callback=finite,
              help="Polynomial move time [s] (default: estimated).")
@click.option("--step", type=click.FloatRange(1e-4, 0.1), default=0.004, show_default=True, callback=finite,
              help="Sample step [s].")
@dynamics_options()
@click.option("--payload", default=None, help="Load {M ..,CM {X ..,...,C ..},J {X ..,Y ..,Z ..}}.")
@click.option("--tool", "tool_text", default=None, help="Tool frame {X ..,...,C ..} for the TCP deviation.")
@click.option("--vel", "vel_percent", type=click.FloatRange(0, 100, min_open=True), default=100.0,
              show_default=True, help="VEL [%] of the move: scales the speed limits.")
@click.option("--acc", "acc_percent", type=click.FloatRange(0, 100, min_open=True), default=100.0,
              show_default=True,
              help="ACC [%] of the move (the controller's motion; the polynomial ignores it).")
@click.option("--optimize", "do_optimize", is_flag=True, help="Also optimise the via point.")
@click.option("--max-deviation", "max_deviation_mm", type=click.FloatRange(0, min_open=True), default=None,
              callback=finite,
              help="With --optimize: largest TCP distance [mm] to the original path.")
@click.option("--adjust", type=click.Choice(["thesis"]), default=None,
              help="With --optimize: set axes 4-6 to the mean of optimum and midpoint (the thesis' "
                   "eq. 5.13), to reproduce its measured point.")
@click.option("--no-limits", is_flag=True,
              help="With --optimize: no speed, acceleration or torque limits (as the thesis optimised).")
@click.option("--time-tolerance", type=click.FloatRange(0, 1), default=0.02, show_default=True,
              callback=finite,
              help="With --optimize: share of its duration the move with the via may take longer.")
@click.option("--slack", "slack_s", type=click.FloatRange(0, 600), default=0.0, show_default=True,
              callback=finite, help="With --optimize: seconds more the move with the via may take.")
@click.option("--tradeoff", "tradeoff_text", default=None, metavar="S,S,...",
              help="With --optimize: the best energy at each time budget (seconds beyond the original), "
                   "e.g. 0,0.05,0.1,0.2.")
@variant_options
@format_option
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write a PNG: axis angles, speeds against limits, power.")
def command(start_text, end_text, via_text, no_via, motion_name, cdis_mm, end_blend_text, next_text, duration,
            step, robot, inertia,
            model, energy_model, no_compensation, no_friction, payload, tool_text, vel_percent, acc_percent,
            do_optimize,
            max_deviation_mm, adjust, no_limits, time_tolerance, slack_s, tradeoff_text, robust,
            variant_names, fmt, plot_path) -> None:
    """Simulate one PTP move (through a via point) and print its energy and duration.

    Axis values are KRL aggregates in controller degrees, e.g.
    "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}".
    """
    from ..motion.base import Approximation
    from ..motion.simulate import simulate, simulate_motion
    from ..optimize.executed import MoveSpec
    from ..robot.dynamics import build_dynamics

    start = np.array(axes_from_option(start_text, "--start"))
    end = np.array(axes_from_option(end_text, "--end"))
    via = None if via_text is None else np.array(axes_from_option(via_text, "--via"))
    if no_via and via is not None:
        raise click.UsageError("--via and --no-via exclude each other")
    motion_name = implied_motion(motion_name, model, duration)
    dynamics_model = model  # --optimize reuses the name `model` for the motion model
    end_approx, next_motion = _end_blend(end_blend_text, next_text, motion_name, vel_percent, acc_percent)
    if tradeoff_text is not None and not do_optimize:
        raise click.UsageError("--tradeoff needs --optimize")
    load, tool = _load_option(payload), _tool_option(tool_text)
    if duration is not None and not duration > 0:
        raise click.BadParameter("must be positive", param_hint="--duration")
    if not step > 0:
        raise click.BadParameter("must be positive", param_hint="--step")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DefaultLoadWarning)
            dyn = build_dynamics(robot, inertia=inertia, payload=load, compensation=not no_compensation,
                                 model=model, friction=not no_friction)
        for warning in caught:
            click.echo(f"Warning: {warning.message}", err=True)
        if next_motion is not None and next_motion.segment is not None:
            dyn.desc.check_axes(next_motion.segment.target_deg, "--next")
        for what, axes in (("--start", start), ("--end", end), ("--via", via)):
            if axes is not None:
                dyn.desc.check_axes(axes, what)
        motion = None
        via_source = "given" if via is not None else "none" if no_via else "midpoint"
        if motion_name == "controller":
            from ..motion.controller import ControllerMotion

            motion = ControllerMotion.from_description(dyn.desc)
            if via is None and not no_via and not do_optimize:  # --optimize compares with the original
                via = (start + end) / 2.0  # the default via point, written as PTP ... C_DIS
            elif via is None:
                via_source = "none"
        sim = simulate(dyn, start, end, via, duration, step, energy_model, vel_percent, tool,
                       motion=motion, via_approx=Approximation("cdis", cdis_mm), acc_percent=acc_percent,
                       end_approx=end_approx, next_motion=next_motion)
        summary = sim.summary()
        summary["via_source"] = via_source  # given | midpoint (the default without --via) | none
        share = dyn.desc.raw.get("motion", {}).get("thesis_timing_power_share")
        if share is not None and motion is not None:  # the controller motion's calibration measure
            summary["duration_power_timed_s"] = _power_timed(dyn, sim)
            summary["power_timing_share"] = float(share)
        chosen = variant_choice(robot, robust, variant_names)
        if motion is not None and not chosen["nominal"]:
            def variant_dyn(desc, dyn_model=model):  # bound now: --optimize reuses the name `model`
                return build_dynamics(desc, inertia=inertia, payload=load, compensation=not no_compensation,
                                      model=dyn_model, friction=not no_friction)

            def run_variant(vdyn, vmotion):
                return simulate(vdyn, start, end, via, None, step, energy_model, vel_percent, tool,
                                motion=vmotion, via_approx=Approximation("cdis", cdis_mm),
                                acc_percent=acc_percent, end_approx=end_approx, next_motion=next_motion)

            summary.update(_variant_figures(dyn, variant_dyn, run_variant, chosen["variants"]))
        optimized = None
        if do_optimize:
            from ..motion.base import PolynomialMotion
            from ..optimize.move import optimize_move

            model = motion if motion is not None else PolynomialMotion(sim.duration_s)
            spec = MoveSpec(vel_percent, acc_percent, end_approx, via_approx=Approximation("cdis", cdis_mm),
                            next_motion=next_motion)  # the via blends as --cdis says, as --via runs it
            cases = None  # robust as `krlopt optimize` is: the via must hold on the same variants
            if motion is not None and not chosen["nominal"]:
                from ..optimize.cases import variant_cases

                cases = variant_cases(dyn, motion, chosen["variants"], inertia=inertia, payload=load,
                                      compensation=not no_compensation, model=dynamics_model,
                                      friction=not no_friction)
            from ..robot.overlay import duration_residual_s

            res = optimize_move(dyn, model, start, end, spec, step=step,
                                energy_model=energy_model, time_tolerance=time_tolerance,
                                slack_s=slack_s, limits=not no_limits,
                                time_margin_s=0.0 if motion is None else duration_residual_s(dyn.desc),
                                max_deviation_mm=max_deviation_mm, tool=tool, adjust=adjust, cases=cases)
            written = spec.rewritten(res.via_deg, end, res.via_vel_percent, res.via_acc_percent)
            optimized = simulate_motion(dyn, model, start, written, step, energy_model, tool)
            summary["optimization"] = opt = res.to_dict()
            if res.energy_model != energy_model:  # the polynomial minimised the dc-bus part: report the grid
                opt.update(energy_model="grid", objective_model=res.energy_model,
                           energy_initial_j=sim.energy_j, energy_optimized_j=optimized.energy_j,
                           saving_j=sim.energy_j - optimized.energy_j,
                           saving_pct=100.0 * (sim.energy_j - optimized.energy_j) / sim.energy_j)
            if tradeoff_text is not None:
                from ..optimize.tradeoff import parse_slacks, tradeoff

                try:
                    slacks = parse_slacks(tradeoff_text)
                except ValueError as exc:
                    raise click.BadParameter(str(exc), param_hint="--tradeoff") from None
                points = tradeoff(dyn, model, start, end, slacks, spec, step, energy_model,
                                  time_tolerance, tool, max_deviation_mm)
                summary["tradeoff"] = [p.to_dict() for p in points]
        if plot_path is not None:
            from ..report.simulation_plot import plot_simulation

            plot_simulation(plot_path, sim, optimized)
    except ValueError as exc:  # bad grids, zero-length moves
        raise click.UsageError(str(exc)) from None
    except OSError as exc:
        raise click.UsageError(f"cannot write {plot_path}: {exc}") from None
    except KrlError as exc:
        raise click.UsageError(str(exc)) from None
    click.echo(json_dumps(summary) if fmt == "json" else _table(summary))
