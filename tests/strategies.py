"""Hypothesis strategies: random well-formed specs (as IR or as text), plans, tasks, state
documents and check reports.

A generated device is well-formed, not just parsable: every name it uses is declared, names
are unique in the device namespace and never a keyword, comparisons are typed (an enum
variable against one of its values, a number against a quantity in its unit, an LED against
ON/OFF), bound controls take their variable's domain, the modes of an FSM are mutually
exclusive (each fixes a different value of one enum variable), auto transitions cannot cycle
(they only set variables no auto condition reads, to constants), procedure branches and
`run`s name existing steps and procedures, and with the manuals of `manual_texts` every
quote is where it is cited. What it does not promise: that its spec tests pass, or that its
rules are consistent or satisfiable.

Geometry sizes, durations and tolerances are positive, literal values of a knob lie in its
range, read-only controls are never operated, `$seconds` / `$value` only feed variables in
the matching unit. Specs stay small: each kind of item is in about half the examples, one or
two of it.

- `devices()`, `specs()`: IR (no spans). `spec_texts()`: canonical text with random layout
  noise, own-line and trailing comments and blank lines (`noisy_text` on any canonical text).
- `conditions(device)`, `patterns(device)`, `primitives(device)`, `ltl_formulas(device)`.
- `plans(device=None)`, `tasks()`, `check_reports()`; `device_states`, `device_memories`:
  schema-level documents over any names.
- `fuzz_plans(space)`, `fuzz_cases(space)` over a `PlanSpace(device, compiled)`: the plans
  `macoplanner fuzz` draws (from `macoplanner.checker.fuzz_strategies`; not redefined here).
- `manual_texts(device)`: manual files holding every quote where it is cited.
- `examples(limit)`: the example count for a costly property.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from hypothesis import settings
from hypothesis import strategies as st

# the fuzzer's plan strategies, re-exported so that the tests draw exactly what fuzz draws
from macoplanner.checker.fuzz_gen import PlanSpace  # noqa: F401
from macoplanner.checker.fuzz_strategies import cases as fuzz_cases  # noqa: F401
from macoplanner.checker.fuzz_strategies import drawn_int
from macoplanner.checker.fuzz_strategies import plans as fuzz_plans  # noqa: F401
from macoplanner.compiler.fmt.printer import format_spec
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.grammar.parser import _lark
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import ltlf
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import plan as P

Draw = Callable[[st.SearchStrategy[Any]], Any]


def examples(limit: int) -> int:
    """How many examples a costly property runs: the profile's count, but at most `limit`.

    Hypothesis costs ~50 µs a draw and a generated spec takes ~150 draws plus two parses, so
    the CI profile's 10,000 would take minutes per spec-level property; such properties take
    a fixed share of it instead (the cheap ones run the full count).
    """
    return min(settings.default.max_examples, limit)


def _keywords() -> frozenset[str]:
    words = set()
    for t in _lark().terminals:
        if t.pattern.type == "str" and re.fullmatch(r"[a-z_]+", t.pattern.value):
            words.add(t.pattern.value)
    # LTLf operators and constants, so names can appear in raw formulas.
    return frozenset(words | {"true", "false", "X", "WX", "F", "G", "U", "R", "W", "Y", "O",
                              "H", "S", "ON", "OFF"})


KEYWORDS = _keywords()

# ------------------------------------------------------------------ basic values

_TEXT_ALPHABET = st.characters(
    codec="utf-8", exclude_categories=("Cs", "Cc", "Zl", "Zp"), exclude_characters="~",
) | st.sampled_from('"\\#@{}\t\n ')

_TRICKY = ("", "plain", 'say "hi"', "back\\slash", "tab\there", "two\nlines", "# no comment",
           "@m:3 no provenance", "{braces}", "ünïcode 20 °C", "  spaced  ", "\\\"")
# Mostly a pool of strings that stress quoting (one draw), sometimes arbitrary text.
strings = st.sampled_from(_TRICKY) | st.text(_TEXT_ALPHABET, max_size=8)
# One draw per number: integers and two-decimal fractions, negative ones included.
numbers = st.integers(-20_000, 100_000).map(lambda i: i / 100 if i % 4 else float(i // 400))
positive_numbers = st.integers(1, 100_000).map(lambda i: i / 100 if i % 4 else float(i // 4 + 1))
UNITS = ("s", "Hz", "mW", "V", "%", "mm")
_LOWER = ("engine", "load", "temp", "speed", "power", "fault", "ready", "door", "run_s", "trip")
_UPPER = ("BTN", "SWITCH", "KNOB", "LED", "ESTOP", "SELECT", "KEY_SW", "DISPLAY", "SENSOR")
_VALUES = ("OPEN", "CLOSED", "LOW", "HIGH", "FWD", "REV", "STOPPED", "RUNNING", "IDLE", "PANEL")
_MODES = ("IDLE_MODE", "RUNNING_MODE", "FAULT_MODE", "STANDBY", "ARMED")
_TEMPLATES = ("ltl", "invariant", "forbid", "precedence", "precedence_first", "response",
              "response_within", "next", "absence")
_SHAPES = ("round", "rect", "mushroom", "key", "lever")
_BARE = ("press", "toggle", "rotate", "wait", "move_to")


def _pick(draw: Draw, seq: Sequence[Any]) -> Any:
    """One element; a drawn index is cheaper than a fresh `sampled_from` and shrinks alike."""
    return seq[drawn_int(draw, 0, len(seq) - 1)] if len(seq) > 1 else seq[0]


def _flags(draw: Draw, n: int) -> list[bool]:
    """n independent coin flips from one draw (shrinks to all False)."""
    bits = drawn_int(draw, 0, (1 << n) - 1)
    return [bool(bits >> i & 1) for i in range(n)]


def _count(draw: Draw, most: int) -> int:
    """0..most, each half as likely as the one before (keeps specs short)."""
    if most <= 0:
        return 0
    top = (1 << most) - 1
    return most - (top - drawn_int(draw, 0, top)).bit_length()  # draw 0 (shrunk) -> 0


def quantities(unit: str | None = None, positive: bool = False) -> st.SearchStrategy[X.Quantity]:
    return (positive_numbers if positive else numbers).map(lambda v: X.Quantity(value=v,
                                                                                 unit=unit))


def _interval(draw: Draw) -> tuple[float, float]:
    a, b = draw(numbers), draw(numbers)
    return (min(a, b), max(a, b))


def _within(draw: Draw, iv: tuple[float, float]) -> float:
    lo, hi = iv
    return _pick(draw, (lo, hi, (lo + hi) / 2))


@dataclass
class _Names:
    """Unique, keyword-free names over one device's namespace."""

    used: set[str] = field(default_factory=set)

    def new(self, draw: Draw, pool: Sequence[str]) -> str:
        stem = _pick(draw, pool)
        name, i = stem, 2
        while name in self.used or name in KEYWORDS:
            name, i = f"{stem}_{i}", i + 1
        self.used.add(name)
        return name


