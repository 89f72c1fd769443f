"""Frame features → gesture: the fuzzy recogniser, its common interface, and debouncing.

A recogniser turns one frame's 22 features (:data:`handyman.core.features.FEATURE_NAMES`) and
the current master state into a :class:`Recognition`: the gesture (or None), the crisp
engine output, whether the frame was ambiguous, and per-gesture strengths. Both
recognisers, :class:`FuzzyRecognizer` here and
:class:`~handyman.core.recognizers.command.CommandRecognizer` (the thesis's baseline), share the
:class:`Recognizer` interface, so every experiment can run with either.

The fuzzy recogniser evaluates the library's FIS restricted to the rules of the gestures
admissible in the state (``state=None``: all gestures), then

1. takes the code nearest to the crisp output, if within ``tolerance`` (0.5: half the
   spacing of the codes);
2. reads the per-set firing strengths: when two or more sets fire (strength > 0), the
   centroid is a blend (XR and YR together average to XT's code), so the frame is
   **ambiguous** and gives no gesture;
3. optionally debounces (a gesture is reported once it has held ``debounce`` frames).

What this module does not do: choose the state (the master state machine does), or turn
gestures into displacements (the displacement processor does).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..features import FEATURE_NAMES
from ..gestures import GestureLibrary
from ..vocabulary import MASTER_STATES, MasterState

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from ..fuzzy.engine import Engine, Policy
    from ..fuzzy.pool import PoolMap

__all__ = [
    "CODE_TOLERANCE",
    "Debouncer",
    "FuzzyRecognizer",
    "Recognition",
    "Recognitions",
    "Recognizer",
    "State",
    "States",
    "decide",
    "decide_one",
]

#: Largest distance between the crisp output and a code for the code to count (half the
#: 2-unit spacing of Table 3.3's codes).
CODE_TOLERANCE = 0.5

#: A master state: the enum (what the master passes), or its name (the library's and the
#: CLI's spelling), or None for "every gesture admissible".
State = MasterState | str | None
#: Master state per frame: one state (or None) for all frames, or one per frame.
States = State | Sequence[State]

#: One frame's result before debouncing: (gesture index or -1, output, ambiguous,
#: per-gesture strengths).
OneFrame = tuple[int, float, bool, list[float]]

_KNOWN_STATES = frozenset(MASTER_STATES)


@dataclass(frozen=True)
class Recognition:
    """The result for one frame.

    Attributes:
        gesture: the reported gesture name (after debouncing), or None.
        output: the crisp output (the FIS's; the command recogniser reports the winning
            gesture's code, or the no-gesture value).
        ambiguous: two or more gestures were candidates on this frame.
        strengths: gesture name -> the recogniser's score for it (fuzzy: the output set's
            firing strength in [0, 1]; see each recogniser). Read-only.
        candidate: the gesture before debouncing (equal to ``gesture`` without it).
    """

    gesture: str | None
    output: float
    ambiguous: bool
    strengths: Mapping[str, float] = field(hash=False)
    candidate: str | None = None


@dataclass(frozen=True, eq=False)
class Recognitions:
    """Results for a batch of frames (arrays, batch first).

    Attributes:
        names: gesture names, the columns of ``strengths``.
        gestures: (n,) reported gesture names (after debouncing), None where none.
        candidates: (n,) gestures before debouncing.
        output: (n,) crisp outputs.
        ambiguous: (n,) bool.
        strengths: (n, len(names)) scores.
    """

    names: tuple[str, ...]
    gestures: tuple[str | None, ...]
    candidates: tuple[str | None, ...]
    output: NDArray[np.float64]
    ambiguous: NDArray[np.bool_]
    strengths: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.gestures)

    def __getitem__(self, i: int) -> Recognition:
        return Recognition(
            gesture=self.gestures[i],
            output=float(self.output[i]),
            ambiguous=bool(self.ambiguous[i]),
            strengths=MappingProxyType(
                dict(zip(self.names, self.strengths[i].tolist(), strict=True))
            ),
            candidate=self.candidates[i],
        )


class Debouncer:
    """Report a gesture only once it has been the candidate for ``k`` consecutive frames.

    ``k`` = 0 or 1 passes candidates through. With ``k`` > 1 a gesture's first ``k - 1``
    frames, and any run shorter than ``k``, are reported as None: isolated spurious
    frames disappear, at the cost of ``k - 1`` frames of latency at each onset.
    """

    def __init__(self, k: int = 0) -> None:
        if k < 0:
            raise ValueError(f"debounce must be >= 0 frames, got {k}")
        self.k = k
        self._last: str | None = None
        self._run = 0

    def reset(self) -> None:
        """Forget the current run."""
        self._last = None
        self._run = 0

    def push(self, candidate: str | None) -> str | None:
        """Feed one frame's candidate; returns the debounced gesture."""
        if candidate is not None and candidate == self._last:
            self._run += 1
        else:
            self._last = candidate
            self._run = 0 if candidate is None else 1
        if candidate is None:
            return None
        return candidate if self._run >= max(self.k, 1) else None

    def run(self, candidates: Sequence[str | None]) -> tuple[str | None, ...]:
        """Debounce a whole sequence, continuing from the current run."""
        return tuple(self.push(c) for c in candidates)


