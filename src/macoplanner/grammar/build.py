"""Parse tree → IR: every node with the span of its source text.

The driver (`parser.py`) runs the grammar and recovers from errors; this module only builds
the typed IR from a tree, rule formulas included, so nothing downstream re-parses text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lark import Token, v_args

from macoplanner.grammar.build_decl import Declarations, unquote
from macoplanner.grammar.build_expr import At, ExprBuild
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf as L
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span


@dataclass
class DeviceBlock:
    """One `device NAME { ... }` block: a device may consist of several, in several files."""

    name: str
    span: Span
    name_span: Span
    items: list[Any] = field(default_factory=list)


class Build(Declarations, ExprBuild):
    """Bottom-up construction of IR nodes; every node gets the span of its subtree."""

    def _call(self, meta, primitive: str, target: Token | None = None,
              **kw) -> M.ActionCall:
        if target is not None:
            kw.update(target=str(target), spans={"target": self._tspan(target)})
        return M.ActionCall(primitive=primitive, span=self._span(meta), **kw)

    @v_args(meta=True)
    def prim_move_to(self, meta, c):
        return self._call(meta, "move_to", c[0])

    @v_args(meta=True)
    def prim_press(self, meta, c):
        return self._call(meta, "press", c[0])

    @v_args(meta=True)
    def prim_toggle(self, meta, c):
        return self._call(meta, "toggle", c[0],
                          value=X.Ref(name=str(c[1]), span=self._tspan(c[1])))

    @v_args(meta=True)
    def prim_rotate(self, meta, c):
        v = c[1]
        if isinstance(v, Token):
            v = X.Ref(name=str(v), span=self._tspan(v))
        return self._call(meta, "rotate", c[0], value=v)

    @v_args(meta=True)
    def prim_verify(self, meta, c):
        return self._call(meta, "verify", condition=c[0])

    @v_args(meta=True)
    def prim_wait(self, meta, c):
        return self._call(meta, "wait", seconds=c[0])

    # -- provenance
    @v_args(meta=True)
    def prov(self, meta, c):
        alias = str(c[0])
        ints = [x for x in c[1:] if x.type == "INT"]
        nums = [int(x) for x in ints]
        quoted = next((x for x in c[1:] if x.type == "STRING"), None)
        lines = (nums[0], nums[1] if len(nums) > 1 else nums[0])
        spans = {"manual": self._tspan(c[0]), "lines": self._tspan(ints[0]).model_copy(
            update={"end_line": ints[-1].end_line, "end_column": ints[-1].end_column})}
        if quoted is not None:
            spans["quote"] = self._tspan(quoted)
        # `file` is filled in by the loader, which knows the manual declarations.
        return M.Provenance(manual=alias, file="", lines=lines,
                            quote=quoted and unquote(str(quoted)), span=self._span(meta),
                            spans=spans)

    def _item(self, meta, cls, children, **kw):
        children, prov = self._split(list(children), M.Provenance)
        return cls(span=self._span(meta), provenance=prov, **kw), children

    # -- header
    @v_args(meta=True)
    def title(self, meta, c):
        return ("title", unquote(str(c[0])))

    @v_args(meta=True)
    def manual(self, meta, c):
        return M.Manual(alias=str(c[0]), path=unquote(str(c[1])), file="",
                        span=self._span(meta), spans={"alias": self._tspan(c[0])})

    @v_args(meta=True)
    def include(self, meta, c):
        return ("include", unquote(str(c[0])), self._span(meta))

    # -- action model
    @v_args(meta=True)
    def only_when(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return ("only", M.Requirement(condition=c[0], span=self._span(meta), provenance=prov))

    @v_args(meta=True)
    def requires(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        msg = unquote(str(c[1])) if len(c) > 1 else None
        return M.Requirement(condition=c[0], message=msg, span=self._span(meta), provenance=prov)

    def effect_op(self, c):
        return str(c[0])

    @v_args(meta=True)
    def effect(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.Effect(var=str(c[0]), op=c[1], value=self._operand(c[2]),
                        when=c[3] if len(c) > 3 else None, span=self._span(meta),
                        provenance=prov, spans={"var": self._tspan(c[0])})

    @v_args(meta=True)
    def action(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.ActionRule(
            pattern=c[0],
            requires=tuple(x for x in c[1:] if isinstance(x, M.Requirement)),
            effects=tuple(x for x in c[1:] if isinstance(x, M.Effect)),
            only_when=tuple(x[1] for x in c[1:] if isinstance(x, tuple) and x[0] == "only"),
            span=self._span(meta), provenance=prov,
        )

    @v_args(meta=True)
    def auto(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.AutoTransition(name=str(c[0]), when=c[1], effects=tuple(c[2:]),
                                span=self._span(meta), provenance=prov,
                                spans=self._named(c[0]))

    # -- modes, FSMs
    @v_args(meta=True)
    def mode(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.Mode(name=str(c[0]), predicate=c[1], span=self._span(meta), provenance=prov,
                      spans=self._named(c[0]))

    def fsm_initial(self, c):
        return At(str(c[0]), self._tspan(c[0]))

    def auto_trigger(self, c):
        return "auto"

    @v_args(meta=True)
    def transition(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        names = [x for x in c if isinstance(x, Token)]
        rest = [x for x in c if not isinstance(x, Token)]
        trigger = rest[0]
        guard = rest[1] if len(rest) > 1 else None
        return M.FsmTransition(sources=tuple(str(x) for x in names[:-1]), target=str(names[-1]),
                               trigger=None if trigger == "auto" else trigger, guard=guard,
                               span=self._span(meta), provenance=prov,
                               spans={**self._listed("sources", names[:-1]),
                                      "target": self._tspan(names[-1])})

    @v_args(meta=True)
    def fsm(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        initial = next((x for x in c[1:] if isinstance(x, At)), None)
        spans = self._named(c[0])
        if initial is not None and initial.span is not None:
            spans["initial"] = initial.span
        return M.Fsm(name=str(c[0]), initial=initial and initial.value,
                     transitions=tuple(x for x in c[1:] if isinstance(x, M.FsmTransition)),
                     span=self._span(meta), provenance=prov, spans=spans)

    # -- procedures
    @v_args(meta=True)
    def proc_pre(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return ("pre", c[0], self._span(meta), prov)

    @v_args(meta=True)
    def proc_post(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return ("post", c[0], self._span(meta), prov)

    def step_when(self, c):
        return ("when", c[0])

    def step_pre(self, c):
        return ("pre", c[0])

    def step_post(self, c):
        return ("post", c[0])

    def branch_abort(self, c):
        return At(M.Branch(kind="abort"), None)

    def branch_goto(self, c):
        return At(M.Branch(kind="goto", step=int(c[0])), self._tspan(c[0]))

    def branch_run(self, c):
        return At(M.Branch(kind="run", procedure=str(c[0])), self._tspan(c[0]))

    def step_guard(self, c):
        return ("guard", M.Guard(condition=c[0], branch=c[1].value), c[1].span)

    def step_retry(self, c):
        return ("retry", int(c[0]), c[1] if len(c) > 1 else None)

    @v_args(meta=True)
    def step(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        kw: dict[str, Any] = {"index": int(c[0]), "action": c[1]}
        spans = {"index": self._tspan(c[0])}
        for clause in c[2:]:
            if clause[0] == "retry":
                kw["retry"], kw["retry_every"] = clause[1], clause[2]
            else:
                kw[clause[0]] = clause[1]
            if clause[0] == "guard" and clause[2] is not None:
                spans["branch"] = clause[2]
        return M.ProcStep(span=self._span(meta), provenance=prov, spans=spans, **kw)

    @v_args(meta=True)
    def procedure(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        kw: dict[str, Any] = {"name": str(c[0]), "title": unquote(str(c[1]))}
        steps = []
        for part in c[2:]:
            if isinstance(part, M.ProcStep):
                steps.append(part)
            else:
                tag, e, span, p = part
                kw[tag], kw[f"{tag}_span"], kw[f"{tag}_provenance"] = e, span, p
        return M.Procedure(steps=tuple(steps), span=self._span(meta), provenance=prov,
                           spans=self._named(c[0]), **kw)

    # -- S, P, G
    @v_args(meta=True)
    def safety(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.SafetyClause(name=str(c[0]), trigger=c[1], forbid=tuple(c[2:]),
                              span=self._span(meta), provenance=prov, spans=self._named(c[0]))

    @v_args(meta=True)
    def relation(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        return M.Relation(source=str(c[0]), relation=str(c[1]), target=str(c[2]),
                          span=self._span(meta), provenance=prov,
                          spans={k: self._tspan(t) for k, t in
                                 zip(("source", "relation", "target"), c, strict=False)})

    # -- rules: each template's formula is built here, as a tree, next to its arguments
    duration = ExprBuild.quantity  # `within N s`: a quantity whose unit is required

    def _rule(self, meta, c, template, args, formula, within=None):
        c, prov = self._split(list(c), M.Provenance)
        return M.Rule(name=str(c[0]), template=template, formula=formula, args=tuple(args),
                      within=within, span=self._span(meta), provenance=prov,
                      spans=self._named(c[0]))

    @v_args(meta=True)
    def rule_ltl(self, meta, c):
        return self._rule(meta, c, "ltl", (), c[1])

    def _template(self, meta, c, template, args, within=None):
        formula = L.template_formula(template, args, self._lspan(meta))
        return self._rule(meta, c, template, args, formula, within)

    @v_args(meta=True)
    def rule_invariant(self, meta, c):
        return self._template(meta, c, "invariant", (c[1],))

    @v_args(meta=True)
    def rule_forbid(self, meta, c):
        return self._template(meta, c, "forbid", (c[1], c[2]))

    @v_args(meta=True)
    def rule_precedence(self, meta, c):
        return self._template(meta, c, "precedence", (c[1], c[2]))

    @v_args(meta=True)
    def rule_precedence_first(self, meta, c):
        return self._template(meta, c, "precedence_first", (c[1], c[2]))

    @v_args(meta=True)
    def rule_response(self, meta, c):
        return self._template(meta, c, "response", (c[1], c[2]))

    @v_args(meta=True)
    def rule_response_within(self, meta, c):
        return self._template(meta, c, "response_within", (c[1], c[3]), within=c[2])

    @v_args(meta=True)
    def rule_next(self, meta, c):
        return self._template(meta, c, "next", (c[1], c[2]))

    @v_args(meta=True)
    def rule_absence(self, meta, c):
        return self._template(meta, c, "absence", (c[1], c[2]))

    # -- tests
    def assignment(self, c):
        return (c[0], c[1])

    def given(self, c):
        """Later assignments to a name win, its span with it."""
        return ("given", {str(k): v for k, v in c},
                {f"given.{k}": self._tspan(k) for k, _ in c})

    def test_steps(self, c):
        return ("steps", tuple(c), {})

    def test_run(self, c):
        return ("run", str(c[0]), {"run": self._tspan(c[0])})

    @v_args(meta=True)
    def expected_violation(self, meta, c):
        return M.ExpectedViolation(rule=str(c[0]), step=int(c[1]), span=self._span(meta),
                                   spans={"rule": self._tspan(c[0]), "step": self._tspan(c[1])})

    def expect_accepted(self, c):
        return ("expect", "accepted", ())

    def expect_rejected(self, c):
        return ("expect", "rejected", tuple(c))

    @v_args(meta=True)
    def test(self, meta, c):
        kw: dict[str, Any] = {"name": str(c[0])}
        spans = self._named(c[0])
        for part in c[1:]:
            if part[0] == "expect":
                kw["expect"], kw["expected"] = part[1], part[2]
            else:
                kw[part[0]] = part[1]
                spans.update(part[2])
        return M.SpecTest(span=self._span(meta), spans=spans, **kw)

    # -- device and file
    @v_args(meta=True)
    def device(self, meta, c):
        return DeviceBlock(name=str(c[0]), span=self._span(meta), name_span=self._tspan(c[0]),
                           items=list(c[1:]))

    def start(self, c):
        return list(c)