# ------------------------------------------------------------------ vocabulary


@dataclass
class Vocab:
    """The declared names of a device being generated, with their domains."""

    states: list[M.StateVar] = field(default_factory=list)
    controls: list[M.Control] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    manuals: list[M.Manual] = field(default_factory=list)

    def controls_of(self, *kinds: str) -> list[M.Control]:
        """The operable controls of these kinds (read-only ones are never operated)."""
        return [c for c in self.controls if c.kind in kinds and not c.readonly]

    def positional(self) -> list[M.Control]:
        return [c for c in self.controls if c.positions and not c.readonly]

    def knobs(self) -> list[M.Control]:
        return [c for c in self.controls if c.range is not None and not c.readonly]


def vocab_of(device: M.Device) -> Vocab:
    return Vocab(list(device.states), list(device.controls), [m.name for m in device.modes],
                 list(device.manuals))


def _provenance(draw: Draw, v: Vocab) -> M.Provenance | None:
    """None half the time; else lines L or L-R, with a quote a quarter of the time."""
    if not v.manuals:
        return None
    shape = drawn_int(draw, 0, 7)
    if shape < 4:
        return None
    m = _pick(draw, v.manuals)
    first = drawn_int(draw, 1, 400)
    last = first + (drawn_int(draw, 1, 9) if shape in (5, 7) else 0)
    quote = draw(strings) if shape >= 6 else None
    return M.Provenance(manual=m.alias, file=m.path, lines=(first, last), quote=quote)


# ------------------------------------------------------------------ conditions


def _value_of(draw: Draw, s: M.StateVar) -> X.Ref | X.BoolLit | X.Quantity:
    if s.type == "enum":
        return X.Ref(name=_pick(draw, s.values))
    if s.type == "bool":
        return X.BoolLit(value=bool(drawn_int(draw, 0, 1)))
    return X.Quantity(value=_within(draw, s.range) if s.range else draw(numbers), unit=s.unit)


def _state_atom(draw: Draw, v: Vocab, exclude: frozenset[str] = frozenset(),
                modes: bool = True, controls: bool = True) -> X.Expr:
    states = [s for s in v.states if s.name not in exclude]
    shown = [c for c in v.controls if c.positions or c.kind == "led"] if controls else []
    kinds = ["state"] * 3 * bool(states) + ["control"] * bool(shown)
    kinds += ["mode"] * bool(modes and v.modes)
    if not kinds:
        return X.BoolLit(value=bool(drawn_int(draw, 0, 1)))
    kind = _pick(draw, kinds)
    if kind == "mode":
        return X.Ref(name=_pick(draw, v.modes))
    if kind == "control":
        c = _pick(draw, shown)
        values = ("ON", "OFF") if c.kind == "led" else c.positions
        return X.Cmp(left=X.Ref(name=c.name), op=_pick(draw, ("==", "!=")),
                     right=X.Ref(name=_pick(draw, values)))
    s = _pick(draw, states)
    if s.type == "bool":
        return X.Ref(name=s.name)
    op = _pick(draw, ("==", "!=") if s.type == "enum" else X.CMP_OPS)
    return X.Cmp(left=X.Ref(name=s.name), op=op, right=_value_of(draw, s))


def _combine(kind: str, parts: list[X.Expr]) -> X.Expr:
    """And/Or with nested same-kind arguments spliced in, as the parser builds them."""
    cls = X.And if kind == "and" else X.Or
    args = [a for p in parts for a in (p.args if isinstance(p, cls) else (p,))]
    return cls(args=tuple(args))


