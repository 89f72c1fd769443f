"""The compiled tables of a FIS: everything :class:`~handyman.core.fuzzy.engine.Engine`
precomputes once, so that evaluating a frame is array arithmetic.

:class:`Tables` holds the input MFs in one flat list with their offsets per input, the
rules as padded term-index arrays (in the fold order of ``fis.c``), every Mamdani output
set sampled on its grid (or the Sugeno coefficients), and, for the numba kernel, the same
system packed into the kernel's (hdr, ib, fb, ub) arrays (:meth:`Tables.kernel_args`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .membership import evaluate_mf

if TYPE_CHECKING:
    from .system import FIS

__all__ = ["FLAG_EMPTY_SET", "FLAG_NO_RULE", "KERNEL_MF", "Array", "Tables"]

Array = NDArray[np.float64]

FLAG_NO_RULE = 1  # kept equal to _kernel.FLAG_NO_RULE
FLAG_EMPTY_SET = 2  # kept equal to _kernel.FLAG_EMPTY_SET
KERNEL_MF = {"trimf": 0, "trapmf": 1}  # MF types the numba kernel evaluates itself
_DEFUZZ_CODES = {"centroid": 0, "bisector": 1, "mom": 2, "som": 3, "lom": 4}
_AGG_CODES = {"max": 0, "sum": 1, "probor": 2}


class Tables:
    """The precomputed arrays of one FIS on a ``points``-sample output grid.

    Attributes:
        fis: the system.
        points: the grid size.
        mamdani: whether the system is Mamdani (else Sugeno).
        grids: per output, ``numpy.linspace(lo, hi, points)`` (Mamdani) or empty (0,).
        mid: (n_outputs,) the mid-range value of each output.
        in_lo, in_hi: (n_inputs,) the input ranges.
        in_off: (n_inputs + 1,) offsets of each input's MFs in :attr:`mfs`.
        mfs: every input MF, input by input; ``mf_input`` (M,) the input of each.
        tab_mfs: indices of the input MFs the kernel does not evaluate itself.
        n_pos, pos_off: the positive output sets, numbered across outputs, and the offset
            of each output's sets.
    """

    def __init__(self, fis: FIS, points: int) -> None:
        self.fis = fis
        self.points = points
        self.n_inputs = len(fis.inputs)
        self.n_outputs = len(fis.outputs)
        self.n_rules = len(fis.rules)
        self.mamdani = fis.type == "mamdani"
        self._build_inputs()
        self._build_rules()
        if self.mamdani:
            self._build_mamdani_outputs()
        else:
            self._build_sugeno_outputs()

    def _build_inputs(self) -> None:
        fis = self.fis
        self.in_lo = np.array([v.range[0] for v in fis.inputs])  # (n_in,)
        self.in_hi = np.array([v.range[1] for v in fis.inputs])  # (n_in,)
        off = [0]
        mf_input: list[int] = []
        for i, var in enumerate(fis.inputs):
            mf_input += [i] * len(var.mfs)
            off.append(off[-1] + len(var.mfs))
        self.in_off = np.array(off, dtype=np.int64)  # (n_in + 1,)
        self.mf_input = np.array(mf_input, dtype=np.int64)  # (M,)
        self.mfs = [mf for var in fis.inputs for mf in var.mfs]
        self.n_mf = len(self.mfs)
        # MFs the kernel cannot evaluate itself come precomputed in a (frames, n_tab) table.
        self.tab_mfs = [m for m, mf in enumerate(self.mfs) if mf.type not in KERNEL_MF]

    def _col(self, i: int, code: int) -> int:
        """Column of input i's term ``code`` in the numpy term table [mu, 1 - mu, 1, 0]."""
        m = int(self.in_off[i]) + abs(code) - 1
        return m if code > 0 else self.n_mf + m

    def _build_rules(self) -> None:
        fis = self.fis
        one, zero = 2 * self.n_mf, 2 * self.n_mf + 1
        self.w = np.array([r.weight for r in fis.rules])  # (R,)
        self.and_rules = np.array(
            [k for k, r in enumerate(fis.rules) if r.connection == 1], dtype=np.int64
        )
        self.or_rules = np.array(
            [k for k, r in enumerate(fis.rules) if r.connection == 2], dtype=np.int64
        )
        # Padded term-column indices per rule, in input order (the fold order of fis.c);
        # padding is the neutral element (1 for AND, 0 for OR), which folds exactly.
        self.idx_and = self._term_index(self.and_rules, one)  # (R_and, K)
        self.idx_or = self._term_index(self.or_rules, zero)  # (R_or, K)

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
        self.mid = np.array([(v.range[0] + v.range[1]) / 2.0 for v in fis.outputs])
        # Sets per output: every positive MF (index k-1), then the NOT sets rules use.
        self.sets: list[list[tuple[int, bool]]] = []
        self.G: list[Array] = []  # per output (S_o, points)
        self.cons = np.full((self.n_rules, self.n_outputs), -1, dtype=np.int64)  # local set
        for o, var in enumerate(fis.outputs):
            sets = [(k, False) for k in range(1, len(var.mfs) + 1)]
            for r, rule in enumerate(fis.rules):
                c = rule.consequent[o]
                if c < 0 and (-c, True) not in sets:
                    sets.append((-c, True))
                if c != 0:
                    self.cons[r, o] = sets.index((abs(c), c < 0))
            y = self.grids[o]
            rows = []
            for k, neg in sets:
                mf = var.mfs[k - 1]
                g = evaluate_mf(mf.type, mf.params, y)
                rows.append(1.0 - g if neg else g)
            self.sets.append(sets)
            self.G.append(np.array(rows).reshape(len(sets), self.points))
        self.n_pos = sum(len(v.mfs) for v in fis.outputs)
        self.pos_off = np.cumsum([0] + [len(v.mfs) for v in fis.outputs])
        imp_codes = {"min": 0, "prod": 1}
        self.imp = imp_codes.get(fis.imp_method, 0)
        self.agg = _AGG_CODES.get(fis.agg_method, 0)
        self.defuzz = _DEFUZZ_CODES[fis.defuzz_method]

    def _build_sugeno_outputs(self) -> None:
        fis = self.fis
        self.grids = tuple(np.empty(0) for _ in fis.outputs)
        self.mid = np.array([(v.range[0] + v.range[1]) / 2.0 for v in fis.outputs])
        self.cons = np.array(
            [[c - 1 for c in r.consequent] for r in fis.rules], dtype=np.int64
        ).reshape(self.n_rules, self.n_outputs)  # -1 = no consequent
        # z = coef @ x + bias, evaluated as fis.c does: sequential sum, then + bias.
        self.coef: list[Array] = []
        self.bias: list[Array] = []
        for var in fis.outputs:
            coef = np.zeros((len(var.mfs), self.n_inputs))
            bias = np.zeros(len(var.mfs))
            for k, mf in enumerate(var.mfs):
                if mf.type == "constant":
                    bias[k] = mf.params[0]
                else:
                    coef[k] = mf.params[:-1]
                    bias[k] = mf.params[-1]
            self.coef.append(coef)
            self.bias.append(bias)
        self.wtsum = fis.defuzz_method == "wtsum"
        self.n_pos = sum(len(v.mfs) for v in fis.outputs)
        self.pos_off = np.cumsum([0] + [len(v.mfs) for v in fis.outputs])

    def kernel_args(self, layout: tuple[tuple[str, str], ...]) -> tuple[NDArray[np.generic], ...]:
        """Pack the system into the (hdr, ib, fb, ub) arrays of the kernel, in the order of
        its ``layout`` (``_kernel.LAYOUT``)."""
        fis = self.fis
        n_mf = self.n_mf
        i64 = np.int64
        a: dict[str, ArrayLike] = {
            "in_lo": self.in_lo,
            "in_hi": self.in_hi,
            "in_off": self.in_off,
            "rule_w": self.w,
        }
        a["mf_type"] = [KERNEL_MF.get(mf.type, 2) for mf in self.mfs]
        mf_col = np.full(n_mf, -1, dtype=i64)
        mf_col[self.tab_mfs] = np.arange(len(self.tab_mfs))
        a["mf_col"] = mf_col
        mf_par = np.zeros((n_mf, 4))
        for m, mf in enumerate(self.mfs):
            if mf.type in KERNEL_MF:
                mf_par[m, : len(mf.params)] = mf.params
        a["mf_par"] = mf_par
        # Bitsets over the AND rules; zero-weight rules are never valid (they never fire).
        and_rules = [int(k) for k in self.and_rules]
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
                    pos[int(self.in_off[i]) + c - 1, word] |= b
                else:
                    neg[int(self.in_off[i]) - c - 1, word] |= b
        a.update(valid=valid, dc_mask=dc, pos_mask=pos, neg_mask=neg)
        a["has_neg"] = [int(neg[m].any()) for m in range(n_mf)]
        cells = self._cells(dc, pos, neg)
        a.update(cells)
        # Scan the inputs that constrain some rule, those with the most MFs first.
        rel = [i for i in range(self.n_inputs) if not np.array_equal(dc[i] & valid, valid)]
        rel.sort(key=lambda i: -(int(self.in_off[i + 1]) - int(self.in_off[i])))
        cell_mode = set(cells["cell_inputs"])  # type: ignore[arg-type]
        a["rel_cells"] = np.array([i for i in rel if i in cell_mode], dtype=i64)
        a["rel_generic"] = np.array([i for i in rel if i not in cell_mode], dtype=i64)
        a["and_rule"] = np.array(and_rules, dtype=i64)
        a["or_rule"] = np.array(
            [int(k) for k in self.or_rules if fis.rules[k].weight > 0.0], dtype=i64
        )
        # Compact antecedent terms in input order, as columns of the kernel's [mu, 1 - mu].
        ant_off = [0]
        ant_mf: list[int] = []
        for rule in fis.rules:
            for i, c in enumerate(rule.antecedent):
                if c != 0:
                    ant_mf.append(int(self.in_off[i]) + abs(c) - 1 + (n_mf if c < 0 else 0))
            ant_off.append(len(ant_mf))
        a.update(ant_off=ant_off, ant_mf=np.array(ant_mf, dtype=i64))
        # Output sets, numbered across outputs.
        set_off = np.cumsum([0] + [len(s) for s in self.sets]).astype(i64)
        a["set_off"] = set_off
        a["cons"] = np.where(self.cons >= 0, self.cons + set_off[:-1][None, :], -1)
        a["set_pos_col"] = np.array(
            [
                self.pos_off[o] + k - 1 if not negated else -1
                for o, sets in enumerate(self.sets)
                for k, negated in sets
            ],
            dtype=i64,
        )
        G = np.concatenate(self.G, axis=0)  # (S, P)
        nz = G > 0.0
        has = nz.any(axis=1)
        a["G"] = G
        a["sup_lo"] = np.where(has, nz.argmax(axis=1), 0)
        a["sup_hi"] = np.where(has, self.points - nz[:, ::-1].argmax(axis=1), 0)
        a["Y"] = np.array(self.grids).reshape(self.n_outputs, self.points)
        a["mid"] = self.mid
        and_codes = {"min": 0, "prod": 1}
        or_codes = {"max": 0, "probor": 1}
        a["methods"] = [
            and_codes.get(fis.and_method, 0),
            or_codes.get(fis.or_method, 0),
            self.imp,
            self.agg,
            self.defuzz,
        ]
        return _pack(a, layout)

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
            m0 = int(self.in_off[i])
            ok = all(mf.type in KERNEL_MF for mf in var.mfs)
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
