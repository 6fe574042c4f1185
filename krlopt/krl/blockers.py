"""What blocks the most moves: every cause of an unknown start, end or speed, and the
project-file entry (:mod:`krlopt.krl.hints`) that would lift it, ranked greedily.

A move is resolvable when its start, its end and its speed are known. Each cause is named by
its root (:meth:`Cause.root`), so "after CALL a() ...: after CALL SetBaseTool() ..." and a
direct call of SetBaseTool() are one blocker. The ranking re-runs the analysis (lifting a
cause can show the next one on the same paths). Each step orders the open causes by their
share of the moves they help complete (a blocked move counts 1 / its causes still open for
each of them, and nothing when a cause on it has no hint), then the moves they block; it
re-runs the analysis with each of the first ``LOOKAHEAD`` and takes the one that completes the
most moves, then gives the most known starts (a hint that completes nothing alone is measured
with the entries its moves then wait on, per entry). ``unlocks_after`` is the number of
resolvable moves with this hint and all above it, as that re-run counts them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .causes import Cause, Kind
from .hints import HintsError

MAX_STEPS = 10  # hints ranked by re-running the analysis (each one re-run of the whole tree)
LOOKAHEAD = 4  # candidates each step measures by a re-run
RUNS_PER_STEP = 3  # re-runs a ranking may spend, on average per step (a big tree: a second each)
_NO_HINT = {  # what the project file cannot settle, and why
    Kind.RECURSIVE: "recursion", Kind.NO_FIXPOINT: "analysis bound", Kind.VAR_DIFFERS: "computed at run time",
    Kind.VAR_INDEX: "computed at run time", Kind.FIELD_COMPUTED: "computed at run time",
    Kind.VALUE_UNREADABLE: "computed at run time", Kind.COMPUTED: "computed at run time",
    Kind.SYSTEM_VALUE: "computed at run time", Kind.RELATIVE: "computed at run time",
    Kind.EXPRESSION_TARGET: "computed at run time", Kind.SYSTEM_TARGET: "computed at run time",
    Kind.BRAKE: "the robot stops anywhere", Kind.PARSE_FAILED: "fix the file",
    Kind.CURRENT_DIFFERS: "the paths leave the robot at different points",
}


@dataclass
class Blocker:
    cause: str  # for people
    moves: int  # the moves it blocks (when it was ranked)
    hint: str | None  # a complete krlopt.toml entry, or None
    unlocks_after: int | None = None  # resolvable moves with this hint and all above it
    key: tuple = ()

    def to_dict(self) -> dict:
        return {"cause": self.cause, "moves": self.moves, "hint": self.hint,
                "unlocks_after": self.unlocks_after}


def _toml(kind: str, **values) -> str:
    def value(v):
        return ("true" if v else "false") if isinstance(v, bool) else repr(v) if isinstance(v, int | float) \
            else '"' + str(v).replace('"', '\\"') + '"'
    return f"[[{kind}]]\n" + "".join(f"{k} = {value(v)}\n" for k, v in values.items())


def _speed_routine(cause: Cause) -> str | None:
    """The routine that holds a speed cause's statement: the innermost call on its chain."""
    name = None
    while cause.kind in (Kind.AFTER_CALL, Kind.TARGET_UNKNOWN) and cause.inner is not None:
        if cause.kind is Kind.AFTER_CALL:
            name = cause.subject
        cause = cause.inner
    return name