def _condition(draw: Draw, atom: Callable[[], X.Expr], depth: int) -> X.Expr:
    shape = drawn_int(draw, 0, 9) if depth > 0 else 0
    if shape <= 4:
        return atom()
    if shape == 5:
        return X.Not(arg=_condition(draw, atom, depth - 1))
    if shape == 9:
        return X.Implies(left=_condition(draw, atom, depth - 1),
                         right=_condition(draw, atom, depth - 1))
    parts = [_condition(draw, atom, depth - 1) for _ in range(2 + bool(drawn_int(draw, 0, 1)))]
    return _combine("and" if shape <= 7 else "or", parts)


def _state_condition(draw: Draw, v: Vocab, depth: int = 1, **kw: Any) -> X.Expr:
    return _condition(draw, lambda: _state_atom(draw, v, **kw), depth)


def _trace_condition(draw: Draw, v: Vocab, depth: int = 1) -> X.Expr:
    """A condition that may also hold action patterns (rule templates)."""
    def atom() -> X.Expr:
        return _pattern(draw, v) if drawn_int(draw, 0, 2) == 0 else _state_atom(draw, v)
    return _condition(draw, atom, depth)


@st.composite
def conditions(draw: Draw, device: M.Device, actions: bool = False, depth: int = 2) -> X.Expr:
    """A typed condition over the device's names (with action patterns if `actions`)."""
    v = vocab_of(device)
    return _trace_condition(draw, v, depth) if actions else _state_condition(draw, v, depth)


# ------------------------------------------------------------------ actions and patterns


def _pattern(draw: Draw, v: Vocab, wildcards: bool = True) -> X.Pattern:
    buttons, positional, knobs = v.controls_of("button", "estop"), v.positional(), v.knobs()
    options = ["bare", "move_to"] + ["press"] * bool(buttons) + ["toggle"] * bool(positional)
    options += ["rotate"] * bool(knobs)
    kind = _pick(draw, options)
    if kind == "bare":
        return X.Pattern(primitive=_pick(draw, _BARE))
    wild = wildcards and drawn_int(draw, 0, 3) == 0
    if kind == "move_to":
        target: Any = X.TargetAny() if wild else X.TargetName(name=_pick(draw, v.controls).name)
        return X.Pattern(primitive="move_to", target=target)
    if kind == "press":
        if wild:
            target = _pick(draw, (X.TargetAny(), X.TargetKind(control_kind="button")))
        else:
            target = X.TargetName(name=_pick(draw, buttons).name)
        return X.Pattern(primitive="press", target=target)
    if kind == "toggle":
        if wild:
            return X.Pattern(primitive="toggle", target=X.TargetAny(), value=X.Wildcard())
        c = _pick(draw, positional)
        value = _pick(draw, [X.Wildcard()] + [X.Ref(name=p) for p in c.positions])
        return X.Pattern(primitive="toggle", target=X.TargetName(name=c.name), value=value)
    c = _pick(draw, knobs)
    value = X.Wildcard() if wild else X.Quantity(value=_within(draw, c.range), unit=c.unit)
    return X.Pattern(primitive="rotate", target=X.TargetName(name=c.name), value=value)


@st.composite
def patterns(draw: Draw, device: M.Device) -> X.Pattern:
    return _pattern(draw, vocab_of(device))


def _primitive(draw: Draw, v: Vocab) -> M.ActionCall:
    buttons, positional, knobs = v.controls_of("button", "estop"), v.positional(), v.knobs()
    options = ["move_to", "verify", "wait"] + ["press"] * bool(buttons)
    options += ["toggle"] * bool(positional) + ["rotate"] * bool(knobs)
    kind = _pick(draw, options)
    if kind == "verify":
        return M.ActionCall(primitive="verify", condition=_state_condition(draw, v, depth=0))
    if kind == "wait":
        return M.ActionCall(primitive="wait",
                            seconds=draw(quantities(_pick(draw, ("s", "min")), positive=True)))
    if kind == "move_to":
        return M.ActionCall(primitive="move_to", target=_pick(draw, v.controls).name)
    if kind == "press":
        return M.ActionCall(primitive="press", target=_pick(draw, buttons).name)
    if kind == "toggle":
        c = _pick(draw, positional)
        return M.ActionCall(primitive="toggle", target=c.name,
                            value=X.Ref(name=_pick(draw, c.positions)))
    c = _pick(draw, knobs)
    return M.ActionCall(primitive="rotate", target=c.name,
                        value=X.Quantity(value=_within(draw, c.range), unit=c.unit))


@st.composite
def primitives(draw: Draw, device: M.Device) -> M.ActionCall:
    """A plan primitive over the device's controls (the body of a test or procedure step)."""
    return _primitive(draw, vocab_of(device))


def _effect(draw: Draw, v: Vocab, s: M.StateVar, pattern: X.Pattern | None,
            constant: bool = False) -> M.Effect:
    op, value = "=", _value_of(draw, s)
    when = None
    if not constant:
        shape = drawn_int(draw, 0, 5)
        if s.type == "number" and shape == 1:
            op = _pick(draw, ("+=", "-="))
        elif shape == 2 and pattern is not None and _param_fits(v, s, pattern):
            op = "+=" if pattern.primitive == "wait" else "="
            value = X.ParamRef(name="$seconds" if pattern.primitive == "wait" else "$value")
        if shape >= 4:
            when = _state_condition(draw, v, depth=0)
    return M.Effect(var=s.name, op=op, value=value, when=when, provenance=_provenance(draw, v))


