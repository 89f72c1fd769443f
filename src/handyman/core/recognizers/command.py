"""The original HandyMan command algorithm (thesis 2.2, eq. 1; Lii et al. 2012): the baseline.

Each frame, every joint rate is classified as positive (+1), negative (-1) or still (0)
against a threshold in counts/s. Each manipulation type *i* is a rate pattern: joints
expected to move positively (P_i), negatively (N_i) and to stay still (Z_i). Its weight is

    fw_i = X·P_i − X·N_i − |X|·Z_i

with X the frame's classified rates; the type with the largest fw wins, if it reaches
``min_weight``. As in the original, the patterns use rates only: joint positions play no
part, which is why manipulation types that share joints drift into each other.

Patterns come from the gesture library so both recognisers see the same gestures. A
manipulation gesture gives two types, one per direction of its motion (the "12 possible
manipulation types" of the six DoF, plus pistol grip): P and N are the joints its fuzzy
rules test (``Motion.rates``), with their directions; Z are the joints any other
manipulation tests, less the joints this one moves (a moving joint is no evidence
against it).

Static gestures (standby, formations, grasps) have no rate pattern; the baseline
recognises them with the same posture rules as the fuzzy library, on frames where no
manipulation type reaches ``min_weight``.

Ties: the original takes MATLAB ``max``, the first maximum in library order. Such frames
are flagged ``ambiguous`` but, unlike the fuzzy recogniser, still report the winner
(``on_tie="none"`` reports nothing instead).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..features import ANGLE_INPUTS
from ..fuzzy.system import FIS
from ..gestures import MOTION_JOINTS, GestureLibrary
from .fuzzy import CODE_TOLERANCE, OneFrame, Recognizer, decide, decide_one

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..fuzzy.engine import Engine
    from ..fuzzy.pool import PoolMap

__all__ = ["CommandRecognizer", "RatePattern", "classify_rates", "rate_patterns"]


@dataclass(frozen=True)
class _Plan:
    """Per master state, what the one-frame path of :class:`CommandRecognizer` looks up.

    Attributes:
        allowed: indices of the patterns whose gesture is admissible, in library order.
        gesture_of: per pattern, its gesture's index.
        groups: (gesture index, its allowed patterns) for every allowed gesture.
        static_cols: indices of the admissible static gestures.
        engine: the posture engine of those static gestures (None: no rules).
    """

    allowed: tuple[int, ...]
    gesture_of: tuple[int, ...]
    groups: tuple[tuple[int, tuple[int, ...]], ...]
    static_cols: tuple[int, ...]
    engine: Engine | None


@dataclass(frozen=True)
class RatePattern:
    """One manipulation type of the command algorithm.

    Attributes:
        gesture: the library gesture it recognises.
        sign: +1 or -1, the direction of the gesture's motion this type stands for.
        positive: joints expected to move with a positive rate (P).
        negative: joints expected to move with a negative rate (N).
        still: joints expected to be still (Z).
    """

    gesture: str
    sign: int
    positive: tuple[str, ...]
    negative: tuple[str, ...]
    still: tuple[str, ...]

    def __str__(self) -> str:
        def part(tag: str, joints: tuple[str, ...]) -> str:
            return f"{tag}={{{','.join(joints)}}}"

        return (
            f"{self.gesture}{'+' if self.sign > 0 else '-'}: "
            f"{part('P', self.positive)} {part('N', self.negative)} {part('Z', self.still)}"
        )


def rate_patterns(library: GestureLibrary) -> tuple[RatePattern, ...]:
    """The command algorithm's manipulation types for ``library`` (see module docstring)."""
    manip = [g for g in library.gestures.values() if g.motion is not None]
    tested = {j for g in manip for j in g.motion.rates}  # type: ignore[union-attr]
    out = []
    for g in manip:
        motion = g.motion
        assert motion is not None  # filtered above
        moving = {j for j, _ in motion.joints}
        still = tuple(j for j in MOTION_JOINTS if j in tested - moving)
        for sign in (1, -1):
            pos = tuple(j for j in motion.rates if sign * motion.direction(j) > 0)
            neg = tuple(j for j in motion.rates if sign * motion.direction(j) < 0)
            out.append(RatePattern(g.name, sign, pos, neg, still))
    return tuple(out)


def classify_rates(
    F: NDArray[np.float64], threshold: float | NDArray[np.float64]
) -> NDArray[np.int8]:
    """(n, 22) features → (n, 12) rate classes: +1 above ``threshold``, -1 below its
    negative, 0 in between (``threshold`` in counts/s, scalar or one per rate joint)."""
    R = F[:, len(ANGLE_INPUTS) :]  # (n, 12) rates in MOTION_JOINTS order
    th = np.broadcast_to(np.asarray(threshold, dtype=np.float64), (R.shape[1],))
    out: NDArray[np.int8] = (np.sign(R) * (np.abs(R) > th)).astype(np.int8)
    return out


