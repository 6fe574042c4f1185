"""Optimise a via point on an executed motion (the controller's): derivative-free, warm-started.

The program as written is two PTP motions, the via as ``PTP ... C_DIS`` with its PDAT, then the
original move. Its duration and energy come from a :class:`~krlopt.motion.base.MotionModel`;
the blend switch (when blending starts, which axis leads) makes both non-smooth in the via, so
no analytic gradients are used:

1. the polynomial optimum (SLSQP with exact gradients, :func:`krlopt.optimize.solve.optimize_via`)
   at the original's executed duration gives search directions from the midpoint: all axes,
   and the same with the wrist axes A4-A6 kept at their midpoint (domain.md section 8: wrist
   axes buy a few joules at a large time cost);
2. a line search along each direction (a few points, then golden-section refinement of the
   best feasible step); with slack, the optimum at the original's time and the midpoint, each
   with the via slowed to a few VEL levels, are tried first (the problem is multi-modal there);
3. SLSQP on forward differences with a wide step (which smooths the kinks) from the best point,
   then a compass (pattern) search, within a fixed number of executed motions (scipy's COBYLA
   did worse at the same count and adds about 60 ms of its own overhead per move).

Every candidate is checked by the limits (each a :class:`~krlopt.optimize.limits.Limit`, the
time budget one of them) at every sample; only points evaluated feasible can win, so the
result never breaks a limit and is never worse than the original program. With
slack, the via's own VEL/ACC (its PDAT) may go below 100 % as two more variables: time then
turns into energy.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import minimize

from ..motion.base import EXACT_STOP, VIA_APPROX, Approximation, NextMotion, PlanningError, PtpSegment
from ..motion.timing import blended_unknown, move_duration, next_start_s
from ..motion.trajectory import midpoint
from .evaluate import motion_energies, motion_energy, run_and_evaluate, run_and_evaluate_shared
from .limits import (
    ROUNDING,
    DeviationLimit,
    MotionEvaluation,
    TimeBudget,
    first_breach,
    standard_limits,
    worst_margins,
)
from .result import OptimizationResult, Status

LINE_STEPS = (1.0, 0.6, 0.3)  # first steps along each direction (share of the polynomial optimum)
GOLDEN_STEPS = 2
MAX_EVALUATIONS = 80  # executed motions per optimised move (line searches, SQP, pattern search)
SLOW_VIA_EVALUATIONS = 120  # ... when the via's VEL/ACC are variables too
FD_STEP = 0.01
SQP_ITERATIONS = 8
# over several variants (each candidate runs them all) the polish ends when it stalls (_Stall):
SQP_STALL_J = 0.5  # ... iterations that gain less than this on the best feasible point [J] ...
SQP_STALL_STRIKES = 2  # ... this many in a row (one slow iteration is often followed by progress)
PATTERN_STEP = 0.04  # first compass-search step, share of each variable's interval
PATTERN_MIN_STEP = 0.004
SEARCH_STEP_FACTOR = 2  # the search runs the motions on a grid this much coarser than the step ...
FINE_TRIES = 12  # ... and the best of its points are confirmed on the step's grid, at most this many
WARM_STEP_FACTOR = 2  # the polynomial hint is solved on a grid this much coarser (it only gives a direction)
SEED_VEL_SHARES = (1.0, 0.8, 0.65, 0.5)  # with slack: the via's VEL levels the search starts from
MIN_VIA_PERCENT = 30.0  # the lowest VEL/ACC [%] a via's PDAT gets with slack
DEFAULT_TOLERANCE = 0.02
# the search decides on values rounded to these quanta: energies and margins differ in their
# last bits between BLAS kernels and SIMD paths (matmul in the kinematics and dynamics), and a
# decision between near-equal candidates must not depend on them (#25 item 5)
ENERGY_QUANTUM_J = 1e-3
MARGIN_QUANTUM = 1e-8
ROBUST_SEEDS = 24  # Halton points a search over several controller variants starts from, besides the nominal
LADDER_STEP_S = 0.05  # with slack s, the search at the budget rung below s seeds it (never less saving)


@dataclass(frozen=True)
class MoveSpec:
    """The original move as the program writes it: target VEL/ACC [%] and approximation."""

    vel_percent: float = 100.0
    acc_percent: float = 100.0
    approx: Approximation = EXACT_STOP
    via_approx: Approximation = VIA_APPROX  # how the written via blends (jointspace.via_approximation)
    # the motion a blended end runs into (krl.next_motion); None: not known (krlopt.motion.timing)
    next_motion: NextMotion | None = None

    def original(self, end) -> list[PtpSegment]:
        return [PtpSegment(np.asarray(end, float), self.vel_percent, self.acc_percent, self.approx,
                           self.next_motion)]

    def rewritten(self, via, end, via_vel: float | None = None,
                  via_acc: float | None = None) -> list[PtpSegment]:
        """[via as PTP C_DIS with its PDAT (VEL/ACC of the move unless given), the original move]."""
        via_vel = self.vel_percent if via_vel is None else via_vel
        via_acc = self.acc_percent if via_acc is None else via_acc
        return [PtpSegment(np.asarray(via, float), via_vel, via_acc, self.via_approx), *self.original(end)]


@dataclass(frozen=True)
class SearchSettings:
    """How one move is searched: the time budget, the limits, the evaluation budget (cli.md names).

    ``slow_via`` (default: when there is slack) lets the via's PDAT lower VEL/ACC;
    ``max_evaluations`` defaults to :data:`MAX_EVALUATIONS` (more with a slow via: two more
    variables); ``deviation`` reports the written via's TCP deviation.
    """

    step: float = 0.004
    energy_model: str = "dc-bus"
    time_tolerance: float = DEFAULT_TOLERANCE
    slack_s: float = 0.0
    time_margin_s: float = 0.0  # taken off the allowance: what the model is known to miss by
    slow_via: bool | None = None
    max_deviation_mm: float | None = None
    tool: object = None
    extra_limits: tuple = ()
    speed_limits: bool = True
    accel_limits: bool = True
    torque_limits: bool = True
    max_evaluations: int | None = None
    warm_start: bool = True
    deviation: bool = True

    @property
    def slows_via(self) -> bool:
        return self.slack_s > 0 if self.slow_via is None else bool(self.slow_via)

    @property
    def evaluation_budget(self) -> int:
        if self.max_evaluations is not None:
            return self.max_evaluations
        return SLOW_VIA_EVALUATIONS if self.slows_via else MAX_EVALUATIONS

    @property
    def search_step(self) -> float:
        return SEARCH_STEP_FACTOR * self.step


@dataclass(frozen=True)
class ModelCase:
    """One motion model the via must hold on (a controller variant): its dynamics and motion."""

    name: str
    dyn: object
    motion: object


@dataclass
class _Shared:
    """What the solve at the original's time (seeding one with slack) shares with it: per model
    case the original program's evaluations on the fine and on the search grid, and the
    polynomial optimum (the search directions' hint) per duration. Each is computed once per move."""

    fine: dict = field(default_factory=dict)
    coarse: dict = field(default_factory=dict)
    hints: dict = field(default_factory=dict)
    work: dict = field(default_factory=dict)  # what a candidate's variants share (run_and_evaluate_shared)
    # the nominal case's (energy, worst margins) per candidate on the search grid, per time budget:
    # the nominal search for seeds and the robust search run many of the same candidates
    nominal: dict = field(default_factory=dict)


@dataclass
class _Case:
    """A model case with what the search needs of it: the original's evaluations and energy,
    its limits (the time budget last) and its deviation limit."""

    case: ModelCase
    fine: MotionEvaluation
    coarse: MotionEvaluation
    e0: float  # the original's energy on the search grid [J]
    robot: list  # the robot's own limits and the extra ones (what the original must keep)
    limits: list  # ... with the deviation limit and the time budget
    dev_limit: object
    budget: TimeBudget


class _Stall:
    """When the SQP polish over several variants stops paying (each of its iterations runs every
    variant at n + 1 points), asked at each iterate: :data:`SQP_STALL_STRIKES` iterations in a row
    that each improve the best feasible objective by less than :data:`SQP_STALL_J`. Before a
    feasible point it never stops the polish: on the generated plant SLSQP's worst breach
    stagnates or grows for up to five iterations and then reaches a feasible via (e.g. -0.104,
    -0.096, -0.092, -0.091, -0.111, -0.087, -0.021, then feasible)."""

    def __init__(self):
        self.best = None
        self.strikes = 0

    def stalled(self, feasible: bool, best_e: float) -> bool:
        if not feasible:
            return False
        slow = self.best is not None and best_e > self.best - SQP_STALL_J
        self.best = best_e
        self.strikes = self.strikes + 1 if slow else 0
        return self.strikes >= SQP_STALL_STRIKES


class _BudgetSpent(Exception):  # noqa: N818 - a control-flow signal, never shown
    """Raised inside the SQP polish when the evaluation budget is spent (ends it)."""


def time_budget(duration_before_s: float, time_tolerance: float = DEFAULT_TOLERANCE,
                slack_s: float = 0.0, margin_s: float = 0.0) -> float:
    """The longest the rewritten move may take [s]: the original's duration plus its tolerance
    share, or plus the slack when that is more (cli.md: the tolerance applies without slack),
    less ``margin_s``, what the model is known to miss a duration by (never below the original's:
    :func:`krlopt.robot.overlay.duration_residual_s`)."""
    return duration_before_s + max(0.0, max(duration_before_s * time_tolerance, slack_s) - margin_s)


def move_budget(original, time_tolerance: float = DEFAULT_TOLERANCE, slack_s: float = 0.0,
                margin_s: float = 0.0) -> TimeBudget:
    """The time budget of a move whose original program ran as ``original`` (a SampledMotion):
    :func:`time_budget` of its :func:`~krlopt.motion.timing.move_duration` (to standstill, or until
    the next motion starts); an end blending into a motion krlopt does not know keeps the same
    allowance timed to the blend's start too (krlopt.motion.timing)."""
    before = move_duration(original)
    top = time_budget(before, time_tolerance, slack_s, margin_s)
    nxt = next_start_s(original) if blended_unknown(original) else None
    return TimeBudget(top, max_next_start_s=None if nxt is None else nxt + (top - before))


def via_box(desc, start, end):
    """The thesis bounds (midpoint +- |start - end| / 2) within the axis ranges."""
    mid = midpoint(start, end)
    half = 0.5 * np.abs(np.asarray(end, float) - np.asarray(start, float))
    return mid, np.maximum(mid - half, desc.axis_min_deg), np.minimum(mid + half, desc.axis_max_deg)


def optimize_executed(dyn, motion, start_deg, end_deg, spec: MoveSpec = MoveSpec(), *, seeds=(),
                      written=None, original=None, cases=None, _shared: _Shared | None = None,
                      **settings) -> OptimizationResult:
    """The energy-optimal via of start -> end [controller deg] as ``motion`` executes it.

    ``settings`` are :class:`SearchSettings` fields; the budget is :func:`time_budget`. ``seeds``
    are (via, VEL %, ACC %) tried first (e.g. the optimum at a smaller budget). ``written(mid,
    via, vel, acc)`` gives a candidate as the program will hold it (rounded): candidates are
    confirmed on the fine grid in that form (:func:`krlopt.safety.as_written`). ``original``: the
    original program already evaluated on the fine grid (``run_and_evaluate(dyn, motion, start,
    spec.original(end), tool, step)``, e.g. for the cell's check), used instead of running it
    again; the result carries it as ``original``. ``cases`` (default: ``dyn`` and ``motion``
    alone) are the :class:`ModelCase` the via must hold on, the first the nominal one.
    """
    cases = [ModelCase(getattr(motion, "name", "controller"), dyn, motion)] if cases is None else list(cases)
    search = ViaSearch(cases, start_deg, end_deg, spec, SearchSettings(**settings), seeds=seeds,
                       written=written, shared=_shared)
    if original is not None and 0 not in search.shared.fine:
        _check_original(original, search.start, search.end, search.settings.step,
                        _end_tolerance_deg(cases[0]))
        search.shared.fine[0] = original
    return search.solve()


class ViaSearch:
    """The derivative-free search for one move over a list of model cases (module docstring).

    A candidate x in [0, 1]^n (the free axes in the via box, then with a slow via the PDAT's
    VEL/ACC shares) is run on every case; it is feasible when it keeps every case's limits,
    and its objective is the nominal's energy with one case, else the nominal original's
    energy minus the smallest saving over the cases (max-min). ``count`` is the evaluation
    budget's counter (one per candidate or original run, reused originals included: the
    search does not depend on who ran them).
    """

    def __init__(self, cases, start_deg, end_deg, spec: MoveSpec, settings: SearchSettings, seeds=(),
                 written=None, shared: _Shared | None = None):
        self.cases, self.spec, self.settings = list(cases), spec, settings
        self.start, self.end = np.asarray(start_deg, float), np.asarray(end_deg, float)
        self.seeds, self.written = list(seeds), written
        self.shared = _Shared() if shared is None else shared
        self.slow_via = settings.slows_via
        self.max_evaluations = settings.evaluation_budget
        if len(self.cases) > 1 and settings.max_evaluations is None:  # its seeds come on top
            self.max_evaluations += ROBUST_SEEDS + 2
        self.count = self.motions = self.seeded = 0  # candidates (the budget), motions run, by the seeding
        self.partial: dict[bytes, tuple] = {}  # screened candidates: (segments, energies, margins)
        self.bounded: dict[bytes, float] = {}  # ... those ended by an objective bound: the bound
        self.slopes = None  # the SQP polish's last (x, margins, margins' Jacobian): _case_order
        self.candidate_x = None  # the candidate being run
        self.energies: dict[bytes, list] = {}  # per case, of the candidates that ran every case
        self.full = False  # True while the SQP polish runs: every candidate runs every case
        self.memo: dict[bytes, tuple[float, np.ndarray]] = {}
        self.best_x, self.best_e = None, np.inf
        self.floor = None  # (via, vel, acc, evaluations) confirmed at a smaller budget
        self.chosen = None  # ... and this search's, once solved
        self.found: list[tuple[float, bytes]] = []  # feasible points better than the original (search grid)
        desc = self.cases[0].dyn.desc
        self.mid, self.lower, self.upper = via_box(desc, self.start, self.end)
        self.free = self.upper - self.lower > 1e-9
        self.n_axes = int(self.free.sum())

    # ------------------------------------------------------------ running motions

    def run(self, case: ModelCase, segments, at):
        self.motions += 1
        if len(self.cases) == 1:
            return run_and_evaluate(case.dyn, case.motion, self.start, segments, self.settings.tool, at)
        return run_and_evaluate_shared(case.dyn, case.motion, self.start, segments, self.shared.work,
                                       self.settings.tool, at)

    def _original(self, k, which, at):
        store = getattr(self.shared, which)
        if k not in store:
            store[k] = self.run(self.cases[k], self.spec.original(self.end), at)
        if k == 0:
            self.count += 1
        return store[k]

    @property
    def nominal_runs(self) -> dict:
        """:attr:`_Shared.nominal` of this search's time budget and variables."""
        b = self.prepared[0].budget
        return self.shared.nominal.setdefault((b.max_duration_s, b.max_next_start_s, self.slow_via), {})

    def _prepare(self, k) -> _Case:
        s, case = self.settings, self.cases[k]
        fine = self._original(k, "fine", s.step)  # what is reported; the search runs on a coarser grid
        coarse = self._original(k, "coarse", s.search_step)
        desc = case.dyn.desc
        robot = standard_limits(desc, s.speed_limits, s.accel_limits, s.torque_limits) + list(s.extra_limits)
        dev = DeviationLimit(desc, fine.motion.q, s.max_deviation_mm, s.tool) if s.max_deviation_mm else None
        budget = move_budget(fine.motion, s.time_tolerance, s.slack_s, s.time_margin_s)
        return _Case(case, fine, coarse, motion_energy(coarse, s.energy_model),
                     robot, robot + ([dev] if dev else []) + [budget], dev, budget)

    # ------------------------------------------------------------ the variables

    def decode(self, x):
        x = np.clip(np.asarray(x, float), 0.0, 1.0)
        via = self.mid.copy()
        free, lower, upper = self.free, self.lower, self.upper
        via[free] = lower[free] + x[:self.n_axes] * (upper - lower)[free]
        if not self.slow_via:
            return via, self.spec.vel_percent, self.spec.acc_percent
        low = MIN_VIA_PERCENT / 100.0
        share = low + (1.0 - low) * x[self.n_axes:]
        return via, self.spec.vel_percent * share[0], self.spec.acc_percent * share[1]

    def encode(self, via, vel_share=1.0, acc_share=1.0):
        width = np.where(self.free, self.upper - self.lower, 1.0)
        x = ((np.asarray(via, float) - self.lower) / width)[self.free]
        if self.slow_via:
            low = MIN_VIA_PERCENT / 100.0
            x = np.concatenate([x, (np.array([vel_share, acc_share]) - low) / (1 - low)])
        return np.clip(x, 0.0, 1.0)

    # ------------------------------------------------------------ candidates

    def _objective(self, energies, fine: bool = False, partial: bool = False) -> float:
        """The nominal's energy with one case, else its original's minus the smallest saving
        (``partial``: over the cases run, None for the others; inf when none ran)."""
        if len(energies) == 1:
            return np.inf if energies[0] is None else energies[0]
        model = self.settings.energy_model
        e0 = [motion_energy(c.fine, model) if fine else c.e0 for c in self.prepared]
        pairs = [(e, o) for e, o in zip(energies, e0, strict=True) if e is not None or not partial]
        if not pairs:
            return np.inf
        return e0[0] + max(e - o for e, o in pairs)

    def point(self, x, bound: float | None = None):
        """(objective, worst margins) at x, cached; the best feasible point is kept.

        With several cases the derivative-free phases screen: a candidate ends at the first case
        that breaks a limit (that case runs first from then on), and, given ``bound``, at the
        first case whose saving already puts the objective at or above ``bound`` (the smallest
        saving over the cases only falls as more cases run). Such a candidate reads as
        infeasible. Their decisions only use feasible points, which ran every case, and those
        beating ``bound``, so screening changes no decision; the SQP polish (``self.full``), or a
        caller without a bound or with a higher one, completes the candidates it sees, reusing
        the cases already run.
        """
        x = np.clip(np.asarray(x, float), 0.0, 1.0)
        key = x.tobytes()
        screened = self.bounded.get(key)
        more = screened is not None and (bound is None or bound > screened)
        if key in self.memo and not ((self.full or more) and key in self.partial):
            return self.memo[key]
        self.bounded.pop(key, None)
        self.candidate_x = x
        if key in self.memo:
            segments, energies, margins = self.partial.pop(key)
            energies, margins = self._run_cases(segments, energies, margins, bound=bound)
        else:
            via, vel, acc = self.decode(x)
            segments = self.spec.rewritten(via, self.end, vel, acc)
            self.count += 1
            energies, margins = self._run_cases(segments, bound=bound)
        if any(mg is None for mg in margins) and any(mg is not None for mg in margins):
            self.partial[key] = (segments, energies, margins)
            if all(mg.min() >= 0.0 for mg in margins if mg is not None):  # ended by the bound
                self.bounded[key] = bound
        e = self._objective(energies, partial=True)
        m = np.concatenate([np.full(len(c.limits), -1.0) if mg is None else mg
                            for mg, c in zip(margins, self.prepared, strict=True)])
        if not np.all(np.isfinite(m)) or not np.isfinite(e):
            e, m = np.inf, np.full(len(m), -1.0)
        else:
            e, m = _quantised(e, ENERGY_QUANTUM_J), _quantised(m, MARGIN_QUANTUM)
        self.memo[key] = (e, m)
        if all(en is not None for en in energies):
            self.energies[key] = energies
        if m.min() >= 0.0 and e < self.prepared[0].e0:
            self.found.append((e, key))
        if m.min() >= 0.0 and e < self.best_e:
            self.best_x, self.best_e = x.copy(), e
        return self.memo[key]

    def _run_cases(self, segments, energies=None, margins=None, bound=None):
        """Energy and worst margins per case, None where not run (all None when a case cannot
        plan the motion: no candidate); ``energies``/``margins`` continue a screened candidate;
        ``bound``: :meth:`point`'s."""
        n = len(self.prepared)
        energies = [None] * n if energies is None else list(energies)
        margins = [None] * n if margins is None else list(margins)
        for k in self._case_order():
            if margins[k] is not None:
                continue
            c = self.prepared[k]
            known = self.nominal_runs.get(self.candidate_x.tobytes()) if k == 0 else None
            if known is None:
                try:
                    ev = self.run(c.case, segments, self.settings.search_step)
                except PlanningError:  # a motion the model cannot plan is no candidate
                    known = (None, None)
                else:
                    known = (motion_energy(ev, self.settings.energy_model), worst_margins(ev, c.limits))
                if k == 0:
                    self.nominal_runs[self.candidate_x.tobytes()] = known
            if known[0] is None:
                return [None] * n, [None] * n
            energies[k], margins[k] = known
            if n > 1 and not self.full and margins[k].min() < 0.0:
                self.order.remove(k)
                self.order.insert(0, k)
                break
            if (n > 1 and not self.full and bound is not None and any(mg is None for mg in margins)
                    and _quantised(self._objective(energies, partial=True), ENERGY_QUANTUM_J) >= bound):
                break
        return energies, margins

    def _case_order(self):
        """The order a screened candidate runs the cases in. After the SQP polish: the cases its
        last Jacobian predicts to breach a limit at x (the deepest first), then the one that set
        the objective at the polish's last iterate (a bound then ends a feasible candidate that
        cannot win), then the rest as they last broke; before it, as they last broke. The order
        only decides how soon a screened candidate ends, never a value that decides."""
        x = self.candidate_x
        if self.slopes is None or x is None or self.full:
            return list(self.order)
        x0, m0, gm, losses = self.slopes
        predicted = m0 + gm @ (x - x0)
        lows, at = [], 0
        for c in self.prepared:
            lows.append(float(predicted[at:at + len(c.limits)].min()))
            at += len(c.limits)
        breach = sorted((k for k in range(len(lows)) if lows[k] < 0.0), key=lambda k: lows[k])
        setter = int(np.argmax(losses))
        first = breach + ([] if setter in breach else [setter])
        return first + [k for k in self.order if k not in first]

    def confirmed(self):
        """The best search points re-run on the fine grid: the first that keeps every limit of
        every case there and beats the original in each, as (via, vel, acc, [evaluation per
        case]), or None."""
        spec, failed = self.spec, 0
        for key in self._ranked():  # the next feasible candidate when one is rejected
            if failed >= FINE_TRIES:
                break
            via, vel, acc = self.decode(np.frombuffer(key))
            if self.written is not None:
                via, w_vel, w_acc = self.written(self.mid, via, vel if self.slow_via else None,
                                                 acc if self.slow_via else None)
                vel = spec.vel_percent if w_vel is None else w_vel
                acc = spec.acc_percent if w_acc is None else w_acc
            evs = self._holds_on_fine_grid(spec.rewritten(via, self.end, vel, acc))
            if evs is not None:
                return self._better((via, vel, acc, evs), self.floor)
            failed += 1
        return self.floor  # what the smaller budget found and confirmed (never less saving), or None

    def _ranked(self):
        """The keys of the feasible points better than the original, best first (ties by key),
        as if no candidate had been ended by a bound: one so ended is ranked by its objective
        over the cases it ran (a lower bound of the whole) and completed when that turn comes,
        i.e. only when the fine grid rejects every point before it."""
        e0 = self.prepared[0].e0
        heap = [(e, key) for e, key in self.found] + \
            [(self.memo[key][0], key) for key in self.bounded if self.memo[key][0] < e0]
        heapq.heapify(heap)
        while heap:
            _, key = heapq.heappop(heap)
            if key not in self.bounded:
                yield key
                continue
            e, m = self.point(np.frombuffer(key))  # completes it (no bound)
            if m.min() >= 0.0 and e < e0:
                heapq.heappush(heap, (e, key))

    def _better(self, a, b):
        """Of two confirmed (via, vel, acc, evaluations), the one of smaller objective on the fine
        grid (a on a tie or when b is None)."""
        if b is None:
            return a
        model = self.settings.energy_model

        def objective(chosen):
            return _quantised(self._objective([motion_energy(ev, model) for ev in chosen[3]], fine=True),
                              ENERGY_QUANTUM_J)

        return b if objective(b) < objective(a) else a

    def _holds_on_fine_grid(self, segments):
        evs = []
        self.count += 1
        for c in self.prepared:
            try:
                ev = self.run(c.case, segments, self.settings.step)
            except PlanningError:
                return None
            model = self.settings.energy_model
            saves = motion_energy(ev, model) < motion_energy(c.fine, model)
            if first_breach(ev, c.limits) is not None or not saves:
                return None
            evs.append(ev)
        return evs

    # ------------------------------------------------------------ the search

    def solve(self) -> OptimizationResult:
        t0 = time.perf_counter()
        self.prepared = [self._prepare(k) for k in range(len(self.cases))]
        self.order = list(range(len(self.cases)))  # the order candidates run the cases in
        self.best_e = self.prepared[0].e0
        nominal = self.prepared[0]
        for c in self.prepared:
            broken = first_breach(c.fine, c.robot)
            if broken:
                where = "" if c is nominal else f" in the controller variant {c.case.name}"
                return self._finish(t0, Status.INFEASIBLE_START,
                                    f"the original move already breaks a limit{where}: {broken}")
        if self.settings.energy_model != "regen" and nominal.e0 <= 0.0:
            return self._finish(t0, Status.NO_IMPROVEMENT, "the original move needs no energy")
        if self.n_axes == 0:
            return self._finish(t0, Status.NO_IMPROVEMENT,
                                "start and end coincide: no via point can change the move")
        iterations, starts = self._search()
        if self.found or self.floor is not None:
            return self._finish(t0, Status.OPTIMIZED, "derivative-free search on the executed motion",
                                iterations, starts)
        return self._finish(t0, Status.NO_IMPROVEMENT, "no via point beats the original move within its "
                            "limits and time budget", iterations, starts)

    def _search(self) -> tuple[int, int]:
        s, spec = self.settings, self.spec
        x_mid = self.encode(self.mid)
        seeds = self.seeds
        if s.slack_s > 0 and not seeds and s.warm_start:  # the optimum at the rung below seeds it
            rung = LADDER_STEP_S * np.ceil(s.slack_s / LADDER_STEP_S - 1.0 - 1e-9)
            below = replace(s, slack_s=float(rung) if rung > 0 else 0.0,
                            slow_via=s.slow_via if rung > 0 else False, max_evaluations=None, deviation=False)
            smaller = ViaSearch(self.cases, self.start, self.end, spec, below,
                                written=self.written, shared=self.shared)
            tight = smaller.solve()
            self.seeded, self.floor = tight.evaluations, smaller.chosen
            base = [] if smaller.chosen is None else [smaller.chosen[0]]
            if smaller.chosen is not None and self.slow_via:  # the smaller budget's own PDAT too
                self.point(self.encode(smaller.chosen[0], smaller.chosen[1] / spec.vel_percent,
                                       smaller.chosen[2] / spec.acc_percent))
            # the via slowed to a few VEL levels: which of them pays depends on the move (multi-start)
            seeds = [(via, spec.vel_percent * share, spec.acc_percent)
                     for via in base + [self.mid] for share in SEED_VEL_SHARES]
        elif len(self.cases) > 1 and not seeds and s.warm_start:
            seeds = self._robust_seeds()
        directions = []
        if s.warm_start:  # the polynomial at the original's time, and at the budget when there is slack
            nominal = self.prepared[0]  # the hint runs to standstill: the allowance on top
            d0, before = nominal.fine.motion.duration_s, move_duration(nominal.fine.motion)
            budget = nominal.budget.max_duration_s + (d0 - before)
            for duration in ((d0, budget) if s.slack_s > 0 else (d0,)):
                if duration not in self.shared.hints:
                    self.shared.hints[duration] = _warm_hint(self.cases[0].dyn, self.start, self.end,
                                                             duration, spec, s)
                directions += _warm_directions(self.shared.hints[duration], self.start, self.end, self.encode,
                                               x_mid)
        if not directions:  # no polynomial hint: the axes one by one towards both bounds
            eye = np.eye(len(x_mid))
            directions = [eye[j] * sign * 0.5 for j in range(self.n_axes) for sign in (1, -1)][:6]
        for via, vel, acc in seeds:
            if self.slow_via or (abs(vel - spec.vel_percent) < 1e-9 and abs(acc - spec.acc_percent) < 1e-9):
                self.point(self.encode(via, vel / spec.vel_percent, acc / spec.acc_percent),
                           bound=self.prepared[0].e0)
        starts = 0
        for direction in directions:
            if self.spent():
                break
            starts += 1
            self._line_search(x_mid, direction)
        if self.slow_via:  # with slack, slowing the via's PDAT is a direction of its own, from the best point
            slow = np.zeros_like(x_mid)
            slow[self.n_axes:] = -1.0
            self._line_search(self.best_x if self.best_x is not None else x_mid, slow)
        iterations = self._smoothed_sqp(x_mid)
        iterations += self._pattern_search(x_mid)
        return iterations, starts

    def _robust_seeds(self):
        """Where a search over several variants starts: the nominal optimum, the same with the
        wrist at its midpoint (wrist axes ride the variants' unknown accelerations), and a fixed
        Halton set over the via box (the variants' feasible set can lie away from both)."""
        from scipy.stats import qmc

        spec = self.spec
        nominal = ViaSearch(self.cases[:1], self.start, self.end, spec,
                            replace(self.settings, deviation=False), written=self.written, shared=self.shared)
        res = nominal.solve()
        self.seeded += res.evaluations
        vel, acc = spec.vel_percent, spec.acc_percent
        seeds = []
        if nominal.chosen is not None:
            via = np.asarray(nominal.chosen[0], float)
            arm = via.copy()
            arm[3:6] = self.mid[3:6]
            seeds += [(via, vel, acc), (arm, vel, acc)]
        x = qmc.Halton(d=self.n_axes, scramble=False).random(ROBUST_SEEDS + 1)[1:]
        for xi in x:
            via = self.mid.copy()
            via[self.free] = self.lower[self.free] + xi * (self.upper - self.lower)[self.free]
            seeds.append((via, vel, acc))
        return seeds

    def spent(self) -> bool:
        return self.count >= self.max_evaluations

    def _finish(self, t0, status, message, iterations=0, starts=0):
        chosen = self.confirmed() if status == Status.OPTIMIZED else None
        if chosen is None:
            via, vel, acc = self.mid, self.spec.vel_percent, self.spec.acc_percent
            evs = [c.fine for c in self.prepared]
            if status == Status.OPTIMIZED:
                status = Status.NO_IMPROVEMENT
                message = "no via point beats the original move within its limits on the fine grid"
        else:
            via, vel, acc, evs = self.chosen = chosen
        evaluations = self.motions + self.seeded
        c = self.prepared[0]
        s = self.settings
        res = _result(status, message, s.energy_model, c.case.dyn.desc, c.fine, evs[0], via, self.mid,
                      c.dev_limit, iterations, evaluations, time.perf_counter() - t0, starts, c.case.motion,
                      vel, acc, s.deviation, s.tool)
        res.variants = [{"name": p.case.name, "energy_initial_j": motion_energy(p.fine, s.energy_model),
                         "energy_optimized_j": motion_energy(ev, s.energy_model),
                         "duration_before_s": move_duration(p.fine.motion),
                         "duration_after_s": move_duration(ev.motion)}
                        for p, ev in zip(self.prepared, evs, strict=True)]
        return res

    def _line_search(self, x0, direction):
        """Best feasible step along x0 + s * direction: the LINE_STEPS, then golden sections."""
        results = []
        for step in LINE_STEPS:
            if self.spent():
                return
            e, m = self.point(x0 + step * direction)
            results.append((step, e, m.min() >= 0))
        feasible = [(e, step) for step, e, ok in results if ok]
        if not feasible:
            lo, hi = 0.0, min(LINE_STEPS)
        else:
            _, s_best = min(feasible)
            steps = sorted({0.0, *LINE_STEPS})
            k = steps.index(s_best)
            lo, hi = steps[max(k - 1, 0)], steps[min(k + 1, len(steps) - 1)]
            if hi == s_best:  # the best is the longest step tried: nothing beyond it is searched
                lo = s_best - 0.5 * (s_best - lo)
        g = (np.sqrt(5) - 1) / 2
        for _ in range(GOLDEN_STEPS):
            if self.spent() or hi - lo < 1e-3:
                return
            a, b = hi - g * (hi - lo), lo + g * (hi - lo)
            fa = _penalised(self.point(x0 + a * direction))
            fb = _penalised(self.point(x0 + b * direction))
            lo, hi = (lo, b) if fa <= fb else (a, hi)

    def _smoothed_sqp(self, x_mid) -> int:
        """SLSQP on forward differences with a wide step (FD_STEP of each interval: it smooths the
        kinks of the blend switch), the limits' worst margins as constraints, from the best point.
        Over several cases it ends when it stalls (:class:`_Stall`)."""
        x0 = self.best_x if self.best_x is not None else x_mid
        stall = _Stall() if len(self.cases) > 1 else None
        point = self.point
        n = len(x0)
        scale = 1.0 / max(abs(self.prepared[0].e0), 1.0)

        def differenced(x):
            steps = np.where(x + FD_STEP <= 1.0, FD_STEP, -FD_STEP)
            points = []
            for j in range(n):
                xj = x.copy()
                xj[j] += steps[j]
                points.append(xj)
            return steps, points

        def fd(x):
            x = np.clip(np.asarray(x, float), 0.0, 1.0)
            e, m = point(x)
            steps, points = differenced(x)
            ge, gm = np.zeros(n), np.zeros((len(m), n))
            for j, xj in enumerate(points):
                ej, mj = point(xj)
                ge[j] = (ej - e) / steps[j] if np.isfinite(ej) and np.isfinite(e) else 0.0
                gm[:, j] = (mj - m) / steps[j]
            energies = self.energies.get(x.tobytes())
            if np.all(np.isfinite(gm)) and energies is not None:
                self.slopes = (x, m, gm, [en - c.e0 for en, c in zip(energies, self.prepared, strict=True)])
            return e, m, ge, gm

        def guard():
            if self.spent():
                raise _BudgetSpent

        gradients = [0]

        def f(x):
            guard()
            return point(x)[0] * scale

        def g(x):
            guard()
            if stall is not None and stall.stalled(self.best_x is not None, self.best_e):
                raise _BudgetSpent
            gradients[0] += 1
            xc = np.clip(np.asarray(x, float), 0.0, 1.0)
            if self._last_differences(xc, differenced(xc)[1]):
                raise _BudgetSpent
            return fd(x)[2] * scale

        def c(x):
            guard()
            return point(x)[1]

        def cj(x):
            guard()
            return fd(x)[3]

        self.full = True
        try:
            res = minimize(f, x0, jac=g, method="SLSQP", bounds=[(0.0, 1.0)] * n,
                           constraints=[{"type": "ineq", "fun": c, "jac": cj}],
                           options={"maxiter": SQP_ITERATIONS, "ftol": 1e-6})
            return int(res.nit)
        except _BudgetSpent:  # the evaluation budget ends the polish: its best point is kept
            return gradients[0]
        finally:
            self.full = False

    def _last_differences(self, x, points) -> bool:
        """When the polish's differences at iterate x spend the rest of the budget, no step is
        taken from them (the next call ends the polish): over several cases they are then only
        candidates, run screened as the derivative-free phases run theirs (the same best point
        and fallbacks, fewer motions). True when so (the polish ends)."""
        if len(self.cases) == 1 or self.count + sum(p.tobytes() not in self.memo for p in points) \
                < self.max_evaluations:
            return False
        self.point(x)
        self.full = False
        try:
            for xj in points:
                self.point(xj, bound=self.prepared[0].e0)
        finally:
            self.full = True
        return True

    def _pattern_search(self, x_mid, step: float = PATTERN_STEP) -> int:
        """Compass search from the best feasible point: each variable +- step, a success is kept
        (and tried again at twice the step), a sweep without one halves the step. Returns sweeps."""
        x = self.best_x if self.best_x is not None else x_mid
        e = self.best_e if self.best_x is not None else _penalised(self.point(x))
        sweeps = 0
        while not self.spent() and step > PATTERN_MIN_STEP:
            sweeps += 1
            improved = False
            for j in range(len(x)):
                for sign in (1.0, -1.0):
                    if self.spent():
                        return sweeps
                    trial = x.copy()
                    trial[j] = np.clip(trial[j] + sign * step, 0.0, 1.0)
                    if trial[j] == x[j]:
                        continue
                    value = _penalised(self.point(trial, bound=e))
                    if value < e:
                        x, e, improved = trial, value, True
                        far = x.copy()
                        far[j] = np.clip(far[j] + sign * step, 0.0, 1.0)
                        if not self.spent() and far[j] != x[j]:
                            value = _penalised(self.point(far, bound=e))
                            if value < e:
                                x, e = far, value
                        break
            if not improved:
                step *= 0.5
        return sweeps


def _quantised(value, quantum):
    """``value`` rounded to a multiple of ``quantum`` (what the search's decisions see)."""
    return np.round(np.asarray(value, float) / quantum) * quantum if np.ndim(value) else \
        float(np.round(value / quantum) * quantum)


def _penalised(em):
    e, m = em
    return e if m.min() >= 0 else np.inf


def _end_tolerance_deg(case) -> float:
    """How close a run of ``case`` ends at its target [deg]: behind an IIR setpoint filter (a
    calibrated lag) the axes settle to it and the run ends within the model's standstill
    tolerance; every other run ends on it."""
    from ..motion.controller import ControllerMotion, motion_parameters

    if not isinstance(case.motion, ControllerMotion):
        return 0.0
    return motion_parameters(case.dyn.desc).standstill_tolerance_deg


def _check_original(original, start, end, step, end_tolerance_deg: float = 0.0) -> None:
    """An ``original`` handed in must be the original program on the fine grid (else the
    optimiser would compare against another move), ending within ``end_tolerance_deg``."""
    m = original.motion
    if abs(m.step_s - step) > 0.05 * step or not (np.allclose(m.q[0], start, atol=1e-9)
                                           and np.allclose(m.q[-1], end, atol=1e-6 + end_tolerance_deg)):
        raise ValueError("the original evaluation handed to the optimiser is not the move start -> end "
                         f"on the {step * 1e3:g} ms grid")


def _warm_hint(dyn, start, end, duration, spec, settings):
    """The polynomial optimum (6,) at ``duration`` (within the limits if it can, else without), or None."""
    from ..motion.energy import objective_model
    from .solve import optimize_via

    for limited in (True, False):
        s = settings
        res = optimize_via(dyn, start, end, duration=duration, step=WARM_STEP_FACTOR * s.step,
                           energy_model=objective_model(s.energy_model),
                           vel_percent=spec.vel_percent, speed_limits=limited and s.speed_limits,
                           accel_limits=limited and s.accel_limits, torque_limits=limited and s.torque_limits,
                           deviation=False, starts=1, maxiter=50)
        if res.status == Status.OPTIMIZED:
            return np.asarray(res.via_deg, float)
    return None


def _warm_directions(hint, start, end, encode, x_mid):
    """Directions in x from the polynomial optimum ``hint``: all axes, wrist at midpoint."""
    if hint is None:
        return []
    mid = midpoint(start, end)
    wrist = hint.copy()
    wrist[3:6] = mid[3:6]
    out = []
    for via in (hint, wrist):
        d = encode(via) - x_mid
        if np.abs(d).max() > 1e-6:
            out.append(d)
    return out


def _result(status, message, energy_model, desc, ev0, ev, via, mid, dev_limit, iterations, evaluations,
            wall, starts, motion, vel, acc, deviation: bool = True, tool=None) -> OptimizationResult:
    m = ev.motion
    # margins against the limits as the search checks them (within ROUNDING of the limit)
    speed = float((m.speed_limit_deg_s * (1 + ROUNDING) - np.abs(m.qd)).min())
    acc_margin = None if desc.acceleration_deg_s2 is None else \
        float((np.asarray(desc.acceleration_deg_s2) * (1 + ROUNDING) - np.abs(m.qdd)).min())
    torque = float((np.asarray(desc.torque_nm) - np.abs(ev.tau)).min())
    dev = None
    if deviation:
        limit = dev_limit or DeviationLimit(desc, ev0.motion.q, 1.0, tool)
        dev = float(limit.distances(ev).max())
    return OptimizationResult(
        status=status, message=message, energy_model=energy_model, duration_s=ev0.motion.duration_s,
        samples=m.samples, via_deg=np.array(via, float), midpoint_deg=mid.copy(),
        energy_initial_j=motion_energy(ev0, energy_model), energy_optimized_j=motion_energy(ev, energy_model),
        speed_margin_deg_s=speed, acc_margin_deg_s2=acc_margin, torque_margin_nm=torque,
        max_tcp_deviation_mm=dev, iterations=iterations, evaluations=evaluations, wall_s=wall, starts=starts,
        energies_initial=motion_energies(ev0), energies_optimized=motion_energies(ev),
        motion=getattr(motion, "name", "controller"), duration_before_s=move_duration(ev0.motion),
        duration_after_s=move_duration(m), via_vel_percent=float(vel), via_acc_percent=float(acc),
        original=ev0,
    )
