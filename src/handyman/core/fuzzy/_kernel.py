"""Compiled Mamdani kernels (numba), used by :class:`handyman.core.fuzzy.engine.Engine`.

This module imports numba at import time; the engine imports it lazily, only when the
``numba`` backend is selected. The kernels compute exactly what the pure-numpy path in
``engine.py`` computes, in the same floating-point order (sequential folds and sums as in
MathWorks' legacy ``fis.c``), so the two paths agree bit for bit. They skip work that
cannot change the result:

* **Cells.** For an input whose MFs are all ``trimf``/``trapmf``, the sorted breakpoints
  (every a, b, c, d) cut the axis into cells: each breakpoint is a cell, and so is each
  open interval between two. Inside an open cell every MF is exactly 0, exactly 1, or
  one linear flank, so per cell the engine precomputes the constant degrees, the flank
  formulas still to evaluate (typically 2) and the bitset of AND rules whose term on
  this input can be non-zero. A frame needs one branch-free count per input to find its
  cell; a bitwise AND over the inputs leaves the rules that can fire.
* **Other MF types** arrive precomputed by numpy in the ``mux`` table (so transcendental
  functions come from the same library in both paths) and use per-MF bitsets.
* **Zero rules are never folded**, and with ``max`` aggregation only the grid points
  inside the support of an output set with non-zero strength are visited. The sums run
  over the touched span only: the rest is 0.0, and adding 0.0 is exact.

The system is packed into four arrays to keep the call overhead low: ``hdr`` holds
(start, stop, rows, cols) of each named sub-array in ``ib`` (int64), ``fb`` (float64)
or ``ub`` (uint64), 2-D tables stored flat in row-major order. The slices are written
out inline (a helper call per view makes numba's type inference several times slower).
:data:`LAYOUT` names the sub-arrays in order and ``Engine._numba_args`` fills them.
W = 64-bit words per AND-rule bitset, M = input MFs, S = output sets, P = grid points,
C = cells over all inputs.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros
from numpy.typing import NDArray

__all__ = ["LAYOUT", "mamdani_block"]

#: (name, buffer) of every packed sub-array, in header order. Shapes:
LAYOUT: tuple[tuple[str, str], ...] = (
    ("in_lo", "f"),  # (n_in,) input ranges
    ("in_hi", "f"),  # (n_in,)
    ("in_off", "i"),  # (n_in + 1,) first MF of each input
    ("cell_inputs", "i"),  # inputs whose MFs are all trimf/trapmf (cell mode)
    ("generic_inputs", "i"),  # the other inputs (per-MF evaluation)
    ("mf_type", "i"),  # (M,) 0 trimf, 1 trapmf, 2 from the mux table
    ("mf_col", "i"),  # (M,) mux column, or -1
    ("mf_par", "f"),  # (M, 4) trimf/trapmf parameters
    ("has_neg", "i"),  # (M,) 1 if some AND rule uses NOT of this MF
    ("bp_off", "i"),  # (n_in + 1,) breakpoints of input i: bp[bp_off[i]:bp_off[i+1]]
    ("bp", "f"),  # sorted unique breakpoints
    ("bp_inv", "f"),  # (n_in,) (K - 1) / (last - first breakpoint), 0 if K < 2
    ("cell_off", "i"),  # (n_in + 1,) input i has cells cell_off[i] .. (2 K_i + 1 of them)
    ("nz_off", "i"),  # (C + 1,) non-zero constant degrees of cell c: nz[nz_off[c]:nz_off[c+1]]
    ("nz_mf", "i"),  # MF index
    ("nz_val", "f"),  # its (constant) degree in the cell
    ("cell_mask", "u"),  # (C, W) AND rules whose term on this input can be non-zero
    ("ev_off", "i"),  # (C + 1,) flank formulas of cell c: ev[ev_off[c]:ev_off[c+1]]
    ("ev_mf", "i"),  # MF index; its degree is (ev_s * (x - ev_p)) / ev_q
    ("ev_s", "f"),
    ("ev_p", "f"),
    ("ev_q", "f"),
    ("rel_cells", "i"),  # cell-mode inputs that constrain an AND rule, most selective first
    ("rel_generic", "i"),  # generic inputs that constrain an AND rule
    ("valid", "u"),  # (W,) AND rules with a non-zero weight
    ("dc_mask", "u"),  # (n_in, W) AND rules with don't-care on input i
    ("pos_mask", "u"),  # (M, W) AND rules with term +m
    ("neg_mask", "u"),  # (M, W) AND rules with term NOT m
    ("and_rule", "i"),  # (n_and,) rule index of bit a
    ("or_rule", "i"),  # (n_or,) OR rules with a non-zero weight
    ("ant_off", "i"),  # (R + 1,) compact antecedent terms of each rule, in input order
    ("ant_mf", "i"),  # term column in [mu, 1 - mu]: m, or M + m for NOT m
    ("rule_w", "f"),  # (R,)
    ("cons", "i"),  # (R, n_out) global output set, or -1
    ("set_off", "i"),  # (n_out + 1,)
    ("set_pos_col", "i"),  # (S,) column in the set-strength output, or -1 for NOT sets
    ("G", "f"),  # (S, P) output sets on the grid
    ("sup_lo", "i"),  # (S,) grid span [sup_lo, sup_hi) where G > 0
    ("sup_hi", "i"),
    ("Y", "f"),  # (n_out, P) grids
    ("mid", "f"),  # (n_out,) mid-range values
    ("methods", "i"),  # (5,) and, or, imp, agg, defuzz codes (see below)
)
# Header rows of the sub-arrays (compile-time constants for numba).
K_IN_LO = 0
K_IN_HI = 1
K_IN_OFF = 2
K_CELL_INPUTS = 3
K_GENERIC_INPUTS = 4
K_MF_TYPE = 5
K_MF_COL = 6
K_MF_PAR = 7
K_HAS_NEG = 8
K_BP_OFF = 9
K_BP = 10
K_BP_INV = 11
K_CELL_OFF = 12
K_NZ_OFF = 13
K_NZ_MF = 14
K_NZ_VAL = 15
K_CELL_MASK = 16
K_EV_OFF = 17
K_EV_MF = 18
K_EV_S = 19
K_EV_P = 20
K_EV_Q = 21
K_REL_CELLS = 22
K_REL_GENERIC = 23
K_VALID = 24
K_DC_MASK = 25
K_POS_MASK = 26
K_NEG_MASK = 27
K_AND_RULE = 28
K_OR_RULE = 29
K_ANT_OFF = 30
K_ANT_MF = 31
K_RULE_W = 32
K_CONS = 33
K_SET_OFF = 34
K_SET_POS_COL = 35
K_G = 36
K_SUP_LO = 37
K_SUP_HI = 38
K_Y = 39
K_MID = 40
K_METHODS = 41

# methods: AND 0 min / 1 prod; OR 0 max / 1 probor; IMP 0 min / 1 prod;
# AGG 0 max / 1 sum / 2 probor; defuzz 0 centroid / 1 bisector / 2 mom / 3 som / 4 lom.

FLAG_NO_RULE = 1
FLAG_EMPTY_SET = 2
TRI = 0
TRAP = 1

_ONE = np.uint64(1)
_ZERO = np.uint64(0)

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
U64 = NDArray[np.uint64]
I8 = NDArray[np.int8]


@njit(cache=True, error_model="numpy")
def _trimf(x: float, a: float, b: float, c: float) -> float:
    # Same cases as membership.trimf (fis.c): 1 at the peak, linear flanks, 0 elsewhere.
    if x == b:
        return 1.0
    if a < x and x < b:
        return (x - a) / (b - a)
    if b < x and x < c:
        return (c - x) / (c - b)
    return 0.0


@njit(cache=True, error_model="numpy")
def _trapmf(x: float, a: float, b: float, c: float, d: float) -> float:
    if x < a:
        y1 = 0.0
    elif x < b:
        y1 = (x - a) / (b - a)
    else:
        y1 = 1.0
    if x > d:
        y2 = 0.0
    elif x > c:
        y2 = (d - x) / (d - c)
    else:
        y2 = 1.0
    return y1 if y1 < y2 else y2


@njit(cache=True, error_model="numpy", nogil=True)
def mamdani_block(
    X: F64,
    MUX: F64,
    start: int,
    stop: int,
    hdr: I64,
    ib: I64,
    fb: F64,
    ub: U64,
    out: F64,
    flags: I8,
    n_oor: I64,
    fpos: F64,
    want_fpos: bool,
) -> int:
    """Evaluate frames start..stop-1 of X (n, n_in) into out/flags (n, n_out) and n_oor (n,).

    n_oor[k] is the number of inputs of frame k out of range, or -1 if one is not finite
    (then out[k] is left unset). fpos (n, n_out_mfs) receives the set strengths when
    want_fpos. Returns the number of frames with an output set to mid-range.

    Serial and without the GIL: the engine runs chunks of a batch on a few threads at
    once (they write disjoint rows). The views and scratch buffers are made once here,
    not per frame: every array view costs reference-count updates that would dominate
    the frame time.
    """
    in_lo = fb[hdr[K_IN_LO, 0] : hdr[K_IN_LO, 1]]
    in_hi = fb[hdr[K_IN_HI, 0] : hdr[K_IN_HI, 1]]
    in_off = ib[hdr[K_IN_OFF, 0] : hdr[K_IN_OFF, 1]]
    cell_inputs = ib[hdr[K_CELL_INPUTS, 0] : hdr[K_CELL_INPUTS, 1]]
    generic_inputs = ib[hdr[K_GENERIC_INPUTS, 0] : hdr[K_GENERIC_INPUTS, 1]]
    mf_type = ib[hdr[K_MF_TYPE, 0] : hdr[K_MF_TYPE, 1]]
    mf_col = ib[hdr[K_MF_COL, 0] : hdr[K_MF_COL, 1]]
    mf_par = fb[hdr[K_MF_PAR, 0] : hdr[K_MF_PAR, 1]]
    has_neg = ib[hdr[K_HAS_NEG, 0] : hdr[K_HAS_NEG, 1]]
    bp_off = ib[hdr[K_BP_OFF, 0] : hdr[K_BP_OFF, 1]]
    bp = fb[hdr[K_BP, 0] : hdr[K_BP, 1]]
    bp_inv = fb[hdr[K_BP_INV, 0] : hdr[K_BP_INV, 1]]
    cell_off = ib[hdr[K_CELL_OFF, 0] : hdr[K_CELL_OFF, 1]]
    nz_off = ib[hdr[K_NZ_OFF, 0] : hdr[K_NZ_OFF, 1]]
    nz_mf = ib[hdr[K_NZ_MF, 0] : hdr[K_NZ_MF, 1]]
    nz_val = fb[hdr[K_NZ_VAL, 0] : hdr[K_NZ_VAL, 1]]
    cell_mask = ub[hdr[K_CELL_MASK, 0] : hdr[K_CELL_MASK, 1]]
    ev_off = ib[hdr[K_EV_OFF, 0] : hdr[K_EV_OFF, 1]]
    ev_mf = ib[hdr[K_EV_MF, 0] : hdr[K_EV_MF, 1]]
    ev_s = fb[hdr[K_EV_S, 0] : hdr[K_EV_S, 1]]
    ev_p = fb[hdr[K_EV_P, 0] : hdr[K_EV_P, 1]]
    ev_q = fb[hdr[K_EV_Q, 0] : hdr[K_EV_Q, 1]]
    rel_cells = ib[hdr[K_REL_CELLS, 0] : hdr[K_REL_CELLS, 1]]
    rel_generic = ib[hdr[K_REL_GENERIC, 0] : hdr[K_REL_GENERIC, 1]]
    valid = ub[hdr[K_VALID, 0] : hdr[K_VALID, 1]]
    dc_mask = ub[hdr[K_DC_MASK, 0] : hdr[K_DC_MASK, 1]]
    pos_mask = ub[hdr[K_POS_MASK, 0] : hdr[K_POS_MASK, 1]]
    neg_mask = ub[hdr[K_NEG_MASK, 0] : hdr[K_NEG_MASK, 1]]
    and_rule = ib[hdr[K_AND_RULE, 0] : hdr[K_AND_RULE, 1]]
    or_rule = ib[hdr[K_OR_RULE, 0] : hdr[K_OR_RULE, 1]]
    ant_off = ib[hdr[K_ANT_OFF, 0] : hdr[K_ANT_OFF, 1]]
    ant_mf = ib[hdr[K_ANT_MF, 0] : hdr[K_ANT_MF, 1]]
    rule_w = fb[hdr[K_RULE_W, 0] : hdr[K_RULE_W, 1]]
    cons = ib[hdr[K_CONS, 0] : hdr[K_CONS, 1]]
    set_off = ib[hdr[K_SET_OFF, 0] : hdr[K_SET_OFF, 1]]
    set_pos_col = ib[hdr[K_SET_POS_COL, 0] : hdr[K_SET_POS_COL, 1]]
    G = fb[hdr[K_G, 0] : hdr[K_G, 1]]
    sup_lo = ib[hdr[K_SUP_LO, 0] : hdr[K_SUP_LO, 1]]
    sup_hi = ib[hdr[K_SUP_HI, 0] : hdr[K_SUP_HI, 1]]
    Y = fb[hdr[K_Y, 0] : hdr[K_Y, 1]]
    mid = fb[hdr[K_MID, 0] : hdr[K_MID, 1]]
    methods = ib[hdr[K_METHODS, 0] : hdr[K_METHODS, 1]]
    # Row strides of the 2-D tables (stored flat, row-major).
    n_words = valid.shape[0]
    n_out = out.shape[1]
    n_pts = hdr[K_Y, 3]
    n_in = X.shape[1]
    n_rules = rule_w.shape[0]
    n_mf = mf_type.shape[0]
    mu = np.zeros(2 * n_mf)  # degrees of the input MFs, then 1 - degree (NOT terms)
    any_not = ant_mf.shape[0] > 0 and ant_mf.max() >= n_mf
    alive = np.empty(n_words, dtype=np.uint64)
    acc = np.empty(n_words, dtype=np.uint64)
    fired_idx = np.empty(n_rules, dtype=np.int64)
    fired_f = np.empty(n_rules)
    F = np.empty(hdr[K_G, 2])  # strength per output set
    A = np.empty(n_pts)  # aggregated set
    cell_of = np.empty(n_in, dtype=np.int64)  # cell of each cell-mode input
    touched = np.empty(n_mf, dtype=np.int64)  # degrees written for this frame
    mask_row = np.empty(n_in, dtype=np.int64)  # offset of each scanned cell's bitset
    and_m = methods[0]
    or_m = methods[1]
    imp_m = methods[2]
    agg_m = methods[3]
    dfz = methods[4]
    n_and = and_rule.shape[0]
    n_or = or_rule.shape[0]

    n_mid = 0
    for row in range(start, stop):
        n_bad = 0
        finite = True
        for i in range(n_in):
            xi = X[row, i]
            if not (in_lo[i] <= xi <= in_hi[i]):  # NaN fails this test too
                if np.isfinite(xi):
                    n_bad += 1
                else:
                    finite = False
        if not finite:
            n_oor[row] = -1
            continue
        n_oor[row] = n_bad

        # Cell of each cell-mode input: 2t is the open interval below breakpoint t,
        # 2t + 1 is breakpoint t itself. The count of breakpoints below x is guessed from
        # the mean spacing, then corrected by exact comparisons (evenly spaced
        # breakpoints, the usual MF partitions, need no correction). Inline on purpose:
        # passing arrays to a helper costs reference-count updates on every call.
        for ii in range(cell_inputs.shape[0]):
            i = cell_inputs[ii]
            xi = X[row, i]
            lo = bp_off[i]
            nbp = bp_off[i + 1] - lo
            below = 0
            if nbp > 0:
                below = int(min(max((xi - bp[lo]) * bp_inv[i] + 1.0, 0.0), float(nbp)))
                while below > 0 and bp[lo + below - 1] >= xi:
                    below -= 1
                while below < nbp and bp[lo + below] < xi:
                    below += 1
            c = cell_off[i] + 2 * below
            if below < nbp and bp[lo + below] == xi:
                c += 1
            cell_of[i] = c

        # Pass 1: which AND rules can fire (every term non-zero)? Cell-mode inputs first.
        # Word by word, so that the word stays in a register and a zero word stops early.
        any_alive = _ZERO
        if n_and > 0:
            n_rel = rel_cells.shape[0]
            for ii in range(n_rel):
                mask_row[ii] = cell_of[rel_cells[ii]] * n_words
            for w in range(n_words):
                word = valid[w]
                for ii in range(n_rel):
                    word &= cell_mask[mask_row[ii] + w]
                    if word == _ZERO:
                        break
                alive[w] = word
                any_alive |= word
            for ii in range(rel_generic.shape[0]):
                if any_alive == _ZERO:
                    break
                i = rel_generic[ii]
                xi = X[row, i]
                for w in range(n_words):
                    acc[w] = dc_mask[i * n_words + w]
                for m in range(in_off[i], in_off[i + 1]):
                    t = mf_type[m]
                    if t == TRI:
                        v = _trimf(xi, mf_par[4 * m], mf_par[4 * m + 1], mf_par[4 * m + 2])
                    elif t == TRAP:
                        v = _trapmf(
                            xi,
                            mf_par[4 * m],
                            mf_par[4 * m + 1],
                            mf_par[4 * m + 2],
                            mf_par[4 * m + 3],
                        )
                    else:
                        v = MUX[row, mf_col[m]]
                    if v > 0.0:
                        for w in range(n_words):
                            acc[w] |= pos_mask[m * n_words + w]
                    if has_neg[m] != 0 and v < 1.0:
                        for w in range(n_words):
                            acc[w] |= neg_mask[m * n_words + w]
                any_alive = _ZERO
                for w in range(n_words):
                    alive[w] &= acc[w]
                    any_alive |= alive[w]

        # Pass 2: degrees of every input MF, needed only if some rule can fire.
        n_touched = 0
        if any_alive != _ZERO or n_or > 0:
            # Cell-mode degrees not written here are 0: mu is kept zeroed between frames.
            for ii in range(cell_inputs.shape[0]):
                i = cell_inputs[ii]
                xi = X[row, i]
                c = cell_of[i]
                for e in range(nz_off[c], nz_off[c + 1]):
                    m = nz_mf[e]
                    mu[m] = nz_val[e]
                    touched[n_touched] = m
                    n_touched += 1
                for e in range(ev_off[c], ev_off[c + 1]):
                    m = ev_mf[e]
                    mu[m] = (ev_s[e] * (xi - ev_p[e])) / ev_q[e]
                    touched[n_touched] = m
                    n_touched += 1
            for ii in range(generic_inputs.shape[0]):
                i = generic_inputs[ii]
                xi = X[row, i]
                for m in range(in_off[i], in_off[i + 1]):
                    t = mf_type[m]
                    if t == TRI:
                        mu[m] = _trimf(xi, mf_par[4 * m], mf_par[4 * m + 1], mf_par[4 * m + 2])
                    elif t == TRAP:
                        mu[m] = _trapmf(
                            xi,
                            mf_par[4 * m],
                            mf_par[4 * m + 1],
                            mf_par[4 * m + 2],
                            mf_par[4 * m + 3],
                        )
                    else:
                        mu[m] = MUX[row, mf_col[m]]
            if any_not:
                for m in range(n_mf):
                    mu[n_mf + m] = 1.0 - mu[m]

        n_fired = 0
        if any_alive != _ZERO:
            for w in range(n_words):
                bits = alive[w]
                while bits != _ZERO:
                    a = w * 64 + np.int64(trailing_zeros(bits))  # type: ignore[call-arg]
                    bits &= bits - _ONE
                    r = and_rule[a]
                    t0 = ant_off[r]
                    t1 = ant_off[r + 1]
                    if and_m == 0:
                        # min is exact in any order: two chains halve the latency.
                        v = 1.0
                        v2 = 1.0
                        t = t0
                        while t + 1 < t1:
                            v = min(v, mu[ant_mf[t]])
                            v2 = min(v2, mu[ant_mf[t + 1]])
                            t += 2
                        if t < t1:
                            v = min(v, mu[ant_mf[t]])
                        v = min(v, v2)
                    else:
                        v = 1.0
                        for t in range(t0, t1):
                            v = v * mu[ant_mf[t]]
                    f = rule_w[r] * v
                    if f > 0.0:
                        fired_idx[n_fired] = r
                        fired_f[n_fired] = f
                        n_fired += 1

        for q in range(n_or):
            r = or_rule[q]
            v = 0.0
            for t in range(ant_off[r], ant_off[r + 1]):
                term = mu[ant_mf[t]]
                if or_m == 0:
                    if term > v:
                        v = term
                else:
                    v = v + term - v * term
            f = rule_w[r] * v
            if f > 0.0:
                fired_idx[n_fired] = r
                fired_f[n_fired] = f
                n_fired += 1

        for q in range(n_touched):  # back to all-zero for the next frame
            mu[touched[q]] = 0.0

        if agg_m != 0:
            # sum/probor are order-sensitive: restore rule order (AND and OR lists interleave).
            for q in range(1, n_fired):
                ri = fired_idx[q]
                fi = fired_f[q]
                k = q - 1
                while k >= 0 and fired_idx[k] > ri:
                    fired_idx[k + 1] = fired_idx[k]
                    fired_f[k + 1] = fired_f[k]
                    k -= 1
                fired_idx[k + 1] = ri
                fired_f[k + 1] = fi

        frame_mid = False
        for o in range(n_out):
            s0 = set_off[o]
            s1 = set_off[o + 1]
            for s in range(s0, s1):
                F[s] = 0.0
            for q in range(n_fired):
                s = cons[fired_idx[q] * n_out + o]
                if s >= 0 and fired_f[q] > F[s]:
                    F[s] = fired_f[q]
            if want_fpos:
                for s in range(s0, s1):
                    c = set_pos_col[s]
                    if c >= 0:
                        fpos[row, c] = F[s]
            flags[row, o] = 0
            if n_fired == 0:
                out[row, o] = mid[o]
                flags[row, o] = FLAG_NO_RULE
                frame_mid = True
                continue

            jlo = n_pts
            jhi = 0
            if agg_m == 0:
                for s in range(s0, s1):
                    if F[s] > 0.0:
                        jlo = min(jlo, sup_lo[s])
                        jhi = max(jhi, sup_hi[s])
                for j in range(jlo, jhi):
                    A[j] = 0.0
                for s in range(s0, s1):
                    fs = F[s]
                    if fs > 0.0:
                        for j in range(sup_lo[s], sup_hi[s]):
                            g = G[s * n_pts + j]
                            v = (fs if fs < g else g) if imp_m == 0 else fs * g
                            if v > A[j]:
                                A[j] = v
            else:
                for j in range(n_pts):
                    A[j] = 0.0
                for q in range(n_fired):
                    s = cons[fired_idx[q] * n_out + o]
                    if s < 0:
                        continue
                    fr = fired_f[q]
                    jlo = min(jlo, sup_lo[s])
                    jhi = max(jhi, sup_hi[s])
                    for j in range(sup_lo[s], sup_hi[s]):
                        g = G[s * n_pts + j]
                        v = (fr if fr < g else g) if imp_m == 0 else fr * g
                        if agg_m == 1:
                            A[j] = A[j] + v
                        else:
                            A[j] = A[j] + v - A[j] * v

            y0 = o * n_pts
            res = mid[o]
            empty = True
            if jlo < jhi:
                if dfz == 0:
                    den = 0.0
                    num = 0.0
                    for j in range(jlo, jhi):
                        den += A[j]
                        num += A[j] * Y[y0 + j]
                    if den != 0.0:
                        res = num / den
                        empty = False
                elif dfz == 1:
                    area = 0.0
                    for j in range(jlo, jhi):
                        area += A[j]
                    if area != 0.0:
                        half = area / 2.0
                        sub = 0.0
                        jb = jhi - 1
                        for j in range(jlo, jhi):
                            sub += A[j]
                            if sub >= half:
                                jb = j
                                break
                        res = Y[y0 + jb]
                        empty = False
                else:
                    mx = 0.0
                    for j in range(jlo, jhi):
                        if A[j] > mx:
                            mx = A[j]
                    if mx != 0.0:
                        empty = False
                        if dfz == 2:
                            tot = 0.0
                            cnt = 0
                            for j in range(jlo, jhi):
                                if A[j] == mx:
                                    tot += Y[y0 + j]
                                    cnt += 1
                            res = tot / cnt
                        elif dfz == 3:
                            best = np.inf
                            for j in range(jlo, jhi):
                                if A[j] == mx and abs(Y[y0 + j]) < best:
                                    best = abs(Y[y0 + j])
                                    res = Y[y0 + j]
                        else:
                            best = -1.0
                            for j in range(jlo, jhi):
                                if A[j] == mx and abs(Y[y0 + j]) > best:
                                    best = abs(Y[y0 + j])
                                    res = Y[y0 + j]
            out[row, o] = res
            if empty:
                flags[row, o] = FLAG_EMPTY_SET
                frame_mid = True
        n_mid += frame_mid
    return n_mid