class CommandRecognizer(Recognizer):
    """The original command algorithm, behind the common :class:`Recognizer` interface.

    Args:
        library: the gesture library.
        debounce: frames a gesture must hold before it is reported (0: off).
        threshold: rate magnitude (counts/s) above which a joint counts as moving; a
            scalar or one value per rate joint (P2, P3 last). Default: the library's
            smallest moving rate-set foot (4 counts/s in the shipped library, below which
            the rate estimator reports only 0), the same motion threshold the fuzzy rules
            have.
        min_weight: smallest fw that reports a manipulation.
        on_tie: ``"first"`` (the original's MATLAB ``max``) or ``"none"``.
        prepare: build every state's posture engine now (see :class:`Recognizer`).
        backend, pool_map: the posture engines' settings (see :class:`Recognizer`).

    ``strengths`` holds, per manipulation gesture, the larger fw of its two directions,
    and per static gesture the firing strength of its posture rules (0 on frames a
    manipulation took).
    """

    engine_name = "command"

    def __init__(
        self,
        library: GestureLibrary,
        *,
        debounce: int = 0,
        threshold: float | None = None,
        min_weight: float = 1.0,
        on_tie: Literal["first", "none"] = "first",
        prepare: bool = True,
        backend: str = "auto",
        pool_map: PoolMap | None = None,
    ) -> None:
        super().__init__(library, debounce=debounce, backend=backend, pool_map=pool_map)
        if on_tie not in ("first", "none"):
            raise ValueError(f"on_tie must be 'first' or 'none', got {on_tie!r}")
        rate_var = self.library.inputs[len(ANGLE_INPUTS)]
        if threshold is None:
            moving = [mf for mf in rate_var.mfs if not mf.params[0] < 0 < mf.params[-1]]
            threshold = min(abs(v) for mf in moving for v in (mf.params[0], mf.params[-1]))
        if threshold < 0:
            raise ValueError(f"threshold must be >= 0 counts/s, got {threshold}")
        self.threshold = float(threshold)
        self.min_weight = float(min_weight)
        self.on_tie = on_tie
        self.patterns = rate_patterns(self.library)
        col = {j: i for i, j in enumerate(MOTION_JOINTS)}
        k = len(MOTION_JOINTS)
        self._P = np.zeros((k, len(self.patterns)))
        self._N = np.zeros_like(self._P)
        self._Z = np.zeros_like(self._P)
        for p, pat in enumerate(self.patterns):
            for mat, joints in (
                (self._P, pat.positive),
                (self._N, pat.negative),
                (self._Z, pat.still),
            ):
                for j in joints:
                    mat[col[j], p] = 1.0
        self._pattern_gesture = np.array([self.names.index(p.gesture) for p in self.patterns])
        self._static = [n for n, g in self.library.gestures.items() if g.is_static]
        self._static_fis: dict[str | None, FIS | None] = {}
        # The one-frame path: fw = sum over the moving joints of their column of
        # P - N - Z (rate class +1) or N - P - Z (rate class -1), in exact integers.
        PN, Z = (self._P - self._N).astype(int), self._Z.astype(int)
        self._fw_plus = tuple(tuple((PN[j] - Z[j]).tolist()) for j in range(k))
        self._fw_minus = tuple(tuple((-PN[j] - Z[j]).tolist()) for j in range(k))
        self._plans: dict[str | None, _Plan] = {}
        if prepare:
            self.prepare()

    def _prepare_state(self, state: str | None) -> None:
        # Throw-away frames through every path load the compiled kernels as well.
        width = len(ANGLE_INPUTS) + len(MOTION_JOINTS)
        self._classify_one(np.zeros(width), state)
        for n in (1, 2):
            self._classify(np.zeros((n, width)), state)

    def weights(self, F: NDArray[np.float64]) -> NDArray[np.float64]:
        """fw of every pattern: (n, 22) features → (n, len(patterns))."""
        X = classify_rates(np.asarray(F, dtype=np.float64), self.threshold).astype(np.float64)
        out: NDArray[np.float64] = X @ self._P - X @ self._N - np.abs(X) @ self._Z
        return out

    def _classify(
        self, F: NDArray[np.float64], state: str | None
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
        n, g = F.shape[0], len(self.names)
        admissible = set(self.library.admissible(state))
        allowed = np.array([p.gesture in admissible for p in self.patterns])
        fw = self.weights(F)  # (n, patterns)
        strengths = np.zeros((n, g))
        for gi in set(self._pattern_gesture[allowed].tolist()):
            strengths[:, gi] = fw[:, self._pattern_gesture == gi].max(axis=1)
        idx = np.full(n, -1, dtype=np.intp)
        ambiguous = np.zeros(n, dtype=bool)
        if allowed.any():
            masked = np.where(allowed[None, :], fw, -np.inf)
            best = np.argmax(masked, axis=1)  # first maximum, like MATLAB max
            top = masked[np.arange(n), best]
            winner_gesture = self._pattern_gesture[best]  # (n,)
            # A tie between the two directions of one gesture is no ambiguity about the DoF.
            other = self._pattern_gesture[None, :] != winner_gesture[:, None]
            tied = ((masked == top[:, None]) & other).any(axis=1)
            moving = top >= self.min_weight
            ambiguous = moving & tied
            take = moving & ~(ambiguous & (self.on_tie == "none"))
            idx = np.where(take, winner_gesture, -1).astype(np.intp)
        else:
            moving = np.zeros(n, dtype=bool)
        out = np.full(n, self.library.no_gesture_output)
        out[idx >= 0] = self.codes[idx[idx >= 0]]
        static_names = [s for s in self._static if s in admissible]
        rest = ~moving
        if static_names and rest.any():
            sidx, sout, samb, sstr = self._static_postures(F[rest], state)
            idx[rest], out[rest], ambiguous[rest] = sidx, sout, samb
            cols = [self.names.index(s) for s in static_names]
            strengths[np.ix_(rest, cols)] = sstr[:, cols]
        return idx, out, ambiguous, strengths

    def _plan(self, state: str | None) -> _Plan:
        """What :meth:`_classify_one` needs for ``state``, built once."""
        plan = self._plans.get(state)
        if plan is None:
            admissible = set(self.library.admissible(state))
            allowed = tuple(p for p, pat in enumerate(self.patterns) if pat.gesture in admissible)
            gesture_of = tuple(self._pattern_gesture.tolist())
            groups: dict[int, list[int]] = {}
            for p in allowed:
                groups.setdefault(gesture_of[p], []).append(p)
            plan = self._plans[state] = _Plan(
                allowed=allowed,
                gesture_of=gesture_of,
                groups=tuple((gi, tuple(ps)) for gi, ps in groups.items()),
                static_cols=tuple(self.names.index(s) for s in self._static if s in admissible),
                engine=self._static_engine(state),
            )
        return plan

    def _classify_one(self, x: NDArray[np.float64], state: str | None) -> OneFrame:
        plan = self._plan(state)
        th = self.threshold
        fw = [0] * len(self.patterns)
        for j, r in enumerate(x[len(ANGLE_INPUTS) :].tolist()):
            if abs(r) > th:  # the joint moves: add its column
                col = self._fw_plus[j] if r > 0 else self._fw_minus[j]
                fw = [a + b for a, b in zip(fw, col, strict=True)]
        strengths = [0.0] * len(self.names)
        for gi, ps in plan.groups:
            strengths[gi] = float(max(fw[p] for p in ps))
        index, ambiguous, moving = -1, False, False
        if plan.allowed:
            best = plan.allowed[0]
            for p in plan.allowed:  # first maximum, like MATLAB max
                if fw[p] > fw[best]:
                    best = p
            top, winner = fw[best], plan.gesture_of[best]
            moving = top >= self.min_weight
            tied = any(fw[p] == top and plan.gesture_of[p] != winner for p in plan.allowed)
            ambiguous = moving and tied
            if moving and not (ambiguous and self.on_tie == "none"):
                index = winner
        output = self._code_list[index] if index >= 0 else float(self.library.no_gesture_output)
        if plan.static_cols and not moving:
            if plan.engine is None:
                return -1, float(self.library.no_gesture_output), False, strengths
            out, (sets,) = plan.engine.evaluate_one_with_sets(
                x, on_no_rule="ignore", on_out_of_range="ignore"
            )
            static: list[float] = sets.tolist()
            for c in plan.static_cols:
                strengths[c] = static[c]
            index, output, ambiguous = decide_one(
                float(out[0]), static, self._code_list, CODE_TOLERANCE
            )
        return index, output, ambiguous, strengths

    def _static_engine(self, state: str | None) -> Engine | None:
        """The engine of the static gestures' posture rules admissible in ``state``."""
        if state not in self._static_fis:
            admissible = set(self.library.admissible(state))
            rules = [r for s in self._static if s in admissible for r in self.library.rules_for(s)]
            base = self.library.fis()
            self._static_fis[state] = (
                FIS(name=base.name, inputs=base.inputs, outputs=base.outputs, rules=tuple(rules))
                if rules
                else None
            )
        fis = self._static_fis[state]
        return None if fis is None else fis.engine(backend=self.backend, pool_map=self.pool_map)

    def _static_postures(
        self, F: NDArray[np.float64], state: str | None
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
        """The fuzzy library's posture rules, static gestures only."""
        engine = self._static_engine(state)
        n = F.shape[0]
        if engine is None:
            none = np.full(n, -1, dtype=np.intp)
            mid = np.full(n, self.library.no_gesture_output)
            return none, mid, np.zeros(n, dtype=bool), np.zeros((n, len(self.names)))
        out = engine.evaluate(F, on_no_rule="ignore", on_out_of_range="ignore")[:, 0]
        strengths = engine.set_strengths(F, on_out_of_range="ignore")[0]
        idx, out, amb = decide(out, strengths, self.codes, CODE_TOLERANCE)
        return idx, out, amb, strengths
