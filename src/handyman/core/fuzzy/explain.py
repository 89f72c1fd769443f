"""The explanation of one frame: what :meth:`Engine.explain
<handyman.core.fuzzy.engine.Engine.explain>` returns.

:func:`explain` traces a frame through the numpy path (the same numbers as
:meth:`~handyman.core.fuzzy.engine.Engine.evaluate`): every MF degree, every rule's terms
and strength with the term that decided it, the aggregated sets and the crisp outputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from . import numpy_path
from .tables import Array, Tables

if TYPE_CHECKING:
    from .system import FIS, Rule

__all__ = ["Explanation", "RuleTrace", "explain"]


def _term_label(var_name: str, mf_name: str, code: int) -> str:
    return f"{var_name} is {'not ' if code < 0 else ''}{mf_name}"


def _rule_text(fis: FIS, rule: Rule) -> str:
    """Readable rule, e.g. ``if service is poor or food is rancid then tip is cheap``."""
    ants = [
        _term_label(v.name, v.mfs[abs(c) - 1].name, c)
        for c, v in zip(rule.antecedent, fis.inputs, strict=True)
        if c != 0
    ]
    cons = [
        _term_label(v.name, v.mfs[abs(c) - 1].name, c)
        for c, v in zip(rule.consequent, fis.outputs, strict=True)
        if c != 0
    ]
    joiner = " and " if rule.connection == 1 else " or "
    return f"if {joiner.join(ants)} then {', '.join(cons) if cons else '(no output)'}"


@dataclass(frozen=True, eq=False)
class RuleTrace:
    """How one rule fired for one frame.

    Attributes:
        number: 1-based rule number, as in the ``[Rules]`` section.
        text: the rule in words.
        weight: the rule weight.
        connection: ``"and"`` or ``"or"``.
        terms: per input, the antecedent degree after NOT, or None for don't-care.
        term_labels: per input, ``"input is [not] set"``, or None for don't-care.
        strength: the firing strength, weight included.
        limiting_input: 0-based index of the input whose term decided the strength: the
            smallest term of an AND rule, the largest of an OR rule (first on ties).
    """

    number: int
    text: str
    weight: float
    connection: Literal["and", "or"]
    terms: tuple[float | None, ...]
    term_labels: tuple[str | None, ...]
    strength: float
    limiting_input: int

    @property
    def limiting_term(self) -> str:
        """Label of the deciding term, e.g. ``"food is rancid"``."""
        return self.term_labels[self.limiting_input] or ""


@dataclass(frozen=True, eq=False)
class Explanation:
    """Everything the engine computed for one frame (see :meth:`Engine.explain`).

    Attributes:
        input_names: names of the inputs.
        input_values: the raw input values (used unclipped).
        input_in_range: per input, whether the value lies inside the variable's range.
        mf_names: per input, the names of its MFs.
        mf_degrees: per input, the degree of every MF at the input value.
        rules: one :class:`RuleTrace` per rule, in rule order.
        output_names: names of the outputs.
        grids: per output, the sample grid (points,); empty (0,) for Sugeno.
        aggregated: per output, the aggregated fuzzy set on the grid (points,); empty for
            Sugeno.
        outputs: per output, the crisp value (what :meth:`Engine.evaluate` returns).
        no_rule_fired: per output, True if it was set to mid-range because no rule fired
            or its aggregated set was empty.
    """

    input_names: tuple[str, ...]
    input_values: tuple[float, ...]
    input_in_range: tuple[bool, ...]
    mf_names: tuple[tuple[str, ...], ...]
    mf_degrees: tuple[tuple[float, ...], ...]
    rules: tuple[RuleTrace, ...]
    output_names: tuple[str, ...]
    grids: tuple[Array, ...]
    aggregated: tuple[Array, ...]
    outputs: tuple[float, ...]
    no_rule_fired: tuple[bool, ...]

    def degree(self, input_name: str, mf_name: str) -> float:
        """Degree of MF ``mf_name`` of input ``input_name``."""
        i = self.input_names.index(input_name)
        return self.mf_degrees[i][self.mf_names[i].index(mf_name)]

    def ranked(self) -> list[RuleTrace]:
        """Rules sorted by firing strength, strongest first (rule order on ties)."""
        return sorted(self.rules, key=lambda r: (-r.strength, r.number))

    def format(self, top: int | None = 10, *, digits: int = 4) -> str:
        """A readable text report.

        Args:
            top: how many rules to list, strongest first; None lists all.
            digits: significant digits of degrees and strengths (crisp outputs get this
                many decimals).
        """
        lines = ["inputs:"]
        wi = max((len(n) for n in self.input_names), default=0)
        for i, name in enumerate(self.input_names):
            degs = "  ".join(
                f"{m}={d:.{digits}g}"
                for m, d in zip(self.mf_names[i], self.mf_degrees[i], strict=True)
            )
            note = "" if self.input_in_range[i] else "  (outside its range, used unclipped)"
            lines.append(f"  {name:<{wi}} = {self.input_values[i]:<12.6g} {degs}{note}")
        ranked = self.ranked()
        shown = ranked if top is None else ranked[: max(top, 0)]
        fired = sum(1 for r in self.rules if r.strength > 0)
        lines.append(
            f"rules: {fired} of {len(self.rules)} fired; {len(shown)} shown, strongest first:"
        )
        if shown:
            limits = [
                f"{r.limiting_term} ({r.terms[r.limiting_input] or 0.0:.{digits}g})" for r in shown
            ]
            wl = max(len("limited by"), *(len(s) for s in limits))
            lines.append(
                f"  {'#':>4}  {'strength':>{digits + 6}}  weight  {'limited by':<{wl}}  rule"
            )
            for r, lim in zip(shown, limits, strict=True):
                lines.append(
                    f"  {r.number:>4}  {r.strength:>{digits + 6}.{digits}g}  "
                    f"{r.weight:<6.3g}  {lim:<{wl}}  {r.text}"
                )
        lines.append("outputs:")
        wo = max((len(n) for n in self.output_names), default=0)
        for o, name in enumerate(self.output_names):
            note = "  (no rule fired: mid-range)" if self.no_rule_fired[o] else ""
            lines.append(f"  {name:<{wo}} = {self.outputs[o]:.{digits}f}{note}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


def explain(t: Tables, F: Array) -> Explanation:
    """Trace one checked, finite frame ``F`` (1, n_inputs) of the system of ``t``."""
    fis = t.fis
    MU = numpy_path.fuzzify(t, F)  # (1, M)
    f = numpy_path.strengths(t, MU)[0]  # (R,)
    out, flags, A, _ = numpy_path.evaluate(t, F, keep_sets=True)
    mu = MU[0]
    traces = []
    for r, rule in enumerate(fis.rules):
        terms: list[float | None] = []
        labels: list[str | None] = []
        for i, c in enumerate(rule.antecedent):
            if c == 0:
                terms.append(None)
                labels.append(None)
                continue
            m = int(t.in_off[i]) + abs(c) - 1
            terms.append(float(1.0 - mu[m] if c < 0 else mu[m]))
            var = fis.inputs[i]
            labels.append(_term_label(var.name, var.mfs[abs(c) - 1].name, c))
        present = [(v, i) for i, v in enumerate(terms) if v is not None]
        pick = min if rule.connection == 1 else max
        limiting = pick(present, key=lambda ti: ti[0])[1]
        traces.append(
            RuleTrace(
                number=r + 1,
                text=_rule_text(fis, rule),
                weight=rule.weight,
                connection="and" if rule.connection == 1 else "or",
                terms=tuple(terms),
                term_labels=tuple(labels),
                strength=float(f[r]),
                limiting_input=limiting,
            )
        )
    x0 = F[0]
    return Explanation(
        input_names=fis.input_names,
        input_values=tuple(float(v) for v in x0),
        input_in_range=tuple(
            bool(lo <= v <= hi) for v, lo, hi in zip(x0, t.in_lo, t.in_hi, strict=True)
        ),
        mf_names=tuple(tuple(m.name for m in v.mfs) for v in fis.inputs),
        mf_degrees=tuple(
            tuple(float(d) for d in mu[t.in_off[i] : t.in_off[i + 1]]) for i in range(t.n_inputs)
        ),
        rules=tuple(traces),
        output_names=fis.output_names,
        grids=tuple(g.copy() for g in t.grids),
        aggregated=tuple(a[:, 0].copy() for a in A),
        outputs=tuple(float(v) for v in out[0]),
        no_rule_fired=tuple(bool(v) for v in flags[0]),
    )
