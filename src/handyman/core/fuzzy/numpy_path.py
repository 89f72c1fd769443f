"""The pure-numpy evaluation path: every FIS type, vectorised over frames.

Each function takes the :class:`~handyman.core.fuzzy.tables.Tables` of a system and frames
or per-frame arrays, and computes what ``fis.c`` computes in the same floating-point order
(folds in input order, sums sequential over rules and grid points), so that its numbers are
those of the numba kernel bit for bit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .membership import evaluate_mf
from .tables import FLAG_EMPTY_SET, FLAG_NO_RULE, Array, Tables

__all__ = ["evaluate", "fuzzify", "set_strengths", "strengths"]

_CHUNK = 512  # frames per numpy pass: keeps the (rules x frames) temporaries in cache


def fuzzify(t: Tables, F: Array) -> Array:
    """(n, M) degree of every input MF."""
    MU = np.empty((F.shape[0], t.n_mf))
    for m, mf in enumerate(t.mfs):
        MU[:, m] = evaluate_mf(mf.type, mf.params, F[:, t.mf_input[m]])
    return MU


def strengths(t: Tables, MU: Array) -> Array:
    """(n, R) weighted firing strengths, folded in input order as fis.c does."""
    n, M = MU.shape
    # Term table, term-major so that gathering a rule's term is a contiguous row copy.
    T = np.empty((2 * M + 2, n))  # rows: mu | 1 - mu | 1 | 0
    T[:M] = MU.T
    T[M : 2 * M] = 1.0 - MU.T
    T[2 * M] = 1.0
    T[2 * M + 1] = 0.0
    f = np.zeros((t.n_rules, n))
    is_min = t.fis.and_method != "prod"
    is_max = t.fis.or_method != "probor"
    if t.and_rules.size:
        idx = t.idx_and  # (R_and, K)
        acc = T[idx[:, 0]]  # (R_and, n)
        for k in range(1, idx.shape[1]):
            b = T[idx[:, k]]
            acc = np.minimum(acc, b) if is_min else acc * b
        f[t.and_rules] = t.w[t.and_rules, None] * acc
    if t.or_rules.size:
        idx = t.idx_or
        acc = T[idx[:, 0]]
        for k in range(1, idx.shape[1]):
            b = T[idx[:, k]]
            acc = np.maximum(acc, b) if is_max else acc + b - acc * b
        f[t.or_rules] = t.w[t.or_rules, None] * acc
    return f.T


def set_strengths(t: Tables, f: Array) -> Array:
    """(n, n_out_mfs) max strength of the rules concluding each (positive) set."""
    fpos = np.zeros((f.shape[0], t.n_pos))
    for r, rule in enumerate(t.fis.rules):
        for o, c in enumerate(rule.consequent):
            if c > 0:
                col = t.pos_off[o] + c - 1
                fpos[:, col] = np.maximum(fpos[:, col], f[:, r])
    return fpos


def evaluate(
    t: Tables, F: Array, *, keep_sets: bool = False, keep_strengths: bool = False
) -> tuple[Array, NDArray[np.int8], list[Array], Array]:
    """Outputs (n, n_out), flags (n, n_out), if asked the aggregated sets of the last
    chunk (one (points, n_chunk) array per output) and the rule strengths (n, R)."""
    n = F.shape[0]
    out = np.empty((n, t.n_outputs))
    flags = np.zeros((n, t.n_outputs), dtype=np.int8)
    kept = np.empty((n if keep_strengths else 0, t.n_rules))
    sets: list[Array] = []
    for s in range(0, n, _CHUNK):
        chunk = F[s : s + _CHUNK]
        f = strengths(t, fuzzify(t, chunk))
        if keep_strengths:
            kept[s : s + _CHUNK] = f
        if t.mamdani:
            o_, fl, A = _mamdani_chunk(t, f)
            if keep_sets:
                sets = A
        else:
            o_, fl = _sugeno_chunk(t, chunk, f)
            if keep_sets:
                sets = [np.empty((0, chunk.shape[0])) for _ in range(t.n_outputs)]
        out[s : s + _CHUNK] = o_
        flags[s : s + _CHUNK] = fl
    return out, flags, sets, kept


def _mamdani_chunk(t: Tables, f: Array) -> tuple[Array, NDArray[np.int8], list[Array]]:
    n = f.shape[0]
    P = t.points
    fired = (f > 0.0).any(axis=1)  # (n,) == (sum of strengths != 0)
    out = np.empty((n, t.n_outputs))
    flags = np.zeros((n, t.n_outputs), dtype=np.int8)
    aggregated = []
    imp_min = t.imp == 0
    for o in range(t.n_outputs):
        G = t.G[o]  # (S_o, P)
        cons = t.cons[:, o]
        At = np.zeros((P, n))  # aggregated set, grid-major
        if t.agg == 0:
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
                At = At + v if t.agg == 1 else At + v - At * v
        crisp, empty = _defuzz(t, At, t.grids[o])
        flags[~fired, o] = FLAG_NO_RULE
        flags[fired & empty, o] = FLAG_EMPTY_SET
        out[:, o] = np.where(flags[:, o] == 0, crisp, t.mid[o])
        aggregated.append(At)
    return out, flags, aggregated


def _defuzz(t: Tables, At: Array, y: Array) -> tuple[Array, NDArray[np.bool_]]:
    """Crisp value (n,) and emptiness (n,) of sets At (P, n) on grid y (P,).

    Sums are sequential over the grid (the order of fis.c and of the kernel).
    """
    n = At.shape[1]
    method = t.defuzz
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


def _sugeno_chunk(t: Tables, F: Array, f: Array) -> tuple[Array, NDArray[np.int8]]:
    n = F.shape[0]
    total_w = np.zeros(n)
    for r in range(t.n_rules):
        total_w = total_w + f[:, r]
    fired = total_w != 0.0
    out = np.empty((n, t.n_outputs))
    flags = np.zeros((n, t.n_outputs), dtype=np.int8)
    for o in range(t.n_outputs):
        coef, bias = t.coef[o], t.bias[o]
        z = np.zeros((n, coef.shape[0]))
        for i in range(t.n_inputs):
            z = z + F[:, i : i + 1] * coef[None, :, i]
        z = z + bias[None, :]
        total_wf = np.zeros(n)
        for r in range(t.n_rules):
            c = t.cons[r, o]
            if c >= 0:
                total_wf = total_wf + f[:, r] * z[:, c]
        crisp = total_wf if t.wtsum else total_wf / np.where(fired, total_w, 1.0)
        out[:, o] = np.where(fired, crisp, t.mid[o])
        flags[~fired, o] = FLAG_NO_RULE
    return out, flags
