"""No start is claimed known where two paths disagree: random structured programs, checked
against an independent executor that runs the statement tree (each loop 0 to 4 times) and
records, for every motion, the targets of the motions that can run right before it."""

import random

import pytest

from krlopt.krl.parse import parse_src

START = "<start>"
INT = "<interrupt>"  # a moving interrupt handler may fire before the move: it starts anywhere
MOVING = 2  # INTERRUPT DECL 2 ... DO away( ): away() moves the robot; 1 DO still( ) does not
SUBS = 3


def _gen(rng: random.Random, depth: int, counter: list, sub: int = 0) -> list:
    """A random body; ``sub`` > 0: of subroutine ``sub``, which calls only higher-numbered ones
    (no recursion) and does not switch interrupts (main does)."""
    out = []
    for _ in range(rng.randint(1, 4)):
        r = rng.random()
        if depth > 0 and r < 0.12:
            out.append(("if", _gen(rng, depth - 1, counter, sub), _gen(rng, depth - 1, counter, sub)
                        if rng.random() < 0.5 else []))
        elif depth > 0 and r < 0.20:
            out.append(("while", _gen(rng, depth - 1, counter, sub)))
        elif depth > 0 and r < 0.26:
            out.append(("repeat", _gen(rng, depth - 1, counter, sub)))
        elif depth > 0 and r < 0.33:
            cases = [_gen(rng, depth - 1, counter, sub) for _ in range(rng.randint(1, 3))]
            out.append(("switch", cases, _gen(rng, depth - 1, counter, sub) if rng.random() < 0.5 else None))
        elif depth > 0 and r < 0.39:  # GOTO over some statements to a label after them
            counter[1] += 1
            out.append(("goto", counter[1], _gen(rng, depth - 1, counter, sub), rng.random() < 0.6))
        elif r < 0.47 and sub < SUBS:
            out.append(("call", rng.randint(sub + 1, SUBS)))
        elif r < 0.53 and sub == 0:
            out.append((rng.choice(("on", "off")), rng.choice((1, MOVING))))
        elif r < 0.60:
            out.append(("other",))
        else:
            counter[0] += 1
            out.append(("ptp", counter[0], f"XP{rng.randint(1, 4)}"))
    return out


def _text(stmts, lines: list, ids: dict) -> None:
    for s in stmts:
        if s[0] == "ptp":
            lines.append(f"PTP {s[2]}")
            ids[len(lines)] = s[1]
        elif s[0] == "other":
            lines.append("n = n + 1")
        elif s[0] == "call":
            lines.append(f"sub{s[1]}( )")
        elif s[0] in ("on", "off"):
            lines.append(f"INTERRUPT {s[0].upper()} {s[1]}")
        elif s[0] == "goto":
            lines += ["IF $IN[5] THEN", f"GOTO L{s[1]}", "ENDIF"] if s[3] else [f"GOTO L{s[1]}"]
            _text(s[2], lines, ids)
            lines.append(f"L{s[1]}:")
        elif s[0] == "if":
            lines.append("IF $IN[1] THEN")
            _text(s[1], lines, ids)
            if s[2]:
                lines.append("ELSE")
                _text(s[2], lines, ids)
            lines.append("ENDIF")
        elif s[0] == "while":
            lines.append("WHILE $IN[2]")
            _text(s[1], lines, ids)
            lines.append("ENDWHILE")
        elif s[0] == "repeat":
            lines.append("REPEAT")
            _text(s[1], lines, ids)
            lines.append("UNTIL $IN[3]")
        elif s[0] == "switch":
            lines.append("SWITCH n")
            for i, case in enumerate(s[1], start=1):
                lines.append(f"CASE {i}")
                _text(case, lines, ids)
            if s[2] is not None:
                lines.append("DEFAULT")
                _text(s[2], lines, ids)
            lines.append("ENDSWITCH")


def _run(stmts, states: frozenset, seen: dict, subs: dict) -> frozenset:
    """Every (position, interrupts on) the robot can be at after ``stmts`` from ``states``."""
    for s in stmts:
        if not states:
            return states
        if s[0] == "ptp":
            seen.setdefault(s[1], set()).update(INT if MOVING in on else pos for pos, on in states)
            states = frozenset((s[2], on) for _, on in states)
        elif s[0] == "call":
            seen.setdefault("called", set()).add(s[1])
            states = _run(subs[s[1]], states, seen, subs)
        elif s[0] == "on":
            states = frozenset((pos, on | {s[1]}) for pos, on in states)
        elif s[0] == "off":
            states = frozenset((pos, on - {s[1]}) for pos, on in states)
        elif s[0] == "goto":  # the statements jumped over run only when the jump is not taken
            states = (states | _run(s[2], states, seen, subs)) if s[3] else states
        elif s[0] == "if":
            states = _run(s[1], states, seen, subs) | (_run(s[2], states, seen, subs) if s[2] else states)
        elif s[0] in ("while", "repeat"):
            after, cur = (frozenset() if s[0] == "repeat" else states), states
            for _ in range(4):
                cur = _run(s[1], cur, seen, subs)
                after |= cur
            states = after
        elif s[0] == "switch":
            out = frozenset() if s[2] is not None else states
            for case in s[1] + ([s[2]] if s[2] is not None else []):
                out |= _run(case, states, seen, subs)
            states = out
    return states


@pytest.mark.parametrize("seed", range(150))
def test_random_programs_never_guess(tmp_path, seed):
    rng = random.Random(seed)
    counter = [0, 0]
    body = _gen(rng, 3, counter)
    subs = {k: _gen(rng, 2, counter, k) for k in range(1, SUBS + 1)}
    lines, ids = ["DEF prog( )", "INTERRUPT DECL 1 WHEN $IN[10] DO still( )",
                  f"INTERRUPT DECL {MOVING} WHEN $IN[11] DO away( )"], {}
    _text(body, lines, ids)
    lines.append("END")
    for k, sub in subs.items():
        lines.append(f"DEF sub{k}( )")
        _text(sub, lines, ids)
        lines.append("END")
    lines += ["DEF still( )", "n = 0", "END", "DEF away( )", "PTP XAWAY", "END"]
    path = tmp_path / "prog.src"
    path.write_text("\n".join(lines) + "\n")
    seen: dict = {}
    _run(body, frozenset({(START, frozenset())}), seen, subs)
    for k in sorted(subs):  # a routine no call reaches starts anywhere (it calls only higher ones)
        if k not in seen.get("called", ()):
            _run(subs[k], frozenset({(START, frozenset())}), seen, subs)
    for motion in parse_src(path).motions:
        if motion.line not in ids:
            continue  # the handler's own motion
        before = seen.get(ids[motion.line], set())
        info = motion.start
        if not before:  # never runs: jumped over, or in a routine never called
            assert not info.known, (seed, motion.line, info)
        elif len(before) == 1 and START not in before and INT not in before:
            assert info.known and info.point == next(iter(before)), (seed, motion.line, before, info)
        else:
            assert not info.known, (seed, motion.line, before, info)
            if START not in before and INT not in before:
                assert sorted(info.candidates) == sorted(before)