def describe(cause: Cause, suggest: Callable[[str], tuple[str, str] | None] = lambda name: None
             ) -> tuple[tuple, str, str | None]:
    """(key, text, hint) of one cause on a move's paths; ``suggest(routine)``: the point a
    [[start]] hint proposes for it and why (None: the program suggests none)."""
    root = cause.root()
    k = root.kind
    if k in (Kind.NO_SOURCE, Kind.NO_SOURCE_FUNCTION):
        name = root.subject
        return ((k.value, name.upper()), f"{name}() has no source in the tree (it may move the robot and set "
                "the speed)", _toml("call", name=name, moves=False))
    if k is Kind.BAS_ACTION:
        return ((k.value, root.subject.upper()), f"BAS(#{root.subject}) is not known not to move", None)
    if k is Kind.HANDLER_NO_SOURCE:
        return ((k.value, root.number, root.subject.upper()),
                f"interrupt {root.number}: its handler {root.subject}() has no source in the tree and "
                "may fire",
                _toml("interrupt", number=root.number, routine=root.subject, moves=False))
    if k in (Kind.HANDLER_MOVES, Kind.HANDLER_NEVER_RETURNS):
        return ((k.value, root.number, root.subject.upper()),
                f"interrupt {root.number}: its handler {root.subject}() moves the robot ({root.text()})",
                None)
    if k is Kind.NO_DECL:
        return ((k.value, root.number),
                f"interrupt {root.number} is switched on, declared nowhere in the tree", None)
    if k in (Kind.RESUMES, Kind.RESUME_LANDS):
        return ((k.value, root.subject.upper()), f"an interrupt handler RESUMEs: {root.text()}", None)
    if k is Kind.ENTRY:
        name = root.subject
        text = f"where {name}() is entered: no call in the tree says"
        if (proposal := suggest(name)) is None:
            return ((k.value, name.upper()), text, None)
        point, why = proposal
        where = {"axes": point} if point.startswith("{") else {"point": point}  # an axis literal, or a name
        return ((k.value, name.upper()), f"{text} (proposed: {point}, {why})",
                _toml("start", routine=name, **where))
    if k is Kind.SPEED_COMPUTED:
        routine = _speed_routine(cause)
        text = f"the speed is computed on the controller ({root.subject}"
        if routine is None:
            return ((k.value, root.subject, root.line), text + f", line {root.line})", None)
        return ((k.value, routine.upper()), text + f" in {routine}(); proposed: 100 %, put in the speed it "
                "really sets)", _toml("speed", routine=routine, vel_percent=100))
    if k is Kind.UNKNOWN_STATEMENT:
        return ((k.value, root.subject.split()[0].upper()), f"a statement the analysis does not know: "
                f"{root.subject.split()[0]}", None)
    why = _NO_HINT.get(k, "not a fact of the project file")
    return ((k.value, root.text()), f"{root.text()} ({why})", None)


@dataclass
class MoveState:
    """One PTP move as the ranking sees it after a run: resolvable, or the causes blocking it."""

    resolvable: bool
    causes: list  # [(key, text, hint)]
    start_known: bool = False  # its end is known and its start too (in joint space)


def _score(states: list[MoveState]) -> tuple[int, int]:
    """What a set of hints gives: resolvable moves, then moves with end and start known."""
    return sum(s.resolvable for s in states), sum(s.start_known for s in states)