def _param_fits(v: Vocab, s: M.StateVar, pattern: X.Pattern) -> bool:
    """`$seconds` (a wait) fits a variable in s, `$value` one in the rotated knob's unit."""
    if s.type != "number":
        return False
    if pattern.primitive == "wait":
        return s.unit == "s"
    if pattern.primitive == "rotate" and isinstance(pattern.target, X.TargetName):
        knob = next(c for c in v.controls if c.name == pattern.target.name)
        return knob.unit == s.unit
    return False


def _action_rule(draw: Draw, v: Vocab) -> M.ActionRule:
    pattern = _pattern(draw, v)
    requires = tuple(
        M.Requirement(condition=_state_condition(draw, v),
                      message=draw(strings) if bool(drawn_int(draw, 0, 1)) else None,
                      provenance=_provenance(draw, v))
        for _ in range(_count(draw, 2)))
    effects = tuple(_effect(draw, v, _pick(draw, v.states), pattern)
                    for _ in range(_count(draw, 2)))
    return M.ActionRule(pattern=pattern, requires=requires, effects=effects,
                        provenance=_provenance(draw, v))


# ------------------------------------------------------------------ vocabulary items


def _state_var(draw: Draw, names: _Names, v: Vocab) -> M.StateVar:
    name = names.new(draw, _LOWER)
    ty = _pick(draw, ("enum", "bool", "number"))
    has_unit, has_range, has_default = _flags(draw, 3)
    kw: dict[str, Any] = {}
    if ty == "enum":
        kw["values"] = tuple(dict.fromkeys(_pick(draw, _VALUES) for _ in range(1 + _count(draw, 2))))
    elif ty == "number":
        kw["unit"] = _pick(draw, UNITS) if has_unit else None
        kw["range"] = _interval(draw) if has_range else None
    s = M.StateVar(name=name, type=ty, **kw)
    default = _value_of(draw, s) if has_default else None
    return s.model_copy(update={"default": default, "provenance": _provenance(draw, v)})


_SIZES = st.integers(1, 20_000).map(lambda i: i / 100)  # up to 200: controls never overlap


def _geometry(draw: Draw, index: int) -> M.Geometry:
    """Control `index` sits in its own 500-wide column, so no two controls overlap."""
    at, size, square, shape, color, stroke, travel, force, rotation, units = _flags(draw, 10)
    g: dict[str, Any] = {}
    if at:
        g["at"] = (500 * index + draw(_SIZES), draw(numbers))
        g["at_unit"] = "mm" if units else None
    if size:
        w = draw(_SIZES)
        g["size"] = (w, w if square else draw(_SIZES))
        g["size_unit"] = "mm" if units else None
    if shape:
        g["shape"] = _pick(draw, _SHAPES)
    if color:
        g["color"] = _pick(draw, ("red", "green", "black", "orange"))
    for key, unit, present in (("stroke", "mm", stroke), ("travel", "mm", travel),
                               ("force", "N", force)):
        if present:
            g[key] = X.Quantity(value=draw(positive_numbers), unit=unit if units else None)
    if rotation:
        g["rotation"], g["rotation_unit"] = _interval(draw), "deg" if units else None
    return M.Geometry(**g) if bool(drawn_int(draw, 0, 1)) else M.Geometry()


def _control(draw: Draw, names: _Names, v: Vocab, bound: set[str]) -> M.Control:
    kind = _pick(draw, tuple(K.KINDS))
    k = K.KINDS[kind]
    name = names.new(draw, _UPPER)
    bind, label, aliases, default, readonly = _flags(draw, 5)
    kw: dict[str, Any] = {}
    free = [s for s in v.states if s.name not in bound]
    enums = [s for s in free if s.type == "enum"]
    nums = [s for s in free if s.type == "number" and s.range]
    if k.setting == "positions":
        if bind and enums:
            s = _pick(draw, enums)
            kw["bind"], kw["positions"] = s.name, s.values
            bound.add(s.name)
        else:
            pool = _VALUES + ("ON", "OFF")
            kw["positions"] = tuple(dict.fromkeys(_pick(draw, pool)
                                                  for _ in range(1 + _count(draw, 2))))
        if default:
            kw["default"] = _pick(draw, kw["positions"])
    elif k.setting == "number":
        if bind and nums:
            s = _pick(draw, nums)
            kw["bind"], kw["range"], kw["unit"] = s.name, s.range, s.unit
            bound.add(s.name)
        else:
            kw["range"], kw["unit"] = _interval(draw), _pick(draw, (None,) + UNITS)
    elif k.lamp:
        kw["lit"] = _state_condition(draw, v, modes=False, controls=False)
    elif k.shows == "required" or (k.shows == "allowed" and bind):
        kw["shows"] = _pick(draw, v.states).name
    if label:
        kw["label"] = draw(strings)
    if aliases:
        kw["aliases"] = tuple(draw(strings) for _ in range(1 + bool(drawn_int(draw, 0, 1))))
    kw["readonly"] = readonly and kind in ("sensor", "switch")
    return M.Control(name=name, kind=kind, geometry=_geometry(draw, len(v.controls)),
                     provenance=_provenance(draw, v), **kw)


