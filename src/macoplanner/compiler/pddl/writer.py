"""`model.PTask` → PDDL text: the domain and the problem, with comments.

The output depends only on the task (no timestamps, no paths, no dictionary order), so two
runs on the same specs and task write byte-identical files. Comments (`;` to the end of the
line) say what each predicate means, which action and value each action is, and which rule,
safety clause, FSM or requirement — and which manual passage — each precondition comes from.
"""

from __future__ import annotations

from macoplanner.compiler.pddl.formulas import Formula
from macoplanner.compiler.pddl.model import CondEffect, PAction, PTask

REQUIREMENTS = (":strips", ":negative-preconditions", ":disjunctive-preconditions",
                ":conditional-effects", ":action-costs")
WIDTH = 100


def formula_text(f: Formula) -> str:
    tag = f[0]
    if tag == "atom":
        return f"({f[1]})"
    if tag == "true":
        return "(and)"
    if tag == "false":
        return "(or)"
    if tag == "not":
        return f"(not {formula_text(f[1])})"
    return f"({tag} " + " ".join(formula_text(x) for x in f[1]) + ")"


def _lines(f: Formula, indent: str) -> list[str]:
    """A formula over several lines when it does not fit on one."""
    text = indent + formula_text(f)
    if len(text) <= WIDTH or f[0] not in ("and", "or", "not"):
        return [text]
    if f[0] == "not":
        inner = _lines(f[1], indent + "     ")
        inner[0] = indent + "(not " + inner[0].lstrip()
        inner[-1] += ")"
        return inner
    out = [f"{indent}({f[0]}"]
    for x in f[1]:
        out.extend(_lines(x, indent + "  "))
    out[-1] += ")"
    return out


def _comment(text: str, indent: str) -> str:
    return f"{indent}; {text}".rstrip()


def domain_text(t: PTask) -> str:
    out = [_comment(h, "") for h in t.header]
    out.append(f"(define (domain {t.domain})")
    out.append(f"  (:requirements {' '.join(REQUIREMENTS)})")
    out.append("  (:predicates")
    for name, legend in t.predicates:
        out.append(f"    ({name})" + (f"  ; {legend}" if legend else ""))
    out.append("  )")
    out.append("  (:functions (total-cost) - number)")
    for a in t.actions:
        out.extend(_action(a))
    out.append(")")
    return "\n".join(out) + "\n"


def _action(a: PAction) -> list[str]:
    out = [""]
    out.extend(_comment(c, "  ") for c in a.comments)
    out.append(f"  (:action {a.name}")
    out.append("    :parameters ()")
    out.append("    :precondition (and")
    for c in a.preconditions:
        out.extend(_comment(x, "      ") for x in c.comments)
        out.extend(_lines(c.formula, "      "))
    out[-1] += ")"
    out.append("    :effect (and")
    for e in a.effects:
        out.extend(_effect(e))
    out.append(f"      (increase (total-cost) {a.cost})))")
    return out


def _effect(e: CondEffect) -> list[str]:
    out = [_comment(c, "      ") for c in e.comments]
    lits = [f"({p})" for p in e.adds] + [f"(not ({p}))" for p in e.dels]
    if e.condition == ("true",):  # plain literals of the action's top-level (and ...)
        out.append("      " + " ".join(lits))
        return out
    body = lits[0] if len(lits) == 1 else "(and " + " ".join(lits) + ")"
    cond = _lines(e.condition, "        ")
    out.append("      (when")
    out.extend(cond)
    out.append("        " + body + ")")
    return out


def problem_text(t: PTask) -> str:
    out = [_comment(h, "") for h in t.problem_header]
    out.append(f"(define (problem {t.problem})")
    out.append(f"  (:domain {t.domain})")
    out.append("  (:init")
    out.extend(f"    ({p})" for p in t.init)
    out.append("    (= (total-cost) 0))")
    out.extend(_comment(c, "  ") for c in t.goal_comments)
    out.append("  (:goal")
    out.extend(_lines(t.goal, "    "))
    out[-1] += ")"
    out.append("  ; a shortest plan; among those, the shorter waits")
    out.append("  (:metric minimize (total-cost)))")
    return "\n".join(out) + "\n"
