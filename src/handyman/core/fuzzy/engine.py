"""MATLAB ``evalfis``-compatible evaluation of a :class:`~handyman.core.fuzzy.system.FIS`.

The semantics are those of MathWorks' Fuzzy Logic Toolbox (legacy ``fis.c`` and the
``evalfis`` documentation; see ``docs/fuzzy-engine.md``):

* inputs are **not** clipped to their ranges (out-of-range values only warn);
* per-rule AND (min | prod) or OR (max | probor), folded left in input order;
  don't-care terms are skipped, ``-k`` means NOT (1 - mu); the rule weight multiplies
  the firing strength before implication;
* Mamdani: implication min | prod, aggregation max | sum | probor on the output grid
  ``numpy.linspace(lo, hi, points)`` (default 101 points), defuzzification centroid
  (discrete weighted mean), bisector, mom, som, lom (som/lom pick the maximiser smallest /
  largest in *absolute value*);
* Sugeno: constant or linear outputs (of the raw inputs), wtaver | wtsum; a consequent of
  0 gives z = 0 but its strength stays in the wtaver denominator;
* when no rule fires (or an output's aggregated set is empty) the output is the mid-range
  ``(lo + hi) / 2`` and a :class:`~handyman.errors.NoRuleFiredWarning` is issued.

Two implementations compute the same numbers in the same floating-point order: a
pure-numpy path (always available) and a compiled numba kernel for Mamdani systems
(extra ``fast``; see ``_kernel.py`` and ``docs/performance.md``). The kernel is chosen
automatically when numba is importable; set ``HANDYMAN_ENGINE=numpy`` or ``=numba`` to
force one, or pass ``backend=`` to :class:`Engine`.
"""

from __future__ import annotations

import math
import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import (
    FisError,
    HandymanError,
    InputRangeWarning,
    NoRuleFiredError,
    NoRuleFiredWarning,
)
from .membership import evaluate_mf

if TYPE_CHECKING:
    from .system import FIS, Rule

__all__ = ["BACKEND_ENV", "Engine", "Explanation", "RuleTrace"]

Array = NDArray[np.float64]
Policy = Literal["warn", "ignore", "error"]

#: Environment variable that forces an evaluation path: ``numpy``, ``numba`` or ``auto``.
BACKEND_ENV = "HANDYMAN_ENGINE"

_POLICIES = ("warn", "ignore", "error")
_FLAG_NO_RULE = 1  # kept equal to _kernel.FLAG_NO_RULE
_FLAG_EMPTY_SET = 2  # kept equal to _kernel.FLAG_EMPTY_SET
_SERIAL_MAX = 512  # batches up to this many frames run on the calling thread
_CHUNK = 512  # frames per numpy pass: keeps the (rules x frames) temporaries in cache
_KERNEL_MF = {"trimf": 0, "trapmf": 1}  # MF types the numba kernel evaluates itself
_DEFUZZ_CODES = {"centroid": 0, "bisector": 1, "mom": 2, "som": 3, "lom": 4}
_AGG_CODES = {"max": 0, "sum": 1, "probor": 2}

_kernel_module: ModuleType | None = None
_kernel_tried = False


def _load_kernel() -> ModuleType | None:
    """Import the numba kernels once; None when numba is not installed."""
    global _kernel_module, _kernel_tried
    if not _kernel_tried:
        _kernel_tried = True
        try:
            from . import _kernel
        except ImportError:
            _kernel_module = None
        else:
            _kernel_module = _kernel
    return _kernel_module