# ------------------------------------------------------------------ behaviour items


def _autos(draw: Draw, names: _Names, v: Vocab) -> list[M.AutoTransition]:
    """Each auto sets its own variable to a constant; no auto condition reads those, so the
    fixpoint cannot cycle."""
    if len(v.states) < 2:
        return []
    targets = list({_pick(draw, v.states).name: None for _ in range(_count(draw, 2))})
    read = frozenset(targets)
    return [M.AutoTransition(
        name=names.new(draw, ("settle", "trip", "warm", "crank")),
        when=_state_condition(draw, v, exclude=read, modes=False, controls=False),
        effects=(_effect(draw, v, next(s for s in v.states if s.name == t), None, True),),
        provenance=_provenance(draw, v),
    ) for t in targets]


def _modes_and_fsm(draw: Draw, names: _Names, v: Vocab) -> tuple[list[M.Mode], list[M.Fsm]]:
    """Modes fixing distinct values of one enum variable (so they exclude each other)."""
    enums = [s for s in v.states if s.type == "enum"]
    shape = drawn_int(draw, 0, 3)
    if not enums or shape == 0:
        return [], []
    s = _pick(draw, enums)
    values = list(dict.fromkeys(_pick(draw, s.values) for _ in range(1 + _count(draw, 2))))
    modes = []
    for value in values:
        pred: X.Expr = X.Cmp(left=X.Ref(name=s.name), op="==", right=X.Ref(name=value))
        if drawn_int(draw, 0, 3) == 0:
            pred = _combine("and", [pred, _state_atom(draw, v, modes=False)])
        modes.append(M.Mode(name=names.new(draw, _MODES), predicate=pred,
                            provenance=_provenance(draw, v)))
    v.modes = [m.name for m in modes]
    if shape == 1:
        return modes, []
    transitions = tuple(M.FsmTransition(
        sources=tuple(dict.fromkeys(_pick(draw, v.modes) for _ in range(1 + bool(drawn_int(draw, 0, 1))))),
        target=_pick(draw, v.modes),
        trigger=_pattern(draw, v) if drawn_int(draw, 0, 2) else None,
        guard=_state_condition(draw, v, depth=0) if bool(drawn_int(draw, 0, 1)) else None,
        provenance=_provenance(draw, v),
    ) for _ in range(_count(draw, 3)))
    initial = _pick(draw, v.modes)
    fsm = M.Fsm(name=names.new(draw, ("modes", "safety_fsm")), initial=initial,
                transitions=transitions, provenance=_provenance(draw, v))
    return modes, [fsm]


def _branch(draw: Draw, n: int, others: Sequence[str]) -> M.Branch:
    kind = _pick(draw, ("abort", "goto") + ("run",) * bool(others))
    if kind == "goto":
        return M.Branch(kind="goto", step=drawn_int(draw, 1, n))
    if kind == "run":
        return M.Branch(kind="run", procedure=_pick(draw, others))
    return M.Branch(kind="abort")


def _step(draw: Draw, v: Vocab, i: int, n: int, others: Sequence[str]) -> M.ProcStep:
    when, pre, post, guard, retry, every = _flags(draw, 6)
    kw: dict[str, Any] = {}
    for key, present in (("when", when), ("pre", pre), ("post", post)):
        if present and bool(drawn_int(draw, 0, 1)):
            kw[key] = _state_condition(draw, v, depth=0)
    if guard and bool(drawn_int(draw, 0, 1)):
        kw["guard"] = M.Guard(condition=_state_condition(draw, v, depth=0),
                              branch=_branch(draw, n, others))
    if retry and bool(drawn_int(draw, 0, 1)):
        kw["retry"] = drawn_int(draw, 0, 3)
        kw["retry_every"] = draw(quantities("s", positive=True)) if every else None
    return M.ProcStep(index=i, action=_primitive(draw, v), provenance=_provenance(draw, v), **kw)


def _procedures(draw: Draw, names: _Names, v: Vocab) -> list[M.Procedure]:
    proc_names = [names.new(draw, ("TP_01", "TG_03", "START", "STOP"))
                  for _ in range(1 + _count(draw, 1))]
    out = []
    for name in proc_names:
        n = 1 + _count(draw, 2)
        others = [p for p in proc_names if p != name]
        steps = tuple(_step(draw, v, i, n, others) for i in range(1, n + 1))
        has_pre, has_post = _flags(draw, 2)
        pre = _state_condition(draw, v, depth=0) if has_pre else None
        post = _state_condition(draw, v, depth=0) if has_post else None
        out.append(M.Procedure(
            name=name, title=draw(strings), steps=steps,
            pre=pre, pre_provenance=_provenance(draw, v) if pre else None,
            post=post, post_provenance=_provenance(draw, v) if post else None,
            provenance=_provenance(draw, v)))
    return out


def _parameters(draw: Draw, names: _Names, v: Vocab) -> list[M.Parameter]:
    targets: list[tuple[str | None, str | None]] = [(None, _pick(draw, UNITS))]
    targets += [(s.name, s.unit) for s in v.states if s.type == "number"]
    targets += [(c.name, c.unit) for c in v.knobs()]
    out = []
    for _ in range(1 + _count(draw, 1)):
        applies_to, unit = _pick(draw, targets)
        iv = _interval(draw)
        nominal, tolerance, cue = _flags(draw, 3)
        out.append(M.Parameter(
            name=names.new(draw, ("setpoint", "cooldown", "speed_sp", "power_sp")),
            unit=unit, interval=iv,
            nominal=X.Quantity(value=_within(draw, iv), unit=unit) if nominal else None,
            tolerance=draw(quantities(unit, positive=True)) if tolerance else None,
            applies_to=applies_to,
            cue=draw(strings) if cue else None, provenance=_provenance(draw, v)))
    return out


