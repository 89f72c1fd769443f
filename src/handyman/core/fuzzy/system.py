"""The FIS data model: variables, membership functions, rules and the system.

These are frozen dataclasses that mirror MATLAB's ``.fis`` fields one to one, so a FIS
read from a file, built in code or generated from the gesture library is the same kind
of value. Construction validates everything a ``.fis`` reader would reject (parameter
counts and order, rule indices, method names); problems raise
:class:`~handyman.errors.FisFormatError`.

Evaluation lives in :mod:`handyman.core.fuzzy.engine`; :meth:`FIS.evaluate` is a shortcut.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from ...errors import FisFormatError
from .membership import PARAM_COUNTS, check_params

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from .engine import Engine, Explanation
    from .pool import PoolMap

__all__ = [
    "AGG_METHODS",
    "AND_METHODS",
    "DEFUZZ_METHODS",
    "FIS",
    "IMP_METHODS",
    "OR_METHODS",
    "MembershipFunction",
    "Rule",
    "Variable",
]

AND_METHODS = ("min", "prod")
OR_METHODS = ("max", "probor")
IMP_METHODS = ("min", "prod")
AGG_METHODS = ("max", "probor", "sum")
DEFUZZ_METHODS = {
    "mamdani": ("centroid", "bisector", "mom", "lom", "som"),
    "sugeno": ("wtaver", "wtsum"),
}


@dataclass(frozen=True)
class MembershipFunction:
    """One fuzzy set: a label, a MATLAB MF type name and its parameters in MATLAB order."""

    name: str
    type: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", tuple(float(p) for p in self.params))
        if not self.name:
            raise FisFormatError("membership function has an empty name")
        if self.type in ("constant", "linear"):
            return  # Sugeno outputs: counts depend on the number of inputs (checked by FIS).
        if self.type not in PARAM_COUNTS:
            known = ", ".join(sorted([*PARAM_COUNTS, "constant", "linear"]))
            raise FisFormatError(
                f"MF {self.name!r}: unknown membership function type {self.type!r} (known: {known})"
            )
        n = PARAM_COUNTS[self.type]
        if len(self.params) != n:
            raise FisFormatError(
                f"MF {self.name!r}: {self.type} takes {n} parameters, got {len(self.params)}"
            )
        problem = check_params(self.type, self.params)
        if problem:
            raise FisFormatError(f"MF {self.name!r}: {problem}")

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        """Membership degree of ``x`` (any shape)."""
        from .membership import evaluate_mf

        return evaluate_mf(self.type, self.params, x)


@dataclass(frozen=True)
class Variable:
    """An input or output variable: name, range ``(lo, hi)`` and its fuzzy sets."""

    name: str
    range: tuple[float, float]
    mfs: tuple[MembershipFunction, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "range", (float(self.range[0]), float(self.range[1])))
        object.__setattr__(self, "mfs", tuple(self.mfs))
        if not self.name:
            raise FisFormatError("variable has an empty name")
        lo, hi = self.range
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
            raise FisFormatError(f"variable {self.name!r}: range must be [lo hi] with lo < hi")
        labels = [m.name for m in self.mfs]
        dup = {lbl for lbl in labels if labels.count(lbl) > 1}
        if dup:
            raise FisFormatError(f"variable {self.name!r}: duplicate MF names {sorted(dup)}")

    def mf_index(self, label: str) -> int:
        """1-based index of the MF named ``label`` (the code used in rules)."""
        for i, mf in enumerate(self.mfs, start=1):
            if mf.name == label:
                return i
        raise KeyError(
            f"variable {self.name!r} has no MF {label!r} (has {[m.name for m in self.mfs]})"
        )


@dataclass(frozen=True)
class Rule:
    """One rule, in MATLAB's coded form.

    Attributes:
        antecedent: one code per input: ``k > 0`` is "is MF k" (1-based), ``-k`` is
            "is not MF k", ``0`` is don't-care.
        consequent: one code per output, same convention (0 = rule does not touch it).
        weight: in [0, 1], applied to the firing strength before implication.
        connection: 1 = AND, 2 = OR.
    """

    antecedent: tuple[int, ...]
    consequent: tuple[int, ...]
    weight: float = 1.0
    connection: Literal[1, 2] = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "antecedent", tuple(int(a) for a in self.antecedent))
        object.__setattr__(self, "consequent", tuple(int(c) for c in self.consequent))
        object.__setattr__(self, "weight", float(self.weight))
        if not (0.0 <= self.weight <= 1.0):
            raise FisFormatError(f"rule weight must be in [0, 1], got {self.weight:g}")
        if self.connection not in (1, 2):
            raise FisFormatError(
                f"rule connection must be 1 (AND) or 2 (OR), got {self.connection!r}"
            )
        if not any(self.antecedent):
            raise FisFormatError("rule has no premise: every antecedent code is 0")


@dataclass(frozen=True)
class FIS:
    """A complete fuzzy inference system (Mamdani or Sugeno), as in a ``.fis`` file.

    Build one in code::

        from handyman.core.fuzzy import FIS, Variable, MembershipFunction as MF, Rule
        fis = FIS(
            name="tipper",
            inputs=(Variable("service", (0, 10), (MF("poor", "gaussmf", (1.5, 0)), ...)), ...),
            outputs=(Variable("tip", (0, 30), (MF("cheap", "trimf", (0, 5, 10)), ...)),),
            rules=(Rule((1, 1), (1,), 1.0, 2), ...),
        )
        fis.evaluate([[2, 1]])  # -> array([[7.0169...]])

    An empty method name (``""``) is legal as long as no rule needs that method,
    as in MATLAB.
    """

    name: str
    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    rules: tuple[Rule, ...] = ()
    type: Literal["mamdani", "sugeno"] = "mamdani"
    and_method: str = "min"
    or_method: str = "max"
    imp_method: str = "min"
    agg_method: str = "max"
    defuzz_method: str = "centroid"
    version: str = "2.0"
    _engine_cache: dict[tuple[int, str, PoolMap | None], Engine] = field(
        default_factory=dict, init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        for attr in ("inputs", "outputs", "rules"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        self._validate()

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        if self.type not in DEFUZZ_METHODS:
            raise FisFormatError(f"Type must be 'mamdani' or 'sugeno', got {self.type!r}")
        if not self.inputs:
            raise FisFormatError("a FIS needs at least one input")
        if not self.outputs:
            raise FisFormatError("a FIS needs at least one output")
        uses_and = any(
            r.connection == 1 and sum(1 for a in r.antecedent if a) > 1 for r in self.rules
        )
        uses_or = any(
            r.connection == 2 and sum(1 for a in r.antecedent if a) > 1 for r in self.rules
        )
        self._check_method("AndMethod", self.and_method, AND_METHODS, uses_and)
        self._check_method("OrMethod", self.or_method, OR_METHODS, uses_or)
        mamdani = self.type == "mamdani"
        has_rules = bool(self.rules)
        self._check_method("ImpMethod", self.imp_method, IMP_METHODS, mamdani and has_rules)
        self._check_method("AggMethod", self.agg_method, AGG_METHODS, mamdani and has_rules)
        if self.defuzz_method not in DEFUZZ_METHODS[self.type]:
            raise FisFormatError(
                f"DefuzzMethod {self.defuzz_method!r} is not valid for a {self.type} FIS "
                f"(valid: {', '.join(DEFUZZ_METHODS[self.type])})"
            )
        # Rules refer to variables by index, so an input and an output may share a name
        # (MATLAB allows it); two inputs, or two outputs, may not: a name picks one.
        for kind, variables in (("input", self.inputs), ("output", self.outputs)):
            names = [v.name for v in variables]
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise FisFormatError(
                    f"duplicate {kind} names {dup}: two {kind}s cannot share a name "
                    "(an input and an output can)"
                )
        for out in self.outputs:
            for mf in out.mfs:
                if mamdani and mf.type in ("constant", "linear"):
                    raise FisFormatError(
                        f"output {out.name!r} MF {mf.name!r}: {mf.type} is a Sugeno output "
                        "type; a Mamdani output needs a membership function"
                    )
                if not mamdani:
                    self._check_sugeno_mf(out, mf)
        for var in self.inputs:
            for mf in var.mfs:
                if mf.type in ("constant", "linear"):
                    raise FisFormatError(
                        f"input {var.name!r} MF {mf.name!r}: {mf.type} is only valid for "
                        "Sugeno outputs"
                    )
        for i, rule in enumerate(self.rules, start=1):
            self._check_rule(i, rule)

    @staticmethod
    def _check_method(key: str, value: str, legal: Sequence[str], needed: bool) -> None:
        if value == "" and not needed:
            return
        if value not in legal:
            raise FisFormatError(f"{key} {value!r} is not supported (valid: {', '.join(legal)})")

    def _check_sugeno_mf(self, out: Variable, mf: MembershipFunction) -> None:
        if mf.type == "constant":
            want = 1
        elif mf.type == "linear":
            want = len(self.inputs) + 1
        else:
            raise FisFormatError(
                f"output {out.name!r} MF {mf.name!r}: a Sugeno output MF must be "
                f"'constant' or 'linear', got {mf.type!r}"
            )
        if len(mf.params) != want:
            raise FisFormatError(
                f"output {out.name!r} MF {mf.name!r}: {mf.type} takes {want} parameters "
                f"here, got {len(mf.params)}"
            )

    def _check_rule(self, i: int, rule: Rule) -> None:
        m, n = len(self.inputs), len(self.outputs)
        if len(rule.antecedent) != m or len(rule.consequent) != n:
            raise FisFormatError(
                f"rule {i}: expected {m} antecedent and {n} consequent codes, got "
                f"{len(rule.antecedent)} and {len(rule.consequent)}"
            )
        for code, var in zip(rule.antecedent, self.inputs, strict=True):
            if abs(code) > len(var.mfs):
                raise FisFormatError(
                    f"rule {i}: input {var.name!r} has {len(var.mfs)} MFs, rule names MF {code}"
                )
        for code, var in zip(rule.consequent, self.outputs, strict=True):
            if abs(code) > len(var.mfs):
                raise FisFormatError(
                    f"rule {i}: output {var.name!r} has {len(var.mfs)} MFs, rule names MF {code}"
                )
            if code < 0 and self.type == "sugeno":
                raise FisFormatError(f"rule {i}: a Sugeno consequent cannot be negated (NOT)")

    # ------------------------------------------------------------------ evaluation
    def engine(
        self, points: int = 101, *, backend: str = "auto", pool_map: PoolMap | None = None
    ) -> Engine:
        """The compiled evaluator for this system on a ``points``-sample output grid, one
        per ``(points, backend, pool_map)`` (see :class:`~handyman.core.fuzzy.engine.Engine`
        for the two settings)."""
        key = (points, backend, pool_map)
        eng = self._engine_cache.get(key)
        if eng is None:
            from .engine import Engine

            eng = Engine(self, points=points, backend=backend, pool_map=pool_map)
            self._engine_cache[key] = eng
        return eng

    def evaluate(self, X: ArrayLike, *, points: int = 101, **kwargs: Any) -> NDArray[np.float64]:
        """Evaluate like MATLAB ``evalfis``. ``X``: (n_frames, n_inputs) or (n_inputs,).

        Returns (n_frames, n_outputs), or (n_outputs,) for a 1-D ``X``. See
        :meth:`handyman.core.fuzzy.engine.Engine.evaluate` for the keyword options
        (no-rule-fired and out-of-range handling).
        """
        return self.engine(points).evaluate(X, **kwargs)

    def explain(self, x: ArrayLike, *, points: int = 101) -> Explanation:
        """Every rule's firing strength and each output's aggregated set for one frame."""
        return self.engine(points).explain(x)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs, in order."""
        return tuple(v.name for v in self.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the outputs, in order."""
        return tuple(v.name for v in self.outputs)
