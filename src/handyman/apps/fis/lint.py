"""The FIS lint (legal but probably wrong) and the summary ``handyman fis check`` prints."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ...core.fuzzy.system import FIS, Variable

__all__ = ["EMPTY", "findings", "summary"]

EMPTY = "''"  # how an empty method name is shown (as written in the file)


def findings(fis: FIS) -> list[str]:
    """Things that are legal but probably wrong: unused inputs/sets, no rules, duplicates."""
    out: list[str] = []
    if not fis.rules:
        out.append("the FIS has no rules: every output is always mid-range")
    for kind, variables, column in (
        ("input", fis.inputs, lambda r: r.antecedent),
        ("output", fis.outputs, lambda r: r.consequent),
    ):
        for i, var in enumerate(variables):
            used = {abs(column(rule)[i]) for rule in fis.rules} - {0}
            if fis.rules and not used:
                out.append(f"{kind} {var.name!r} is used by no rule")
                continue
            for k, mf in enumerate(var.mfs, start=1):
                if fis.rules and k not in used:
                    out.append(f"{kind} {var.name!r} MF {mf.name!r} is used by no rule")
    seen: dict[tuple[object, ...], int] = {}
    for i, rule in enumerate(fis.rules, start=1):
        key = (rule.antecedent, rule.consequent, rule.weight, rule.connection)
        if key in seen:
            out.append(f"rule {i} repeats rule {seen[key]}")
        else:
            seen[key] = i
    return out


def _describe(var: Variable) -> str:
    lo, hi = var.range
    sets = ", ".join(f"{mf.name} ({mf.type})" for mf in var.mfs) or "no MFs"
    return f"{var.name!r} [{lo:g} {hi:g}]: {sets}"


def summary(fis: FIS, source: str) -> list[str]:
    """The lines ``handyman fis check`` prints for a valid ``fis`` read from ``source``:
    layout, methods, variables with their sets, rules and the :func:`findings`."""
    layout = f"Version={fis.version}" if fis.version else "old format, no Version line"
    n_or = sum(1 for r in fis.rules if r.connection == 2)
    methods = zip(
        ("and", "or", "imp", "agg", "defuzz"),
        (fis.and_method, fis.or_method, fis.imp_method, fis.agg_method, fis.defuzz_method),
        strict=True,
    )
    lines = [
        f"{source}: valid {fis.type} FIS {fis.name!r} ({layout})",
        "methods: " + " ".join(f"{key}={value or EMPTY}" for key, value in methods),
    ]
    lines += [f"input {i}: {_describe(v)}" for i, v in enumerate(fis.inputs, start=1)]
    lines += [f"output {i}: {_describe(v)}" for i, v in enumerate(fis.outputs, start=1)]
    lines.append(f"rules: {len(fis.rules)} ({len(fis.rules) - n_or} AND, {n_or} OR)")
    lines += [f"warning: {w}" for w in findings(fis)] or ["warnings: none"]
    return lines