_LTL_SHAPES = ("G({a} -> X {b})", "G({a} -> WX {b})", "F({a})", "G(!({a} & {b}))", "{a} U {b}",
               "!{a} W {b}", "G({a} -> F({b}))", "H({a})", "G({a} -> O({b}))", "{a} S {b}",
               "G(({a}) | !({b}))", "{a} R {b}", "F({a}) <-> G({b})", "G({a}) & F {b}")


def _ltl_formula(draw: Draw, v: Vocab) -> str:
    def atom() -> str:
        if v.controls and bool(drawn_int(draw, 0, 1)):
            return X.pattern_text(_pattern(draw, v, wildcards=False))
        return X.to_text(_state_atom(draw, v))
    return _pick(draw, _LTL_SHAPES).format(a=atom(), b=atom())


@st.composite
def ltl_formulas(draw: Draw, device: M.Device) -> str:
    """A raw LTLf formula of a simple shape over the device's atoms."""
    return _ltl_formula(draw, vocab_of(device))


def _rule(draw: Draw, names: _Names, v: Vocab) -> M.Rule:
    template = _pick(draw, _TEMPLATES)
    name = names.new(draw, ("stop_requires_load_off", "load_needs_voltage", "no_restart",
                            "keep_running"))
    args: tuple[Any, ...] = ()
    if template == "ltl":
        formula = parse_formula(_ltl_formula(draw, v))
    else:
        if template == "invariant":
            args = (_state_condition(draw, v),)
        elif template == "forbid":
            args = (_pattern(draw, v), _state_condition(draw, v))
        elif template in ("precedence", "precedence_first"):
            args = (_state_condition(draw, v), _pattern(draw, v))
        else:
            args = (_trace_condition(draw, v), _state_condition(draw, v, depth=0))
        formula = ltlf.template_formula(template, args)
    within = (X.Quantity(value=float(drawn_int(draw, 0, 600)), unit="s")
              if template == "response_within" else None)
    return M.Rule(name=name, template=template, formula=formula, args=args, within=within,
                  provenance=_provenance(draw, v))


def _test(draw: Draw, names: _Names, v: Vocab, procedures: dict[str, int],
          checks: Sequence[str]) -> M.SpecTest:
    """A test over `steps` or `run` of a procedure (`procedures`: name -> step count); its
    expected violations name declared checks at existing steps."""
    given = {}
    for _ in range(_count(draw, 2)):
        s = _pick(draw, v.states)
        given[s.name] = _value_of(draw, s)
    kw: dict[str, Any] = {}
    if procedures and drawn_int(draw, 0, 2) == 0:
        kw["run"] = _pick(draw, list(procedures))
        length = procedures[kw["run"]]
    else:
        kw["steps"] = tuple(_primitive(draw, v) for _ in range(_count(draw, 3)))
        length = len(kw["steps"])
    expect = _pick(draw, ("accepted", "rejected"))
    expected: tuple[M.ExpectedViolation, ...] = ()
    if expect == "rejected" and checks and length:
        expected = tuple(M.ExpectedViolation(rule=_pick(draw, checks),
                                             step=drawn_int(draw, 1, length))
                         for _ in range(_count(draw, 2)))
    return M.SpecTest(name=names.new(draw, ("stop_ok", "rejects", "tg03")), given=given,
                      expect=expect, expected=expected, **kw)


# ------------------------------------------------------------------ devices and specs