class Recognizer(ABC):
    """Common interface of the recognisers.

    Args:
        library: the gesture library (the shipped one is
            :func:`handyman.edges.library.load_library`'s).
        debounce: frames a gesture must hold before it is reported (0: off).
        backend: the fuzzy engines' path, ``"auto"``, ``"numpy"`` or ``"numba"`` (see
            :class:`~handyman.core.fuzzy.engine.Engine`; the same results either way).
        pool_map: a ``map`` that spreads a batch over workers (the caller owns them),
            or None for serial evaluation.

    Subclasses take ``prepare`` (default True): build the evaluators of every master
    state at construction (tens of ms each), so that no frame of a real-time loop waits
    for one; False builds each on first use.
    """

    #: Short name used by the CLI (``--engine``).
    engine_name: str = ""

    def __init__(
        self,
        library: GestureLibrary,
        *,
        debounce: int = 0,
        backend: str = "auto",
        pool_map: PoolMap | None = None,
    ) -> None:
        self.library = library
        self.backend = backend
        self.pool_map = pool_map
        self.names = self.library.names
        self.codes = np.array([self.library.gestures[n].code for n in self.names], dtype=float)
        self._code_list: tuple[float, ...] = tuple(self.codes.tolist())
        self._debouncer = Debouncer(debounce)

    def prepare(self) -> None:
        """Build the evaluators for state None and every master state."""
        for state in (None, *MASTER_STATES):
            self._prepare_state(state)

    @abstractmethod
    def _prepare_state(self, state: str | None) -> None:
        """Build whatever :meth:`_classify` needs for ``state``."""

    @property
    def debounce(self) -> int:
        """Frames a gesture must hold before it is reported."""
        return self._debouncer.k

    def reset(self) -> None:
        """Forget the debouncing run (call between independent sessions)."""
        self._debouncer.reset()

    @abstractmethod
    def _classify(
        self, F: NDArray[np.float64], state: str | None
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
        """Frames (n, 22) all in one state → (gesture index or -1, output, ambiguous,
        strengths (n, g)), before debouncing."""

    @abstractmethod
    def _classify_one(self, x: NDArray[np.float64], state: str | None) -> OneFrame:
        """One frame (22,) → what :meth:`_classify` gives for it, as Python scalars: the
        real-time path, without the batch's array bookkeeping. Must equal ``_classify``
        bit for bit."""

    def recognize(self, F: ArrayLike, states: States = None) -> Recognitions:
        """Recognise consecutive frames.

        Args:
            F: (n, 22) features in :data:`FEATURE_NAMES` order.
            states: the master state for all frames (None: every gesture admissible), or
                one state per frame.

        Returns:
            The batch's results; debouncing (if on) runs over the frames in order and
            continues from the previous call.
        """
        X = np.asarray(F, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES):
            raise ValueError(f"features must have shape (n, {len(FEATURE_NAMES)}), got {X.shape}")
        n = X.shape[0]
        per_frame = _per_frame_states(states, n)
        idx = np.full(n, -1, dtype=np.intp)
        out = np.empty(n)
        amb = np.zeros(n, dtype=bool)
        strengths = np.zeros((n, len(self.names)))
        for state in dict.fromkeys(per_frame):
            rows = np.array([s == state for s in per_frame]) if len(per_frame) > 1 else slice(None)
            i, o, a, s = self._classify(X[rows], state)
            idx[rows], out[rows], amb[rows], strengths[rows] = i, o, a, s
        candidates = tuple(self.names[i] if i >= 0 else None for i in idx.tolist())
        return Recognitions(
            names=self.names,
            gestures=self._debouncer.run(candidates),
            candidates=candidates,
            output=out,
            ambiguous=amb,
            strengths=strengths,
        )

    def step(self, features: ArrayLike, state: State = None) -> Recognition:
        """Recognise one frame, (22,) features, in master ``state`` (None: all gestures).

        The same result as :meth:`recognize` on a batch of this one frame.
        """
        if isinstance(state, MasterState):
            state = state.value
        x = np.asarray(features, dtype=np.float64)
        if x.shape != (len(FEATURE_NAMES),):
            raise ValueError(f"features must have shape ({len(FEATURE_NAMES)},), got {x.shape}")
        if state is not None and not (isinstance(state, str) and state in _KNOWN_STATES):
            _per_frame_states(state, 1)  # raises for an unknown state
        index, output, ambiguous, strengths = self._classify_one(x, state)
        candidate = self.names[index] if index >= 0 else None
        return Recognition(
            gesture=self._debouncer.push(candidate),
            output=output,
            ambiguous=ambiguous,
            strengths=MappingProxyType(dict(zip(self.names, strengths, strict=True))),
            candidate=candidate,
        )


def _per_frame_states(states: States, n: int) -> list[str | None]:
    if states is None or isinstance(states, (str, MasterState)):
        one: list[str | None] = [_name(states)]
        check = one
    else:
        check = [_name(s) for s in states]
        if len(check) != n:
            raise ValueError(f"got {len(check)} states for {n} frames")
        one = check
    for s in dict.fromkeys(check):
        if s is not None and s not in MASTER_STATES:
            raise ValueError(f"unknown master state {s!r} (known: {', '.join(MASTER_STATES)})")
    return one


def _name(state: State) -> str | None:
    return state.value if isinstance(state, MasterState) else state


class FuzzyRecognizer(Recognizer):
    """The thesis's fuzzy recogniser: library FIS → crisp output → gesture.

    Args:
        library: the gesture library.
        debounce: frames a gesture must hold before it is reported (0: off).
        tolerance: largest |output - code| for the nearest code to count.
        prepare: build every state's engine now (see :class:`Recognizer`).
        backend, pool_map: the engines' settings (see :class:`Recognizer`).

    ``strengths`` are the output sets' firing strengths (the max over each gesture's
    rules). Inputs are used unclipped, as MATLAB does: a rate beyond the rate range
    (±1000 counts/s in the shipped library, far above deliberate motion) fires no set.
    """

    engine_name = "fuzzy"

    def __init__(
        self,
        library: GestureLibrary,
        *,
        debounce: int = 0,
        tolerance: float = CODE_TOLERANCE,
        prepare: bool = True,
        backend: str = "auto",
        pool_map: PoolMap | None = None,
    ) -> None:
        super().__init__(library, debounce=debounce, backend=backend, pool_map=pool_map)
        if not 0 < tolerance < 1:
            raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
        self.tolerance = tolerance
        self._engines: dict[str | None, Engine] = {}
        if prepare:
            self.prepare()

    def _prepare_state(self, state: str | None) -> None:
        # Throw-away frames through every path load the compiled kernels as well.
        self._classify_one(np.zeros(len(FEATURE_NAMES)), state)
        self._classify(np.zeros((1, len(FEATURE_NAMES))), state)
        self._classify(np.zeros((2, len(FEATURE_NAMES))), state)

    def _engine(self, state: str | None) -> Engine:
        engine = self._engines.get(state)
        if engine is None:
            engine = self._engines[state] = self.library.fis(state).engine(
                backend=self.backend, pool_map=self.pool_map
            )
        return engine

    def _classify(
        self, F: NDArray[np.float64], state: str | None
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
        engine = self._engine(state)
        quiet: dict[str, Policy] = {"on_no_rule": "ignore", "on_out_of_range": "ignore"}
        if F.shape[0] == 1:
            one, (sets,) = engine.evaluate_one_with_sets(F[0], **quiet)
            out, strengths = one[None], sets[None]
        else:
            out, (strengths,) = engine.evaluate_with_sets(F, **quiet)  # (n, 1), (n, g)
        out = out[:, 0]  # (n,)
        return (*decide(out, strengths, self.codes, self.tolerance), strengths)

    def _classify_one(self, x: NDArray[np.float64], state: str | None) -> OneFrame:
        out, (sets,) = self._engine(state).evaluate_one_with_sets(
            x, on_no_rule="ignore", on_out_of_range="ignore"
        )
        output = float(out[0])
        strengths: list[float] = sets.tolist()
        return (*decide_one(output, strengths, self._code_list, self.tolerance), strengths)


def decide(
    output: NDArray[np.float64],
    strengths: NDArray[np.float64],
    codes: NDArray[np.float64],
    tolerance: float = CODE_TOLERANCE,
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_]]:
    """Crisp output and set strengths → (gesture index or -1, output, ambiguous).

    Args:
        output: (n,) crisp outputs.
        strengths: (n, g) per-set firing strengths.
        codes: (g,) the sets' codes.
        tolerance: largest |output - code| for the nearest code to count.
    """
    firing = strengths > 0  # (n, g)
    ambiguous = firing.sum(axis=1) >= 2
    nearest = np.argmin(np.abs(output[:, None] - codes[None, :]), axis=1)  # (n,)
    close = np.abs(output - codes[nearest]) <= tolerance
    ok = close & ~ambiguous & firing[np.arange(len(nearest)), nearest]
    return np.where(ok, nearest, -1).astype(np.intp), output, ambiguous


def decide_one(
    output: float,
    strengths: Sequence[float],
    codes: Sequence[float],
    tolerance: float = CODE_TOLERANCE,
) -> tuple[int, float, bool]:
    """:func:`decide` for one frame in Python floats (the same comparisons, the same
    first-nearest rule on ties): → (gesture index or -1, output, ambiguous)."""
    ambiguous = sum(1 for s in strengths if s > 0.0) >= 2
    nearest, best = 0, abs(output - codes[0])
    for k in range(1, len(codes)):
        d = abs(output - codes[k])
        if d < best:
            nearest, best = k, d
    ok = best <= tolerance and not ambiguous and strengths[nearest] > 0.0
    return (nearest if ok else -1), output, ambiguous