def rank(run: Callable[[str], list[MoveState]], base: str = "", steps: int = MAX_STEPS,
         lookahead: int = LOOKAHEAD) -> tuple[list, int]:
    """(blockers, resolvable moves without hints) ranked greedily. ``run(hints_text)`` analyses
    the tree with that project-file text (``base``, the user's own file, then the hints taken)
    and gives each move's state. Each step re-runs the analysis with each of the ``lookahead``
    candidates first by share and takes the one that gives the most (:func:`_score`); between
    equals, the first by share."""
    states = run(base)
    before = sum(s.resolvable for s in states)
    counted = _count(states)
    taken, out, text, invalid = set(), [], base, set()
    budget = [RUNS_PER_STEP * steps]

    def measured(tried):
        budget[0] -= 1
        return run(tried)

    for _ in range(steps):
        candidates = [(n, key) for key, (n, _, hint) in counted.items()
                      if hint is not None and key not in taken and key not in invalid]
        if not candidates:
            break
        blocked = [{c[0] for c in st.causes} for st in states if not st.resolvable]
        liftable = [keys for keys in blocked  # a move some cause of which no entry lifts stays blocked
                    if all(counted.get(k, (0, "", None))[2] is not None and k not in invalid for k in keys)]

        def share(key, liftable=liftable):  # each move it helps, by the share of its causes still open
            return sum(1 / len(keys - taken) for keys in liftable if key in keys)

        def gain(key, blocked=blocked):  # the moves whose every cause this hint and those above lift
            return sum(1 for keys in blocked if key in keys and keys <= taken | {key})

        candidates.sort(key=lambda c: (round(share(c[1]), 9), c[0], gain(c[1]), str(c[1])), reverse=True)
        now = _score(states)
        best, tried_runs = None, 0
        width = lookahead if liftable else 1  # no blocked move can be completed: nothing to measure
        for n, key in candidates:
            if tried_runs >= width or (best is not None and budget[0] <= 0):
                break
            if best is not None and n < best[0][0]:  # a hint completes at most the moves it blocks
                continue
            _, cause, hint = counted[key]
            tried = _joined(text, hint)
            try:
                after = measured(tried)
            except HintsError:  # a proposal the tree does not bear out: listed without it
                counted[key] = (n, cause, None)
                invalid.add(key)
                continue
            tried_runs += 1
            worth = _worth(now, _score(after), 1)
            # it may show the next cause on its paths: measure the two
            if worth == (0, 0) and budget[0] > 0 and liftable:
                worth = _chain(measured, now, tried, key, states, after, taken | invalid)
            if best is None or worth > best[0]:
                best = (worth, n, key, cause, hint, tried, after)
        if best is None:
            continue
        _, n, key, cause, hint, text, states = best
        taken.add(key)
        out.append(Blocker(cause, n, hint, sum(s.resolvable for s in states), key))
        counted = _count(states)
        for k in invalid:
            if k in counted:
                counted[k] = (*counted[k][:2], None)
    first = _count(run(base)) if out else counted  # the causes of the plain run, for the rest
    listed = {b.key for b in out}
    rest = sorted(((n, cause, hint, key) for key, (n, cause, hint) in first.items() if key not in listed),
                  key=lambda r: (-r[0], r[1]))
    out += [Blocker(cause, n, None if key in invalid else hint, None, key) for n, cause, hint, key in rest]
    return out, before


def _joined(text: str, hint: str) -> str:
    """Project-file text with one more entry (a blank line between entries)."""
    return text + ("\n" if text and not text.endswith("\n") else "") + ("\n" if text else "") + hint


def _worth(now: tuple, after: tuple, hints: int) -> tuple:
    """What ``hints`` entries give, per entry: resolvable moves, then moves with a known start."""
    return tuple(round((a - b) / hints, 9) for a, b in zip(after, now, strict=True))


def _chain(run, now, tried, key, before, after, closed) -> tuple:
    """The worth of a hint that completes no move alone, with the entries its moves then wait on
    (lifting a call without source can show the routine's entry behind it): one more re-run with
    them all; (0, 0) when its moves wait on a cause no entry lifts."""
    helped = [i for i, s in enumerate(before) if not s.resolvable and any(c[0] == key for c in s.causes)]
    more = {}
    for i in helped:
        causes = after[i].causes
        if any(c[2] is None for c in causes):
            continue
        more.update((c[0], c[2]) for c in causes if c[0] not in closed and c[0] != key)
    if not more:
        return (0, 0)
    text = tried
    for hint in more.values():
        text = _joined(text, hint)
    try:
        chained = run(text)
    except HintsError:
        return (0, 0)
    return _worth(now, _score(chained), 1 + len(more))


def _count(states: list[MoveState]) -> dict:
    counted: dict = {}
    for s in states:
        if s.resolvable:
            continue
        for key, text, hint in {c[0]: c for c in s.causes}.values():
            n, _, _ = counted.get(key, (0, text, hint))
            counted[key] = (n + 1, text, hint)
    return counted
