"""A program's move as written, and the model's forecast of it (what optimize forecast).

Used by ``measure --program`` and by ``check``: the move at a line of a program, its start from
the start analysis of the whole backup (as optimize does), and the controller's motion run on
the program's PTP motions with its VEL, ACC and blends (and krlopt's via with its own PDAT).
"""

from __future__ import annotations

from pathlib import Path


def _analysed(path, root, hints):
    """The program at ``path``, its start analysis with the tree of the backup ``root`` (as
    optimize does: calls into other files, GLOBAL points, $config.dat), and its controller
    configuration."""
    from ..krl.config import load_config
    from ..krl.discover import find_config
    from ..krl.hints import hints_of_written_tree
    from ..krl.parse import parse_program
    from ..krl.tree import trees_by_src

    src = Path(path)
    program = parse_program(src)
    facts = hints_of_written_tree(hints, root)
    tree = trees_by_src([root], programs=[program], hints=facts).get(src.resolve())  # sets program.tree
    config_path = find_config(src, [root]) or (tree.config_for(src) if tree is not None else None)
    return program, load_config(config_path) if config_path is not None else None


def program_move(path, line: int, robot, root, hints=None):
    """The move at ``line`` of ``path`` as written (:class:`~krlopt.jointspace.WrittenMove`), its
    start analysed with the tree of the backup ``root`` as optimize does; ``hints``: the
    project file (--hints) [default: krlopt.toml of ``root``]."""
    from ..jointspace import move_at_line
    from ..robot.description import load_robot

    program, config = _analysed(path, root, hints)
    return move_at_line(load_robot(robot), program, line, config)


def program_move_next(path, line: int, robot, root, hints=None):
    """(:func:`program_move`, the motion its end blends into or None), the latter as optimize
    finds it (:func:`~krlopt.jointspace.blend_target`: None for an exact stop or where the next
    motion is not known), so that :func:`forecast` times a blended end as optimize does."""
    from ..jointspace import blend_target, move_at_line
    from ..robot.description import load_robot

    program, config = _analysed(path, root, hints)
    desc = load_robot(robot)
    written = move_at_line(desc, program, line, config)
    motion = next(m for m in program.motions if m.line == line)
    return written, blend_target(desc, program, motion, config, near=written.end)[0]


def program_segments(written, next_motion=None):
    """The PTP motions of a program's move as written: the move (VEL, ACC), or krlopt's via
    with its own PDAT and blend, then the move; its end blending into ``next_motion``
    (:func:`program_move_next`) where that is known."""
    from ..motion.base import VIA_APPROX
    from ..optimize.executed import MoveSpec

    spec = MoveSpec(written.vel_percent, written.acc_percent, written.approx,
                    written.via_approx or VIA_APPROX, next_motion)
    if written.via is None:
        return spec.original(written.end)
    return spec.rewritten(written.via, written.end, written.via_vel_percent, written.via_acc_percent)


def forecast(written, robot=None, step: float | None = None, next_motion=None):
    """The controller's motion of the written move: a :class:`~krlopt.motion.simulate.Simulation`
    (``energies``; the move's duration :func:`krlopt.motion.timing.move_duration`: to standstill,
    or until ``next_motion`` starts where the end blends into it), with the program's load,
    friction and weight compensation."""
    from ..motion.controller import ControllerMotion
    from ..motion.simulate import DEFAULT_STEP_S, simulate_motion
    from ..robot.dynamics import build_dynamics

    dyn = build_dynamics(robot, payload=written.context.load)
    motion = ControllerMotion.from_description(dyn.desc)
    return simulate_motion(dyn, motion, written.start, program_segments(written, next_motion),
                           step or DEFAULT_STEP_S)