@st.composite
def devices(draw: Draw, names: _Names | None = None) -> M.Device:
    """A random well-formed device (see the module docstring for what that promises)."""
    names = names or _Names()
    v = Vocab()
    name = names.new(draw, ("generator", "engine", "motor_drive", "laser", "pump"))
    aliases = list(dict.fromkeys(_pick(draw, ("m", "man", "gen")) for _ in range(_count(draw, 2))))
    v.manuals = [M.Manual(alias=a, path=f"manuals/{a}.md", file=f"manuals/{a}.md")
                 for a in aliases]
    v.states = [_state_var(draw, names, v) for _ in range(1 + _count(draw, 2))]
    bound: set[str] = set()
    for _ in range(1 + _count(draw, 2)):
        v.controls.append(_control(draw, names, v, bound))
    # Each kind of item is present in about half the examples: small specs, every mix.
    on = dict(zip(("actions", "autos", "modes", "procedures", "safety", "parameters", "rules",
                   "relations", "tests"), _flags(draw, 9), strict=True))
    actions = [_action_rule(draw, v) for _ in range(on["actions"] + _count(draw, 1))]
    autos = _autos(draw, names, v) if on["autos"] else []
    modes, fsms = _modes_and_fsm(draw, names, v) if on["modes"] else ([], [])
    procedures = _procedures(draw, names, v) if on["procedures"] else []
    safety = [M.SafetyClause(
        name=names.new(draw, ("battery_stays_on", "no_input_during_estop")),
        trigger=_state_condition(draw, v),
        forbid=tuple(_pattern(draw, v) for _ in range(1 + bool(drawn_int(draw, 0, 1)))),
        provenance=_provenance(draw, v)) for _ in range(on["safety"] + _count(draw, 1))]
    parameters = _parameters(draw, names, v) if on["parameters"] else []
    rules = [_rule(draw, names, v) for _ in range(on["rules"] * (1 + _count(draw, 2)))]
    nodes = ([c.name for c in v.controls] + [s.name for s in v.states] + v.modes
             + [p.name for p in procedures] + [p.name for p in parameters])
    relations = [M.Relation(source=_pick(draw, nodes), relation=_pick(draw, M.RELATIONS),
                            target=_pick(draw, nodes), provenance=_provenance(draw, v))
                 for _ in range(on["relations"] * (1 + _count(draw, 1)))]
    checks = [r.name for r in rules] + [s.name for s in safety] + [f.name for f in fsms]
    tests = [_test(draw, names, v, {p.name: len(p.steps) for p in procedures}, checks)
             for _ in range(on["tests"] * (1 + _count(draw, 1)))]
    title = draw(strings) if bool(drawn_int(draw, 0, 1)) else None
    return M.Device(
        name=name, title=title, manuals=tuple(v.manuals), states=tuple(v.states),
        controls=tuple(v.controls), actions=tuple(actions), autos=tuple(autos),
        modes=tuple(modes), fsms=tuple(fsms), procedures=tuple(procedures),
        safety=tuple(safety), parameters=tuple(parameters), relations=tuple(relations),
        rules=tuple(rules), tests=tuple(tests),
    )


@st.composite
def specs(draw: Draw, max_devices: int = 2) -> M.Spec:
    """One or more devices with distinct names (one, mostly)."""
    names = _Names()
    count = 1 + (drawn_int(draw, 0, 3) == 0) * (max_devices - 1)
    return M.Spec(devices=tuple(draw(devices(names=names)) for _ in range(count)))


def _provenances(obj: Any) -> list[M.Provenance]:
    if isinstance(obj, M.Provenance):
        return [obj]
    if isinstance(obj, tuple | list):
        return [p for v in obj for p in _provenances(v)]
    if isinstance(obj, M.Item | M.Spec | M.Guard):
        return [p for name in type(obj).model_fields for p in _provenances(getattr(obj, name))]
    return []


def manual_texts(spec: M.Spec | M.Device) -> dict[str, str]:
    """Manual files (path -> text) in which every quote of the spec is where it is cited,
    so generated devices pass the provenance checks too (devices may share a manual)."""
    devices = spec.devices if isinstance(spec, M.Spec) else (spec,)
    cited: dict[str, dict[int, list[str]]] = {}
    length: dict[str, int] = {}
    for device in devices:
        by_alias = {m.alias: m.path for m in device.manuals}
        for path in by_alias.values():
            cited.setdefault(path, {})
            length.setdefault(path, 1)
        for prov in _provenances(device):
            path = by_alias[prov.manual]
            length[path] = max(length[path], prov.lines[1])
            if prov.quote:
                cited[path].setdefault(prov.lines[0], []).append(" ".join(prov.quote.split()))
    return {path: "".join(" ".join(lines.get(i, ["..."])) + "\n"
                          for i in range(1, length[path] + 1))
            for path, lines in cited.items()}


# ------------------------------------------------------------------ spec text with noise

COMMENT_MARK = "#~"  # generated comments start with it; generated strings never contain `~`
_TOKEN = re.compile(r'"(?:[^"\\\n]|\\.)*"|[^\s"]+')
_RAW_RULE = re.compile(r"^(\s*rule \w+ = )([^@#\n]*?)(\s+@.*)?$")


def _segments(text: str) -> list[tuple[str, str, bool]]:
    """Split canonical text into (whitespace before, segment, is raw formula); a raw LTLf
    formula stays one segment (its spaces are part of the rule's text)."""
    out: list[tuple[str, str, bool]] = []
    for line in text.split("\n"):
        indent = "\n" + line[: len(line) - len(line.lstrip())]
        m = _RAW_RULE.match(line)
        parts = ([(t, False) for t in _TOKEN.findall(m.group(1))] + [(m.group(2), True)]
                 + [(t, False) for t in _TOKEN.findall(m.group(3) or "")]) if m else [
            (t, False) for t in _TOKEN.findall(line)]
        for i, (seg, raw) in enumerate(parts):
            out.append((indent if i == 0 else " ", seg, raw))
    return out


