"""A sampled motion with its dynamics: torques, power, energies (one ``dyn.torques`` call).

Whatever model produced the motion (polynomial or controller), this is how the optimiser, the
safety check, ``simulate`` and ``review`` get its torques and energies. Energies only through
:mod:`krlopt.motion.energy`.
"""

from __future__ import annotations

import numpy as np

from ..motion.base import SampledMotion
from ..motion.energy import all_energies, energy, move_energies
from ..robot.friction import Friction
from .limits import MotionEvaluation

DEG = np.pi / 180.0


def evaluate(dyn, motion: SampledMotion, tool=None) -> MotionEvaluation:
    """Gear torques [Nm] and axis power [W] along ``motion`` (degrees in, SI out)."""
    qd = motion.qd * DEG
    tau = np.asarray(dyn.torques(motion.q * DEG, qd, motion.qdd * DEG), dtype=float)
    return MotionEvaluation(motion=motion, tau=tau, power=tau * qd, tool=tool, dyn=dyn)


def motion_energy(ev: MotionEvaluation, model: str) -> float:
    """Energy [J] of an evaluated motion under ``model``; ``grid`` through the drive and power
    model of the dynamics' robot (losses, brake resistor, holding power over the duration)."""
    if model != "grid":
        return energy(ev.power, ev.motion.energy_dt_s, model)
    m, dyn = ev.motion, ev.dyn
    fric = getattr(dyn, "friction", None)
    qd = m.qd * DEG
    return move_energies(dyn.desc, ev.tau, qd, m.qdd * DEG, m.energy_dt_s, m.duration_s,
                         None if fric is None else fric.power(qd))["grid"]


def motion_energies(ev: MotionEvaluation) -> dict[str, float]:
    return all_energies(ev.power, ev.motion.energy_dt_s)


def run_and_evaluate(dyn, model, start_deg, segments, tool=None, step: float = 0.004) -> MotionEvaluation:
    """``model.run`` then :func:`evaluate`."""
    return evaluate(dyn, model.run(dyn, start_deg, segments, tool=tool, step=step), tool)


def run_and_evaluate_shared(dyn, model, start_deg, segments, memo: dict, tool=None,
                            step: float = 0.004) -> MotionEvaluation:
    """:func:`run_and_evaluate` for one of several controller variants run on the same segments:
    the same figures, bit for bit, with the work they share done once (``memo``, one dict per
    move). A model with ``run_shared`` (the controller's) shares the motion between variants
    that plan it alike; the rigid arm's torques of one motion are shared between variants that
    differ only in their friction (a term added after the RNEA, :meth:`Dynamics.torques`)."""
    shared = getattr(model, "run_shared", None)
    if shared is None:
        return run_and_evaluate(dyn, model, start_deg, segments, tool, step)
    motion = shared(dyn, start_deg, segments, memo.setdefault("runs", {}), tool=tool, step=step)
    fast = getattr(dyn, "fast", None)
    if fast is None:
        return evaluate(dyn, motion, tool)
    rigid = memo.setdefault("rigid", {})
    arm, axes = _rigid_arm(dyn, memo)
    key = (id(motion), id(fast)) + axes
    qd, signs = _speeds(motion, memo)
    hit = _kept(rigid, key, motion, lambda: (np.asarray(arm.torques(motion.q * DEG, qd, motion.qdd * DEG),
                                                        dtype=float),))
    fric = dyn.friction
    if fric is None:
        tau = hit[1]
    elif isinstance(fric, Friction):
        sign = signs.get(fric.sign_speed_rad_s)
        if sign is None:
            sign = signs[fric.sign_speed_rad_s] = fric.sign_of(qd)
        tau = fric.torque(qd, sign)  # a fresh array: the rigid torques added in place (a + b == b + a)
        tau += hit[1]
    else:
        tau = hit[1] + fric.torque(qd)
    return MotionEvaluation(motion=motion, tau=tau, power=tau * qd, tool=tool, dyn=dyn)


def _speeds(motion, memo: dict):
    """The motion's axis speeds [rad/s] and its smoothed signs by friction sign speed (what
    frictions on one motion share, :meth:`Friction.sign_of`), once per motion and move
    (``memo["speeds"]``, its last 32 motions kept alive: their ids stay unique)."""
    hit = _kept(memo.setdefault("speeds", {}), id(motion), motion, lambda: (motion.qd * DEG, {}))
    return hit[1], hit[2]


def _rigid_arm(dyn, memo: dict):
    """``dyn`` without its friction and the bytes of its axis mapping (sign, offset: what the
    rigid torques of a motion depend on besides the arm), once per dynamics object and move
    (``memo["arms"]``, the dynamics kept alive: its id stays unique)."""
    desc = dyn.desc
    hit = _kept(memo.setdefault("arms", {}), id(dyn), dyn,
                lambda: (dyn if dyn.friction is None else dyn.with_friction(None),
                         (desc.sign.tobytes(), np.asarray(desc.offset_deg, float).tobytes())))
    return hit[1], hit[2]


def _kept(store: dict, key, owner, make, limit: int = 32) -> tuple:
    """``store[key]``: (``owner``, *``make()``), made once while ``owner`` is the object it was
    made for. ``owner`` is kept alive in the entry, so an id in ``key`` stays unique; the oldest
    entry goes when ``limit`` are held."""
    hit = store.get(key)
    if hit is None or hit[0] is not owner:
        if len(store) >= limit:
            store.pop(next(iter(store)))
        hit = store[key] = (owner, *make())
    return hit
