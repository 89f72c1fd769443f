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
automatically when numba is importable; pass ``backend=`` to :class:`Engine` to force one
(the command line reads it from ``HANDYMAN_ENGINE``, :data:`BACKEND_ENV`).

The engine is a facade over one file per concept: the precomputed arrays
(:mod:`.tables`), the numpy path (:mod:`.numpy_path`), the spreading of a batch over a
caller's worker threads (:mod:`.pool`; serial by default) and the trace of one frame
(:mod:`.explain`).
"""

from __future__ import annotations

import warnings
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
from . import numpy_path
from .explain import Explanation, RuleTrace, explain
from .membership import evaluate_mf
from .pool import PoolMap, run_chunks
from .tables import FLAG_EMPTY_SET, FLAG_NO_RULE, Array, Tables

if TYPE_CHECKING:
    from .system import FIS

__all__ = [
    "BACKENDS",
    "BACKEND_ENV",
    "Engine",
    "Explanation",
    "PoolMap",
    "RuleTrace",
    "resolve_backend",
]

Policy = Literal["warn", "ignore", "error"]

#: The environment variable the command line reads for ``backend=``: one of :data:`BACKENDS`.
BACKEND_ENV = "HANDYMAN_ENGINE"
#: The values of ``backend=``: ``auto`` is numba when it can be imported, else numpy.
BACKENDS = ("auto", "numpy", "numba")

_POLICIES = ("warn", "ignore", "error")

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


def resolve_backend(requested: str, *, source: str = "backend=") -> Literal["numba", "numpy"]:
    """The path ``requested`` (one of :data:`BACKENDS`, any case) gives on this machine.

    Args:
        requested: ``"auto"``, ``"numpy"`` or ``"numba"``; empty means ``"auto"``.
        source: where the value came from, for the error (e.g. ``"HANDYMAN_ENGINE="``).

    Raises:
        HandymanError: an unknown value, or ``"numba"`` without numba installed.
    """
    choice = requested.strip().lower() or "auto"
    if choice not in BACKENDS:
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


class Engine:
    """A compiled evaluator for one FIS and one output-grid size.

    Build it with :meth:`FIS.engine` (cached per ``points``, ``backend`` and ``pool_map``)
    or directly. Construction precomputes the MF tables, the rule index arrays and every
    output set on the grid (:class:`~handyman.core.fuzzy.tables.Tables`).

    Args:
        fis: the system to evaluate.
        points: number of output grid points (MATLAB ``NumSamplePoints``, default 101);
            ignored by Sugeno systems.
        backend: ``"numba"``, ``"numpy"`` or ``"auto"`` (default: numba when importable).
            Sugeno systems always use numpy.
        pool_map: a ``map``-style callable (:data:`~handyman.core.fuzzy.pool.PoolMap`,
            e.g. ``ThreadPoolExecutor.map``) over which the numba path spreads batches of
            more than 512 frames; None (default) evaluates on the calling thread. The
            numbers are the same either way.

    Attributes:
        fis: the system.
        points: the grid size.
        backend: the path :meth:`evaluate` uses, ``"numba"`` or ``"numpy"``.
        pool_map: the callable batches are spread over, or None.
        grids: per output, the grid ``numpy.linspace(lo, hi, points)`` (Mamdani only).
    """

    def __init__(
        self,
        fis: FIS,
        points: int = 101,
        *,
        backend: str = "auto",
        pool_map: PoolMap | None = None,
    ) -> None:
        if isinstance(points, bool) or int(points) != points or points < 2:
            raise FisError(f"points must be an integer >= 2, got {points!r}")
        self.fis = fis
        self.points = int(points)
        self.n_inputs = len(fis.inputs)
        self.n_outputs = len(fis.outputs)
        self.n_rules = len(fis.rules)
        self.pool_map = pool_map
        chosen = resolve_backend(backend)
        self.backend = chosen if fis.type == "mamdani" else "numpy"
        self._t = Tables(fis, self.points)
        self.grids = self._t.grids
        self._kernel = _load_kernel() if self.backend == "numba" else None
        self._kargs: tuple[NDArray[np.generic], ...] = ()
        if self._kernel is not None:
            self._kargs = self._t.kernel_args(self._kernel.LAYOUT)  # (hdr, ib, fb, ub)

    def __repr__(self) -> str:
        return (
            f"Engine({self.fis.name!r}: {self.fis.type}, {self.n_inputs} inputs, "
            f"{self.n_outputs} outputs, {self.n_rules} rules, points={self.points}, "
            f"backend={self.backend!r})"
        )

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
        bad = (self._t.in_lo > X) | (self._t.in_hi < X)  # (n, n_in)
        if not bad.any():
            return
        per_input = bad.sum(axis=0)
        parts = [
            f"{self.fis.inputs[i].name!r} [{self._t.in_lo[i]:g}, {self._t.in_hi[i]:g}] "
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
            no_rule = int((flags[:, o] == FLAG_NO_RULE).sum())
            empty = int((flags[:, o] == FLAG_EMPTY_SET).sum())
            if no_rule or empty:
                why = []
                if no_rule:
                    why.append(f"no rule fired in {no_rule} of {n} frame(s)")
                if empty:
                    why.append(f"the aggregated set was empty in {empty} of {n} frame(s)")
                parts.append(
                    f"output {var.name!r}: {' and '.join(why)}; set to its mid-range value "
                    f"{self._t.mid[o]:g}"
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
            out, flags, _, f = numpy_path.evaluate(self._t, F, keep_strengths=want_sets)
            fpos = numpy_path.set_strengths(self._t, f) if want_sets else None
        if flags.any():
            self._report_mid(flags, on_no_rule)
        sets = None
        if fpos is not None and want_sets:
            off = self._t.pos_off
            sets = [fpos[:, off[o] : off[o + 1]] for o in range(self.n_outputs)]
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
        fpos = np.empty((1, self._t.n_pos))
        out = self._kernel_one(xa, on_no_rule, on_out_of_range, fpos)
        off = self._t.pos_off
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
        mux = self._table(X1) if self._t.tab_mfs else _NO_TABLE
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
        row: Array = out[0]  # (n_outputs,)
        return row

    def rule_strengths(self, X: ArrayLike, *, on_out_of_range: Policy = "warn") -> Array:
        """Firing strength of every rule, weight included: (n, n_rules), or (n_rules,)."""
        _check_policy("on_out_of_range", on_out_of_range)
        F, one = self._frames(X)
        self._raise_non_finite(F)
        self._report_range(F, on_out_of_range)
        f = numpy_path.strengths(self._t, numpy_path.fuzzify(self._t, F))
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
        return explain(self._t, F)

    # ------------------------------------------------------------------ numba path
    def _table(self, F: Array) -> Array:
        """(n, n_tab) degrees of the MFs the kernel does not evaluate itself."""
        t = self._t
        T = np.empty((F.shape[0], len(t.tab_mfs)))
        for col, m in enumerate(t.tab_mfs):
            mf = t.mfs[m]
            T[:, col] = evaluate_mf(mf.type, mf.params, F[:, t.mf_input[m]])
        return T

    def _run_kernel(
        self, F: Array, *, want_sets: bool
    ) -> tuple[Array, NDArray[np.int8], NDArray[np.int64], Array]:
        assert self._kernel is not None
        n = F.shape[0]
        out = np.empty((n, self.n_outputs))
        flags = np.empty((n, self.n_outputs), dtype=np.int8)
        n_oor = np.empty(n, dtype=np.int64)
        fpos = np.empty((n if want_sets else 1, self._t.n_pos))
        mux = self._table(F)
        block = self._kernel.mamdani_block
        args = (*self._kargs, out, flags, n_oor, fpos, want_sets)

        # Each chunk writes its own rows of the outputs; the kernel runs without the GIL.
        def chunk(lo: int, hi: int) -> None:
            block(F, mux, lo, hi, *args)

        run_chunks(chunk, n, self.pool_map)
        return out, flags, n_oor, fpos


_NO_TABLE = np.zeros((1, 0))  # MF table of one frame when every input MF is trimf/trapmf
_NO_SETS = np.zeros((1, 0))  # set-strength output when set strengths are not wanted