def _workers() -> int:
    """Threads for batches: the CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


_pool_executor: ThreadPoolExecutor | None = None
_pool_pid = -1


def _pool() -> ThreadPoolExecutor:
    """Helper threads for batches, made on first use (and again in a forked child)."""
    global _pool_executor, _pool_pid
    if _pool_executor is None or _pool_pid != os.getpid():
        _pool_executor = ThreadPoolExecutor(
            max(1, _workers() - 1), thread_name_prefix="handyman-fis"
        )
        _pool_pid = os.getpid()
    return _pool_executor


def _select_backend(requested: str | None) -> str:
    source = "backend=" if requested is not None else f"{BACKEND_ENV}="
    choice = requested if requested is not None else os.environ.get(BACKEND_ENV, "auto")
    choice = choice.strip().lower() or "auto"
    if choice not in ("auto", "numpy", "numba"):
        raise HandymanError(f"{source}{choice!r} is not one of 'auto', 'numpy', 'numba'")
    if choice == "numpy":
        return "numpy"
    if _load_kernel() is None:
        if choice == "numba":
            raise HandymanError(
                f"{source}'numba' needs numba; install it with: pip install 'handyman[fast]'"
            )
        return "numpy"
    return "numba"


def _check_policy(name: str, value: str) -> None:
    if value not in _POLICIES:
        raise ValueError(f"{name} must be one of {_POLICIES}, got {value!r}")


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


class Engine:
    """A compiled evaluator for one FIS and one output-grid size.

    Build it with :meth:`FIS.engine` (cached per ``points``) or directly. Construction
    precomputes the MF tables, the rule index arrays and every output set on the grid.

    Args:
        fis: the system to evaluate.
        points: number of output grid points (MATLAB ``NumSamplePoints``, default 101);
            ignored by Sugeno systems.
        backend: ``"numba"``, ``"numpy"`` or ``"auto"``; None reads ``HANDYMAN_ENGINE``
            (default ``auto``: numba when importable). Sugeno systems always use numpy.

    Attributes:
        fis: the system.
        points: the grid size.
        backend: the path :meth:`evaluate` uses, ``"numba"`` or ``"numpy"``.
        grids: per output, the grid ``numpy.linspace(lo, hi, points)`` (Mamdani only).
    """

    def __init__(self, fis: FIS, points: int = 101, *, backend: str | None = None) -> None:
        if isinstance(points, bool) or int(points) != points or points < 2:
            raise FisError(f"points must be an integer >= 2, got {points!r}")
        self.fis = fis
        self.points = int(points)
        self.n_inputs = len(fis.inputs)
        self.n_outputs = len(fis.outputs)
        self.n_rules = len(fis.rules)
        self._mamdani = fis.type == "mamdani"
        chosen = _select_backend(backend)
        self.backend = chosen if self._mamdani else "numpy"
        self._build_inputs()
        self._build_rules()
        if self._mamdani:
            self._build_mamdani_outputs()
        else:
            self._build_sugeno_outputs()
        self._kernel = _load_kernel() if self.backend == "numba" else None
        self._kargs: tuple[NDArray[np.generic], ...] = ()
        if self._kernel is not None:
            self._kargs = self._numba_args()  # (hdr, ib, fb, ub)

    def __repr__(self) -> str:
        return (
            f"Engine({self.fis.name!r}: {self.fis.type}, {self.n_inputs} inputs, "
            f"{self.n_outputs} outputs, {self.n_rules} rules, points={self.points}, "
            f"backend={self.backend!r})"
        )

    # ------------------------------------------------------------------ precomputation
    def _build_inputs(self) -> None:
        fis = self.fis
        self._in_lo = np.array([v.range[0] for v in fis.inputs])  # (n_in,)
        self._in_hi = np.array([v.range[1] for v in fis.inputs])  # (n_in,)
        off = [0]
        mf_input: list[int] = []
        for i, var in enumerate(fis.inputs):
            mf_input += [i] * len(var.mfs)
            off.append(off[-1] + len(var.mfs))
        self._in_off = np.array(off, dtype=np.int64)  # (n_in + 1,)
        self._mf_input = np.array(mf_input, dtype=np.int64)  # (M,)
        self._mfs = [mf for var in fis.inputs for mf in var.mfs]
        self._n_mf = len(self._mfs)
        # MFs the kernel cannot evaluate itself come precomputed in a (frames, n_tab) table.
        self._tab_mfs = [m for m, mf in enumerate(self._mfs) if mf.type not in _KERNEL_MF]

    def _col(self, i: int, code: int) -> int:
        """Column of input i's term ``code`` in the numpy term table [mu, 1 - mu, 1, 0]."""
        m = int(self._in_off[i]) + abs(code) - 1
        return m if code > 0 else self._n_mf + m

    def _build_rules(self) -> None:
        fis = self.fis
        one, zero = 2 * self._n_mf, 2 * self._n_mf + 1
        self._w = np.array([r.weight for r in fis.rules])  # (R,)
        self._and_rules = np.array(
            [k for k, r in enumerate(fis.rules) if r.connection == 1], dtype=np.int64
        )
        self._or_rules = np.array(
            [k for k, r in enumerate(fis.rules) if r.connection == 2], dtype=np.int64
        )
        # Padded term-column indices per rule, in input order (the fold order of fis.c);
        # padding is the neutral element (1 for AND, 0 for OR), which folds exactly.
        self._idx_and = self._term_index(self._and_rules, one)  # (R_and, K)
        self._idx_or = self._term_index(self._or_rules, zero)  # (R_or, K)

    def _term_index(self, rules: NDArray[np.int64], pad: int) -> NDArray[np.int64]:
        cols = [
            [self._col(i, c) for i, c in enumerate(self.fis.rules[k].antecedent) if c != 0]
            for k in rules
        ]
        width = max((len(c) for c in cols), default=1)
        idx = np.full((len(cols), width), pad, dtype=np.int64)
        for row, c in enumerate(cols):
            idx[row, : len(c)] = c
        return idx

    def _build_mamdani_outputs(self) -> None:
        fis = self.fis
        self.grids = tuple(np.linspace(v.range[0], v.range[1], self.points) for v in fis.outputs)
        self._mid = np.array([(v.range[0] + v.range[1]) / 2.0 for v in fis.outputs])
        # Sets per output: every positive MF (index k-1), then the NOT sets rules use.
        self._sets: list[list[tuple[int, bool]]] = []
        self._G: list[Array] = []  # per output (S_o, points)
        self._cons = np.full((self.n_rules, self.n_outputs), -1, dtype=np.int64)  # local set
        for o, var in enumerate(fis.outputs):
            sets = [(k, False) for k in range(1, len(var.mfs) + 1)]
            for r, rule in enumerate(fis.rules):
                c = rule.consequent[o]
                if c < 0 and (-c, True) not in sets:
                    sets.append((-c, True))
                if c != 0:
                    self._cons[r, o] = sets.index((abs(c), c < 0))
            y = self.grids[o]
            rows = []
            for k, neg in sets:
                mf = var.mfs[k - 1]
                g = evaluate_mf(mf.type, mf.params, y)
                rows.append(1.0 - g if neg else g)
            self._sets.append(sets)
            self._G.append(np.array(rows).reshape(len(sets), self.points))
        self._n_pos = sum(len(v.mfs) for v in fis.outputs)
        self._pos_off = np.cumsum([0] + [len(v.mfs) for v in fis.outputs])
        imp_codes = {"min": 0, "prod": 1}
        self._imp = imp_codes.get(fis.imp_method, 0)
        self._agg = _AGG_CODES.get(fis.agg_method, 0)
        self._defuzz = _DEFUZZ_CODES[fis.defuzz_method]

    def _build_sugeno_outputs(self) -> None:
        fis = self.fis
        self.grids = tuple(np.empty(0) for _ in fis.outputs)
        self._mid = np.array([(v.range[0] + v.range[1]) / 2.0 for v in fis.outputs])
        self._cons = np.array(
            [[c - 1 for c in r.consequent] for r in fis.rules], dtype=np.int64
        ).reshape(self.n_rules, self.n_outputs)  # -1 = no consequent
        # z = coef @ x + bias, evaluated as fis.c does: sequential sum, then + bias.
        self._coef: list[Array] = []
        self._bias: list[Array] = []
        for var in fis.outputs:
            coef = np.zeros((len(var.mfs), self.n_inputs))
            bias = np.zeros(len(var.mfs))
            for k, mf in enumerate(var.mfs):
                if mf.type == "constant":
                    bias[k] = mf.params[0]
                else:
                    coef[k] = mf.params[:-1]
                    bias[k] = mf.params[-1]
            self._coef.append(coef)
            self._bias.append(bias)
        self._wtsum = fis.defuzz_method == "wtsum"
        self._n_pos = sum(len(v.mfs) for v in fis.outputs)
        self._pos_off = np.cumsum([0] + [len(v.mfs) for v in fis.outputs])

    def _numba_args(self) -> tuple[NDArray[np.generic], ...]:
        """Pack the system into the (hdr, ib, fb, ub) arrays of the kernel (_kernel.py)."""
        assert self._kernel is not None
        fis = self.fis
        n_mf = self._n_mf
        i64 = np.int64
        a: dict[str, ArrayLike] = {
            "in_lo": self._in_lo,
            "in_hi": self._in_hi,
            "in_off": self._in_off,
            "rule_w": self._w,
        }
        a["mf_type"] = [_KERNEL_MF.get(mf.type, 2) for mf in self._mfs]
        mf_col = np.full(n_mf, -1, dtype=i64)
        mf_col[self._tab_mfs] = np.arange(len(self._tab_mfs))
        a["mf_col"] = mf_col
        mf_par = np.zeros((n_mf, 4))
        for m, mf in enumerate(self._mfs):
            if mf.type in _KERNEL_MF:
                mf_par[m, : len(mf.params)] = mf.params
        a["mf_par"] = mf_par
        # Bitsets over the AND rules; zero-weight rules are never valid (they never fire).
        and_rules = [int(k) for k in self._and_rules]
        n_words = max(1, math.ceil(len(and_rules) / 64))
        valid = np.zeros(n_words, dtype=np.uint64)
        dc = np.zeros((self.n_inputs, n_words), dtype=np.uint64)
        pos = np.zeros((n_mf, n_words), dtype=np.uint64)
        neg = np.zeros((n_mf, n_words), dtype=np.uint64)
        for bit_no, k in enumerate(and_rules):
            word, bit = divmod(bit_no, 64)
            b = np.uint64(1) << np.uint64(bit)
            rule = fis.rules[k]
            if rule.weight == 0.0:
                continue
            valid[word] |= b
            for i, c in enumerate(rule.antecedent):
                if c == 0:
                    dc[i, word] |= b
                elif c > 0:
                    pos[int(self._in_off[i]) + c - 1, word] |= b
                else:
                    neg[int(self._in_off[i]) - c - 1, word] |= b
        a.update(valid=valid, dc_mask=dc, pos_mask=pos, neg_mask=neg)
        a["has_neg"] = [int(neg[m].any()) for m in range(n_mf)]
        cells = self._cells(dc, pos, neg)
        a.update(cells)
        # Scan the inputs that constrain some rule, those with the most MFs first.
        rel = [i for i in range(self.n_inputs) if not np.array_equal(dc[i] & valid, valid)]
        rel.sort(key=lambda i: -(int(self._in_off[i + 1]) - int(self._in_off[i])))
        cell_mode = set(cells["cell_inputs"])  # type: ignore[arg-type]
        a["rel_cells"] = np.array([i for i in rel if i in cell_mode], dtype=i64)
        a["rel_generic"] = np.array([i for i in rel if i not in cell_mode], dtype=i64)
        a["and_rule"] = np.array(and_rules, dtype=i64)
        a["or_rule"] = np.array(
            [int(k) for k in self._or_rules if fis.rules[k].weight > 0.0], dtype=i64
        )
        # Compact antecedent terms in input order, as columns of the kernel's [mu, 1 - mu].
        ant_off = [0]
        ant_mf: list[int] = []
        for rule in fis.rules:
            for i, c in enumerate(rule.antecedent):
                if c != 0:
                    ant_mf.append(int(self._in_off[i]) + abs(c) - 1 + (n_mf if c < 0 else 0))
            ant_off.append(len(ant_mf))
        a.update(ant_off=ant_off, ant_mf=np.array(ant_mf, dtype=i64))
        # Output sets, numbered across outputs.
        set_off = np.cumsum([0] + [len(s) for s in self._sets]).astype(i64)
        a["set_off"] = set_off
        a["cons"] = np.where(self._cons >= 0, self._cons + set_off[:-1][None, :], -1)
        a["set_pos_col"] = np.array(
            [
                self._pos_off[o] + k - 1 if not negated else -1
                for o, sets in enumerate(self._sets)
                for k, negated in sets
            ],
            dtype=i64,
        )
        G = np.concatenate(self._G, axis=0)  # (S, P)
        nz = G > 0.0
        has = nz.any(axis=1)
        a["G"] = G
        a["sup_lo"] = np.where(has, nz.argmax(axis=1), 0)
        a["sup_hi"] = np.where(has, self.points - nz[:, ::-1].argmax(axis=1), 0)
        a["Y"] = np.array(self.grids).reshape(self.n_outputs, self.points)
        a["mid"] = self._mid
        and_codes = {"min": 0, "prod": 1}
        or_codes = {"max": 0, "probor": 1}
        a["methods"] = [
            and_codes.get(fis.and_method, 0),
            or_codes.get(fis.or_method, 0),
            self._imp,
            self._agg,
            self._defuzz,
        ]
        return _pack(a, self._kernel.LAYOUT)

    def _cells(
        self, dc: NDArray[np.uint64], pos: NDArray[np.uint64], neg: NDArray[np.uint64]
    ) -> dict[str, list[int] | ArrayLike]:
        """Cell tables of the kernel for inputs whose MFs are all trimf/trapmf.

        The sorted breakpoints b_0 < ... < b_{K-1} of input i give 2K + 1 cells: cell 2t
        is the open interval (b_{t-1}, b_t) (unbounded at the ends), cell 2t + 1 the point
        b_t. In an open cell each MF is exactly 0, exactly 1, or one linear flank
        (s (x - p)) / q with s = +-1, which is bit for bit the flank membership.py
        computes ((x - a) / (b - a) or (c - x) / (c - b); c - x == -(x - c) exactly). On
        a point cell every degree is the constant membership.py gives there.
        """
        n_words = dc.shape[1]
        cell_inputs: list[int] = []
        bp_off, bp_all, bp_inv, cell_off = [0], [], [], [0]
        masks: list[NDArray[np.uint64]] = []
        nz_off, nz_mf, nz_val = [0], [], []
        ev_off, ev_mf, ev_s, ev_p, ev_q = [0], [], [], [], []
        for i, var in enumerate(self.fis.inputs):
            m0 = int(self._in_off[i])
            ok = all(mf.type in _KERNEL_MF for mf in var.mfs)
            bps = sorted({p for mf in var.mfs for p in mf.params}) if ok else []
            span = bps[-1] - bps[0] if len(bps) > 1 else 0.0
            bp_inv.append((len(bps) - 1) / span if span > 0.0 else 0.0)
            bp_all += bps
            bp_off.append(len(bp_all))
            n_cells = 2 * len(bps) + 1 if ok else 0
            cell_off.append(cell_off[-1] + n_cells)
            if ok:
                cell_inputs.append(i)
            for c in range(n_cells):
                mask = dc[i].copy()
                t = c // 2
                if c % 2:  # on breakpoint t
                    x_rep = bps[t]
                elif not bps:
                    x_rep = 0.0
                elif t == 0:
                    x_rep = bps[0] - 1.0
                elif t == len(bps):
                    x_rep = bps[-1] + 1.0
                else:
                    x_rep = (bps[t - 1] + bps[t]) / 2.0
                for k, mf in enumerate(var.mfs):
                    p = mf.params
                    flank = None
                    if c % 2 == 0:  # open interval: classify by geometry
                        if p[0] < x_rep < p[1]:  # rising flank (x - a) / (b - a)
                            flank = (1.0, p[0], p[1] - p[0])
                        elif mf.type == "trimf" and p[1] < x_rep < p[2]:
                            flank = (-1.0, p[2], p[2] - p[1])
                        elif mf.type == "trapmf" and p[2] < x_rep < p[3]:
                            flank = (-1.0, p[3], p[3] - p[2])
                    if flank is not None:
                        ev_mf.append(m0 + k)
                        ev_s.append(flank[0])
                        ev_p.append(flank[1])
                        ev_q.append(flank[2])
                        mask |= pos[m0 + k] | neg[m0 + k]
                        continue
                    v = float(evaluate_mf(mf.type, p, np.array([x_rep]))[0])
                    if v > 0.0:
                        nz_mf.append(m0 + k)
                        nz_val.append(v)
                        mask |= pos[m0 + k]
                    if v < 1.0:
                        mask |= neg[m0 + k]
                nz_off.append(len(nz_mf))
                ev_off.append(len(ev_mf))
                masks.append(mask)
        return {
            "cell_inputs": cell_inputs,
            "generic_inputs": [i for i in range(self.n_inputs) if i not in cell_inputs],
            "bp_off": bp_off,
            "bp": np.array(bp_all, dtype=np.float64),
            "bp_inv": bp_inv,
            "cell_off": cell_off,
            "cell_mask": np.array(masks, dtype=np.uint64).reshape(len(masks), n_words),
            "nz_off": nz_off,
            "nz_mf": np.array(nz_mf, dtype=np.int64),
            "nz_val": np.array(nz_val, dtype=np.float64),
            "ev_off": ev_off,
            "ev_mf": np.array(ev_mf, dtype=np.int64),
            "ev_s": np.array(ev_s, dtype=np.float64),
            "ev_p": np.array(ev_p, dtype=np.float64),
            "ev_q": np.array(ev_q, dtype=np.float64),
        }

    # ------------------------------------------------------------------ input handling
    def _frames(self, X: ArrayLike) -> tuple[Array, bool]:
        """(n, n_inputs) float64 C-contiguous frames, and whether the input was 1-D."""
        arr = np.asarray(X, dtype=np.float64)
        if arr.ndim == 1:
            if arr.shape[0] != self.n_inputs:
                raise FisError(
                    f"expected {self.n_inputs} input values (one frame), got {arr.shape[0]}"
                )
            return np.ascontiguousarray(arr.reshape(1, -1)), True
        if arr.ndim != 2 or arr.shape[1] != self.n_inputs:
            raise FisError(
                f"expected frames of shape (n, {self.n_inputs}) or ({self.n_inputs},), "
                f"got {arr.shape}"
            )
        return np.ascontiguousarray(arr), False

    def _raise_non_finite(self, X: Array) -> None:
        bad = ~np.isfinite(X)
        if bad.any():
            f, i = np.argwhere(bad)[0]
            raise FisError(
                f"input {self.fis.inputs[i].name!r} is {X[f, i]} in frame {f} "
                f"({int(bad.any(axis=1).sum())} frame(s) with non-finite inputs)"
            )

    def _report_range(self, X: Array, policy: str, stacklevel: int = 4) -> None:
        if policy == "ignore":
            return
        bad = (self._in_lo > X) | (self._in_hi < X)  # (n, n_in)
        if not bad.any():
            return
        per_input = bad.sum(axis=0)
        parts = [
            f"{self.fis.inputs[i].name!r} [{self._in_lo[i]:g}, {self._in_hi[i]:g}] "
            f"in {int(per_input[i])} frame(s)"
            for i in np.flatnonzero(per_input)
        ]
        msg = (
            f"{int(bad.any(axis=1).sum())} of {X.shape[0]} frame(s) have inputs outside "
            f"their range ({', '.join(parts)}); the values were used unclipped, as MATLAB does"
        )
        if policy == "error":
            raise FisError(msg)
        warnings.warn(msg, InputRangeWarning, stacklevel=stacklevel)

    def _report_mid(self, flags: NDArray[np.int8], policy: str, stacklevel: int = 4) -> None:
        if policy == "ignore":
            return
        n = flags.shape[0]
        parts = []
        for o, var in enumerate(self.fis.outputs):
            no_rule = int((flags[:, o] == _FLAG_NO_RULE).sum())
            empty = int((flags[:, o] == _FLAG_EMPTY_SET).sum())
            if no_rule or empty:
                why = []
                if no_rule:
                    why.append(f"no rule fired in {no_rule} of {n} frame(s)")
                if empty:
                    why.append(f"the aggregated set was empty in {empty} of {n} frame(s)")
                parts.append(
                    f"output {var.name!r}: {' and '.join(why)}; set to its mid-range value "
                    f"{self._mid[o]:g}"
                )
        if not parts:
            return
        msg = "; ".join(parts)
        if policy == "error":
            raise NoRuleFiredError(msg)
        warnings.warn(msg, NoRuleFiredWarning, stacklevel=stacklevel)

    # ------------------------------------------------------------------ public API
    def evaluate(
        self,
        X: ArrayLike,
        *,
        on_no_rule: Policy = "warn",
        on_out_of_range: Policy = "warn",
    ) -> Array:
        """Evaluate frames like MATLAB ``evalfis``.

        Args:
            X: (n, n_inputs) frames, or one frame (n_inputs,).
            on_no_rule: when an output is set to mid-range because no rule fired (or its
                aggregated set was empty): ``"warn"`` (NoRuleFiredWarning), ``"ignore"``
                or ``"error"`` (NoRuleFiredError).
            on_out_of_range: when an input lies outside its range (it is used unclipped):
                ``"warn"`` (InputRangeWarning), ``"ignore"`` or ``"error"`` (FisError).

        Returns:
            (n, n_outputs) crisp outputs, or (n_outputs,) for a 1-D ``X``.

        Raises:
            FisError: wrong shape, a non-finite input, or out of range with ``"error"``.
            NoRuleFiredError: with ``on_no_rule="error"``.
        """
        return self._evaluate(X, on_no_rule, on_out_of_range, want_sets=False)[0]

    def evaluate_with_sets(
        self,
        X: ArrayLike,
        *,
        on_no_rule: Policy = "warn",
        on_out_of_range: Policy = "warn",
    ) -> tuple[Array, list[Array]]:
        """:meth:`evaluate` and :meth:`set_strengths` in one pass over the frames.

        Returns:
            (outputs, set strengths), shaped as those two methods return them.
        """
        out, sets = self._evaluate(X, on_no_rule, on_out_of_range, want_sets=True)
        assert sets is not None
        return out, sets

    def _evaluate(
        self, X: ArrayLike, on_no_rule: str, on_out_of_range: str, *, want_sets: bool
    ) -> tuple[Array, list[Array] | None]:
        _check_policy("on_no_rule", on_no_rule)
        _check_policy("on_out_of_range", on_out_of_range)
        F, one = self._frames(X)
        fpos: Array | None
        if self._kernel is not None and F.shape[0] > 0:
            out, flags, n_oor, fpos = self._run_kernel(F, want_sets=want_sets)
            if (n_oor < 0).any():
                self._raise_non_finite(F)
            if n_oor.any():
                self._report_range(F, on_out_of_range)
        else:
            self._raise_non_finite(F)
            self._report_range(F, on_out_of_range)
            out, flags, _, f = self._numpy_eval(F, keep_strengths=want_sets)
            fpos = self._numpy_set_strengths(f) if want_sets else None
        if flags.any():
            self._report_mid(flags, on_no_rule)
        sets = None
        if fpos is not None and want_sets:
            sets = [fpos[:, self._pos_off[o] : self._pos_off[o + 1]] for o in range(self.n_outputs)]
            if one:
                sets = [p[0] for p in sets]
        return (out[0] if one else out), sets

    def evaluate_one(
        self,
        x: ArrayLike,
        *,
        on_no_rule: Policy = "warn",
        on_out_of_range: Policy = "warn",
    ) -> Array:
        """Evaluate one frame with minimal overhead (the real-time path).

        Same semantics and options as :meth:`evaluate`; ``x`` is (n_inputs,) and the
        result is (n_outputs,). With the numba backend the whole frame is one compiled
        call (a few microseconds); range and no-rule checks happen inside it.
        """
        _check_policy("on_no_rule", on_no_rule)
        _check_policy("on_out_of_range", on_out_of_range)
        xa = self._one_frame(x)
        if self._kernel is None:
            return self.evaluate(xa, on_no_rule=on_no_rule, on_out_of_range=on_out_of_range)
        return self._kernel_one(xa, on_no_rule, on_out_of_range, _NO_SETS)

    def evaluate_one_with_sets(
        self,
        x: ArrayLike,
        *,
        on_no_rule: Policy = "warn",
        on_out_of_range: Policy = "warn",
    ) -> tuple[Array, list[Array]]:
        """:meth:`evaluate_one` and :meth:`set_strengths` of one frame in one call.

        Same options as :meth:`evaluate`; the numbers are bit for bit those of
        :meth:`evaluate_one` and :meth:`set_strengths` (the same compiled pass, which also
        writes the set strengths).

        Returns:
            (outputs (n_outputs,), one array of set strengths (n_mfs_k,) per output).
        """
        _check_policy("on_no_rule", on_no_rule)
        _check_policy("on_out_of_range", on_out_of_range)
        xa = self._one_frame(x)
        if self._kernel is None:
            return self.evaluate_with_sets(
                xa, on_no_rule=on_no_rule, on_out_of_range=on_out_of_range
            )
        fpos = np.empty((1, self._n_pos))
        out = self._kernel_one(xa, on_no_rule, on_out_of_range, fpos)
        off = self._pos_off
        return out, [fpos[0, off[o] : off[o + 1]] for o in range(self.n_outputs)]

    def _one_frame(self, x: ArrayLike) -> Array:
        xa = np.asarray(x, dtype=np.float64)
        if xa.shape != (self.n_inputs,):
            raise FisError(f"expected {self.n_inputs} input values, got shape {xa.shape}")
        return xa

    def _kernel_one(self, xa: Array, on_no_rule: str, on_out_of_range: str, fpos: Array) -> Array:
        """One frame (n_inputs,) through the kernel; fills ``fpos`` (1, n_pos) unless it is
        :data:`_NO_SETS`. Warnings point at the caller of the public method."""
        kernel = self._kernel
        assert kernel is not None
        X1 = np.ascontiguousarray(xa.reshape(1, -1))  # (1, n_inputs)
        out = np.empty((1, self.n_outputs))
        flags = np.empty((1, self.n_outputs), dtype=np.int8)
        n_oor = np.empty(1, dtype=np.int64)
        mux = self._table(X1) if self._tab_mfs else _NO_TABLE
        n_mid = kernel.mamdani_block(
            X1, mux, 0, 1, *self._kargs, out, flags, n_oor, fpos, fpos is not _NO_SETS
        )
        bad = n_oor[0]
        if bad:
            if bad < 0:
                self._raise_non_finite(X1)
            self._report_range(X1, on_out_of_range, stacklevel=4)
        if n_mid:
            self._report_mid(flags, on_no_rule, stacklevel=4)
        return out[0]

    def rule_strengths(self, X: ArrayLike, *, on_out_of_range: Policy = "warn") -> Array:
        """Firing strength of every rule, weight included: (n, n_rules), or (n_rules,)."""
        _check_policy("on_out_of_range", on_out_of_range)
        F, one = self._frames(X)
        self._raise_non_finite(F)
        self._report_range(F, on_out_of_range)
        f = self._strengths(self._fuzzify(F))
        return f[0] if one else f

    def set_strengths(self, X: ArrayLike, *, on_out_of_range: Policy = "warn") -> list[Array]:
        """Per output k, the strength F_k of each of its sets: the max firing strength of
        the rules concluding that set (rules with a NOT consequent are not counted).

        Returns:
            One array per output, (n, n_mfs_k), or (n_mfs_k,) for a 1-D ``X``. Two sets
            with a large F_k in the same frame mean the frame is ambiguous.
        """
        return self.evaluate_with_sets(X, on_no_rule="ignore", on_out_of_range=on_out_of_range)[1]

    def explain(self, x: ArrayLike) -> Explanation:
        """Trace one frame: MF degrees, every rule's terms and strength, the aggregated
        sets and the crisp outputs. Never warns; out-of-range inputs and mid-range outputs
        are reported in the result.
        """
        F, one = self._frames(x)
        if not one and F.shape[0] != 1:
            raise FisError(f"explain takes one frame, got {F.shape[0]}")
        self._raise_non_finite(F)
        fis = self.fis
        MU = self._fuzzify(F)  # (1, M)
        f = self._strengths(MU)[0]  # (R,)
        out, flags, A, _ = self._numpy_eval(F, keep_sets=True)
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
                m = int(self._in_off[i]) + abs(c) - 1
                terms.append(float(1.0 - mu[m] if c < 0 else mu[m]))
                var = fis.inputs[i]
                labels.append(_term_label(var.name, var.mfs[abs(c) - 1].name, c))
            present = [(t, i) for i, t in enumerate(terms) if t is not None]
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
                bool(lo <= v <= hi) for v, lo, hi in zip(x0, self._in_lo, self._in_hi, strict=True)
            ),
            mf_names=tuple(tuple(m.name for m in v.mfs) for v in fis.inputs),
            mf_degrees=tuple(
                tuple(float(d) for d in mu[self._in_off[i] : self._in_off[i + 1]])
                for i in range(self.n_inputs)
            ),
            rules=tuple(traces),
            output_names=fis.output_names,
            grids=tuple(g.copy() for g in self.grids),
            aggregated=tuple(a[:, 0].copy() for a in A),
            outputs=tuple(float(v) for v in out[0]),
            no_rule_fired=tuple(bool(v) for v in flags[0]),
        )

    # ------------------------------------------------------------------ numba path
    def _table(self, F: Array) -> Array:
        """(n, n_tab) degrees of the MFs the kernel does not evaluate itself."""
        T = np.empty((F.shape[0], len(self._tab_mfs)))
        for col, m in enumerate(self._tab_mfs):
            mf = self._mfs[m]
            T[:, col] = evaluate_mf(mf.type, mf.params, F[:, self._mf_input[m]])
        return T

    def _run_kernel(
        self, F: Array, *, want_sets: bool
    ) -> tuple[Array, NDArray[np.int8], NDArray[np.int64], Array]:
        assert self._kernel is not None
        n = F.shape[0]
        out = np.empty((n, self.n_outputs))
        flags = np.empty((n, self.n_outputs), dtype=np.int8)
        n_oor = np.empty(n, dtype=np.int64)
        fpos = np.empty((n if want_sets else 1, self._n_pos))
        mux = self._table(F)
        block = self._kernel.mamdani_block
        args = (*self._kargs, out, flags, n_oor, fpos, want_sets)
        workers = _workers()
        if n <= _SERIAL_MAX or workers == 1:  # threads would cost more than they save
            block(F, mux, 0, n, *args)
            return out, flags, n_oor, fpos
        # The calling thread and workers - 1 helpers take chunks from one iterator (next()
        # on it is atomic under the GIL; the kernel itself runs without the GIL). Several
        # chunks per thread, so that a core busy with another process does not hold back
        # the batch.
        size = max(_SERIAL_MAX, -(-n // (4 * workers)))
        starts = iter(range(0, n, size))

        def work() -> None:
            for lo in starts:
                block(F, mux, lo, min(n, lo + size), *args)

        helpers = [_pool().submit(work) for _ in range(workers - 1)]
        work()
        for helper in helpers:
            helper.result()
        return out, flags, n_oor, fpos

    # ------------------------------------------------------------------ numpy path
    def _fuzzify(self, F: Array) -> Array:
        """(n, M) degree of every input MF."""
        MU = np.empty((F.shape[0], self._n_mf))
        for m, mf in enumerate(self._mfs):
            MU[:, m] = evaluate_mf(mf.type, mf.params, F[:, self._mf_input[m]])
        return MU

    def _strengths(self, MU: Array) -> Array:
        """(n, R) weighted firing strengths, folded in input order as fis.c does."""
        n, M = MU.shape
        # Term table, term-major so that gathering a rule's term is a contiguous row copy.
        T = np.empty((2 * M + 2, n))  # rows: mu | 1 - mu | 1 | 0
        T[:M] = MU.T
        T[M : 2 * M] = 1.0 - MU.T
        T[2 * M] = 1.0
        T[2 * M + 1] = 0.0
        f = np.zeros((self.n_rules, n))
        is_min = self.fis.and_method != "prod"
        is_max = self.fis.or_method != "probor"
        if self._and_rules.size:
            idx = self._idx_and  # (R_and, K)
            acc = T[idx[:, 0]]  # (R_and, n)
            for k in range(1, idx.shape[1]):
                b = T[idx[:, k]]
                acc = np.minimum(acc, b) if is_min else acc * b
            f[self._and_rules] = self._w[self._and_rules, None] * acc
        if self._or_rules.size:
            idx = self._idx_or
            acc = T[idx[:, 0]]
            for k in range(1, idx.shape[1]):
                b = T[idx[:, k]]
                acc = np.maximum(acc, b) if is_max else acc + b - acc * b
            f[self._or_rules] = self._w[self._or_rules, None] * acc
        return f.T

    def _numpy_set_strengths(self, f: Array) -> Array:
        """(n, n_out_mfs) max strength of the rules concluding each (positive) set."""
        fpos = np.zeros((f.shape[0], self._n_pos))
        for r, rule in enumerate(self.fis.rules):
            for o, c in enumerate(rule.consequent):
                if c > 0:
                    col = self._pos_off[o] + c - 1
                    fpos[:, col] = np.maximum(fpos[:, col], f[:, r])
        return fpos

    def _numpy_eval(
        self, F: Array, *, keep_sets: bool = False, keep_strengths: bool = False
    ) -> tuple[Array, NDArray[np.int8], list[Array], Array]:
        """Outputs (n, n_out), flags (n, n_out), if asked the aggregated sets of the last
        chunk (one (points, n_chunk) array per output) and the rule strengths (n, R)."""
        n = F.shape[0]
        out = np.empty((n, self.n_outputs))
        flags = np.zeros((n, self.n_outputs), dtype=np.int8)
        strengths = np.empty((n if keep_strengths else 0, self.n_rules))
        sets: list[Array] = []
        for s in range(0, n, _CHUNK):
            chunk = F[s : s + _CHUNK]
            f = self._strengths(self._fuzzify(chunk))
            if keep_strengths:
                strengths[s : s + _CHUNK] = f
            if self._mamdani:
                o_, fl, A = self._mamdani_chunk(f)
                if keep_sets:
                    sets = A
            else:
                o_, fl = self._sugeno_chunk(chunk, f)
                if keep_sets:
                    sets = [np.empty((0, chunk.shape[0])) for _ in range(self.n_outputs)]
            out[s : s + _CHUNK] = o_
            flags[s : s + _CHUNK] = fl
        return out, flags, sets, strengths

    def _mamdani_chunk(self, f: Array) -> tuple[Array, NDArray[np.int8], list[Array]]:
        n = f.shape[0]
        P = self.points
        fired = (f > 0.0).any(axis=1)  # (n,) == (sum of strengths != 0)
        out = np.empty((n, self.n_outputs))
        flags = np.zeros((n, self.n_outputs), dtype=np.int8)
        aggregated = []
        imp_min = self._imp == 0
        for o in range(self.n_outputs):
            G = self._G[o]  # (S_o, P)
            cons = self._cons[:, o]
            At = np.zeros((P, n))  # aggregated set, grid-major
            if self._agg == 0:
                # max aggregation: A = max_s IMP(F_s, G_s) with F_s = max of its rules.
                for s in range(G.shape[0]):
                    rules = np.flatnonzero(cons == s)
                    if rules.size == 0:
                        continue
                    Fs = f[:, rules].max(axis=1)  # (n,)
                    g = G[s][:, None]
                    v = np.minimum(Fs[None, :], g) if imp_min else Fs[None, :] * g
                    At = np.maximum(At, v)
            else:
                for r in np.flatnonzero(cons >= 0):  # rule order: sum/probor fold
                    g = G[cons[r]][:, None]
                    fr = f[:, r][None, :]
                    v = np.minimum(fr, g) if imp_min else fr * g
                    At = At + v if self._agg == 1 else At + v - At * v
            crisp, empty = self._defuzz_np(At, self.grids[o])
            flags[~fired, o] = _FLAG_NO_RULE
            flags[fired & empty, o] = _FLAG_EMPTY_SET
            out[:, o] = np.where(flags[:, o] == 0, crisp, self._mid[o])
            aggregated.append(At)
        return out, flags, aggregated

    def _defuzz_np(self, At: Array, y: Array) -> tuple[Array, NDArray[np.bool_]]:
        """Crisp value (n,) and emptiness (n,) of sets At (P, n) on grid y (P,).

        Sums are sequential over the grid (the order of fis.c and of the kernel).
        """
        n = At.shape[1]
        method = self._defuzz
        if method == 0:
            den = np.zeros(n)
            num = np.zeros(n)
            for j in range(At.shape[0]):
                den = den + At[j]
                num = num + At[j] * y[j]
            empty = den == 0.0
            return num / np.where(empty, 1.0, den), empty
        if method == 1:
            cs = np.cumsum(At, axis=0)  # sequential running sum
            area = cs[-1]
            empty = area == 0.0
            j = np.argmax(cs >= (area / 2.0)[None, :], axis=0)
            return y[j], empty
        mx = At.max(axis=0)
        empty = mx == 0.0
        at_max = At == mx[None, :]  # (P, n)
        if method == 2:
            tot = np.zeros(n)
            for j in range(At.shape[0]):
                tot = tot + np.where(at_max[j], y[j], 0.0)
            return tot / at_max.sum(axis=0), empty
        ay = np.abs(y)[:, None]
        if method == 3:
            j = np.argmin(np.where(at_max, ay, np.inf), axis=0)
        else:
            j = np.argmax(np.where(at_max, ay, -np.inf), axis=0)
        return y[j], empty

    def _sugeno_chunk(self, F: Array, f: Array) -> tuple[Array, NDArray[np.int8]]:
        n = F.shape[0]
        total_w = np.zeros(n)
        for r in range(self.n_rules):
            total_w = total_w + f[:, r]
        fired = total_w != 0.0
        out = np.empty((n, self.n_outputs))
        flags = np.zeros((n, self.n_outputs), dtype=np.int8)
        for o in range(self.n_outputs):
            coef, bias = self._coef[o], self._bias[o]
            z = np.zeros((n, coef.shape[0]))
            for i in range(self.n_inputs):
                z = z + F[:, i : i + 1] * coef[None, :, i]
            z = z + bias[None, :]
            total_wf = np.zeros(n)
            for r in range(self.n_rules):
                c = self._cons[r, o]
                if c >= 0:
                    total_wf = total_wf + f[:, r] * z[:, c]
            crisp = total_wf if self._wtsum else total_wf / np.where(fired, total_w, 1.0)
            out[:, o] = np.where(fired, crisp, self._mid[o])
            flags[~fired, o] = _FLAG_NO_RULE
        return out, flags


def _pack(
    arrays: dict[str, ArrayLike], layout: tuple[tuple[str, str], ...]
) -> tuple[NDArray[np.generic], ...]:
    """Concatenate named arrays into (hdr, ib, fb, ub); hdr[k] = (start, stop, rows, cols)."""
    dtypes = {"i": np.int64, "f": np.float64, "u": np.uint64}
    parts: dict[str, list[NDArray[np.generic]]] = {"i": [], "f": [], "u": []}
    used = dict.fromkeys(parts, 0)
    hdr = np.zeros((len(layout), 4), dtype=np.int64)
    for k, (name, kind) in enumerate(layout):
        arr = np.ascontiguousarray(arrays[name], dtype=dtypes[kind])
        cols = arr.shape[1] if arr.ndim == 2 else 1
        hdr[k] = (used[kind], used[kind] + arr.size, arr.shape[0], cols)
        parts[kind].append(arr.ravel())
        used[kind] += arr.size
    bufs = [np.concatenate(parts[kind]).astype(dtypes[kind]) for kind in ("i", "f", "u")]
    return (hdr, *bufs)


_NO_TABLE = np.zeros((1, 0))  # MF table of one frame when every input MF is trimf/trapmf
_NO_SETS = np.zeros((1, 0))  # set-strength output when set strengths are not wanted