def noisy_text(text: str, rnd: random.Random, comments: bool = True) -> str:
    """The same spec with random whitespace, line breaks, blank lines and (if `comments`)
    own-line and trailing comments between its tokens. How much is changed is itself random,
    from (almost) the canonical layout to one token per line. Raw formulas keep their line
    end."""
    seps = [" ", " ", "  ", "\t", "\n", "\n  ", "\n\n", "\n\n\n    "]
    noise, talk = rnd.random(), rnd.random() * 0.15 if comments else 0.0
    out: list[str] = []
    counter = 0

    def comment() -> str:
        nonlocal counter
        counter += 1
        return f"{COMMENT_MARK} c{counter}" + rnd.choice(("", " note", ' "q" # x'))

    prev_raw = False
    for i, (orig, seg, raw) in enumerate(_segments(text)):
        if i:
            sep = rnd.choice(seps) if rnd.random() < noise else orig
            if rnd.random() < talk:
                sep = rnd.choice((f"  {comment()}\n", f"\n{comment()}\n  ",
                                  f"\n\n  {comment()}\n\n"))
            if prev_raw and "\n" not in sep and not seg.startswith("@"):
                sep = "\n"
            out.append(sep)
        elif rnd.random() < talk * 3:
            out.append(f"{comment()}\n")
        out.append(seg)
        prev_raw = raw
    if rnd.random() < talk * 3:
        out.append(f"  {comment()}")
    return "".join(out) + "\n"


@st.composite
def spec_texts(draw: Draw, comments: bool = True) -> tuple[M.Spec, str]:
    """(IR, spec text): the canonical text of random devices, laid out at random."""
    spec = draw(specs())
    rnd = random.Random(draw(st.integers(0, 2**32 - 1)))  # one draw, not one per separator
    return spec, noisy_text(format_spec(spec), rnd, comments)


# ------------------------------------------------------------------ outside documents

# Names and texts in documents: a pool (one draw) with sometimes arbitrary unicode; schema
# and model care about types, not about what the names say.
_NAME_POOL = ("generator", "LOAD_SWITCH", "OFF_BUTTON", "engine", "load", "temp_c", "x", "_",
              "ÄÖÜ", "with space", "", "a\"b", "0")
_ident = st.sampled_from(_NAME_POOL) | st.text(max_size=4)
_texts = st.sampled_from(_TRICKY) | st.text(max_size=6)
_floats = st.floats(allow_nan=False, allow_infinity=False)
_scalars = st.one_of(st.booleans(), _floats, _texts)
_state_maps = st.dictionaries(_ident, _scalars, max_size=3)


@st.composite
def plan_steps(draw: Draw, device: M.Device | None = None) -> P.PlanStep:
    targets = st.sampled_from([c.name for c in device.controls]) if device else _ident
    action = _pick(draw, ("move_to", "press", "toggle", "rotate", "verify", "wait"))
    if action in ("move_to", "press"):
        return P.PlanStep(action=action, target=draw(targets))
    if action == "toggle":
        return P.PlanStep(action=action, target=draw(targets), value=draw(_ident))
    if action == "rotate":
        value = draw(st.one_of(_ident, st.floats(-1e6, 1e6, allow_nan=False)))
        return P.PlanStep(action=action, target=draw(targets), value=value,
                          unit=draw(st.none() | st.sampled_from(UNITS)))
    if action == "verify":
        cond = X.to_text(draw(conditions(device))) if device else draw(_texts)
        return P.PlanStep(action=action, condition=cond)
    return P.PlanStep(action=action, seconds=draw(st.floats(0, 1e5, allow_nan=False)))


@st.composite
def plans(draw: Draw, device: M.Device | None = None) -> P.Plan:
    """A plan.json document; over `device`'s controls and conditions when given."""
    return P.Plan(device=device.name if device else draw(_ident),
                  initial_state=draw(_state_maps),
                  steps=draw(st.lists(plan_steps(device), max_size=4)))


@st.composite
def tasks(draw: Draw) -> P.Task:
    goal = draw(st.one_of(_state_maps, _texts))
    return P.Task(device=draw(_ident), initial_state=draw(_state_maps), goal=goal)


device_states = st.builds(P.DeviceState, state=_state_maps | st.dictionaries(
    _ident, st.none() | _scalars, max_size=3))
_confidence = st.floats(0, 1)
device_memories = st.builds(
    P.DeviceMemory, format=st.just("device-memory"),
    device=st.none() | _ident, mode=st.none() | _ident, control_states=_state_maps,
    parameters=_state_maps, last_action=st.none() | _texts,
    verification_status=st.none() | st.dictionaries(_ident, st.booleans(), max_size=3)
    | st.sampled_from(("verified", "failed")),
    confidence=_confidence | st.dictionaries(_ident, _confidence, max_size=3),
    timestamp=st.none() | st.floats(0, 2e9) | st.dictionaries(_ident, st.floats(0, 2e9),
                                                              max_size=3),
    now=st.none() | st.floats(0, 2e9),
)
sources = st.builds(P.Source, file=_texts,
                    lines=st.tuples(st.integers(1, 500), st.integers(1, 500)).map(sorted)
                    .map(tuple), quote=st.none() | _texts)
violations = st.builds(
    P.Violation, kind=st.sampled_from(("ltl", "safety", "fsm", "precondition", "parameter",
                                       "verify")),
    rule=_ident, step=st.integers(1, 50), message=_texts,
    state_before=st.dictionaries(_ident, st.none() | _scalars, max_size=3),
    formula=st.none() | _texts, source=st.none() | sources,
)


@st.composite
def check_reports(draw: Draw) -> P.CheckReport:
    """A report as `check --format json` writes it: violations sorted by step; an accepted
    verdict has none."""
    verdict = _pick(draw, ("accepted", "rejected"))
    found = draw(st.lists(violations, max_size=3)) if verdict == "rejected" else []
    return P.CheckReport(verdict=verdict, device=draw(_ident),
                         violations=sorted(found, key=lambda v: v.step))
