"""Practice: a sequence of gestures to hold, each timed and scored."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from .advice import GestureAdvice
from .advisor import Coach, check_gesture

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ...core.recognizers.fuzzy import Recognition


@dataclass(frozen=True)
class Task:
    """One gesture to practise.

    Attributes:
        gesture: the target.
        state: the master state it is recognised in (None: every gesture).
        time_limit: seconds before the practice moves on without it; None: no limit.
    """

    gesture: str
    state: str | None
    time_limit: float | None = None


@dataclass(frozen=True)
class TaskResult:
    """How one task went.

    Attributes:
        task: the task.
        start: glove time of its first frame, s.
        seconds: how long it ran, s.
        frames: its frames.
        held: frames on which the target was recognised.
        achieved_after: seconds from its start until it was achieved, or None.
        worst: input -> how often it was the one most in the way, over the advice
            samples taken while the target was not recognised.
    """

    task: Task
    start: float
    seconds: float
    frames: int
    held: int
    achieved_after: float | None
    worst: Mapping[str, int] = field(hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "worst", MappingProxyType(dict(self.worst)))

    @property
    def held_fraction(self) -> float:
        """Share of its frames with the target recognised."""
        return self.held / self.frames if self.frames else 0.0


class Practice:
    """Tasks one after the other over a stream of frames (pure: the caller feeds frames).

    A task is achieved when the target has been recognised for ``hold`` seconds: without
    a break for a static gesture, in total for a manipulation (it is recognised only
    while the joints move, stroke by stroke). With ``advance`` the practice then moves
    on to the next task, as it does when a task's time limit runs out; without it, the
    one task runs until the frames end.

    Args:
        coach: the coach (its recogniser recognises each frame).
        tasks: what to practise, in order (at least one).
        rate: frame rate, Hz (``hold`` is counted in frames).
        hold: seconds the target must be recognised.
        advance: move on once a task is achieved.
    """

    def __init__(
        self,
        coach: Coach,
        tasks: Sequence[Task],
        *,
        rate: float,
        hold: float = 0.5,
        advance: bool = True,
    ) -> None:
        if not tasks:
            raise ValueError("nothing to practise: no tasks")
        for task in tasks:
            check_gesture(coach.library, task.gesture)
        self.coach = coach
        self.tasks = tuple(tasks)
        self.hold_frames = max(1, math.ceil(hold * rate - 1e-9))
        self.advance = advance
        self.results: list[TaskResult] = []
        self._index = 0
        self._last: Recognition | None = None
        self._reset(None)

    def _reset(self, start: float | None) -> None:
        self._start = start
        self._t = start
        self._frames = 0
        self._held = 0
        self._run = 0  # recognised frames counting towards the hold
        self._achieved: float | None = None
        self._worst: dict[str, int] = {}

    @property
    def done(self) -> bool:
        """Every task has run."""
        return self._index >= len(self.tasks)

    @property
    def index(self) -> int:
        """0-based index of the current task."""
        return self._index

    @property
    def task(self) -> Task:
        """The current task."""
        return self.tasks[min(self._index, len(self.tasks) - 1)]

    @property
    def elapsed(self) -> float:
        """Seconds the current task has run."""
        return 0.0 if self._start is None or self._t is None else self._t - self._start

    @property
    def achieved_after(self) -> float | None:
        """When the current task was achieved (s after its start), or None."""
        return self._achieved

    def push(self, t: float, features: ArrayLike) -> Recognition | None:
        """One frame at glove time ``t``: recognise it for the current task and move on
        when the task is achieved (with ``advance``) or out of time. Returns the
        recognition (None once every task has run)."""
        if self.done:
            return None
        task = self.task
        if self._start is None:
            self._start = t
        self._t = t
        x = np.asarray(features, dtype=np.float64)
        rec = self.coach.recognizer.step(x, task.state)
        self._last = rec
        self._frames += 1
        hit = rec.candidate == task.gesture
        static = self.coach.library.gestures[task.gesture].is_static
        if hit:
            self._held += 1
            self._run += 1
        elif static:
            self._run = 0
        if self._achieved is None and self._run >= self.hold_frames:
            self._achieved = t - self._start
        if (self._achieved is not None and self.advance) or (
            task.time_limit is not None and t - self._start >= task.time_limit
        ):
            self._finish()
        return rec

    def advise(self, features: ArrayLike) -> GestureAdvice:
        """The advice for the current task on the frame last pushed (its features); a
        sample for the summary's most frequent offending input."""
        task = self.task
        advice = self.coach.advise(task.gesture, features, task.state, self._last)
        if not advice.achieved and advice.worst is not None and not self.done:
            self._worst[advice.worst] = self._worst.get(advice.worst, 0) + 1
        return advice

    def finish(self) -> list[TaskResult]:
        """End the practice (the frames ran out): closes the current task; returns the
        results of every task that ran."""
        if not self.done and self._frames:
            self._finish()
        return list(self.results)

    def _finish(self) -> None:
        assert self._start is not None and self._t is not None
        self.results.append(
            TaskResult(
                task=self.task,
                start=self._start,
                seconds=self._t - self._start,
                frames=self._frames,
                held=self._held,
                achieved_after=self._achieved,
                worst=self._worst,
            )
        )
        self._index += 1
        self._last = None
        self._reset(None)


def summary_lines(results: Sequence[TaskResult], total: int | None = None) -> list[str]:
    """The end-of-practice summary: one line per gesture (tasks of the same gesture
    together), then a total line. ``total``: how many tasks there were (to report the
    ones never reached)."""
    per: dict[str, list[TaskResult]] = {}
    for r in results:
        per.setdefault(r.task.gesture, []).append(r)
    w = max([len("gesture"), *(len(g) for g in per)])
    lines = [
        f"{'gesture':<{w}}  {'achieved':>8}  {'time to achieve':>15}  {'held':>5}  "
        "most often in the way"
    ]
    for gesture, rs in per.items():
        ok = [r.achieved_after for r in rs if r.achieved_after is not None]
        frames = sum(r.frames for r in rs)
        held = sum(r.held for r in rs) / frames if frames else 0.0
        worst: dict[str, int] = {}
        for r in rs:
            for k, v in r.worst.items():
                worst[k] = worst.get(k, 0) + v
        way = _most(worst)
        tta = f"{sum(ok) / len(ok):.2f} s" if ok else "-"
        lines.append(f"{gesture:<{w}}  {f'{len(ok)}/{len(rs)}':>8}  {tta:>15}  {held:>5.0%}  {way}")
    for i, r in enumerate(results, start=1):
        if r.achieved_after is None and len(results) > 1:
            lines.append(
                f"not achieved: step {i} {r.task.gesture} ({r.seconds:.1f} s): {_most(r.worst)}"
            )
    done = sum(1 for r in results if r.achieved_after is not None)
    line = f"achieved {done} of {len(results)} tasks"
    if total is not None and total > len(results):
        line += f" ({total - len(results)} not reached)"
    lines.append(line)
    return lines


def _most(worst: Mapping[str, int]) -> str:
    """``"TProx (88% of 35 samples)"``: the most frequent offending input (first on ties)."""
    samples = sum(worst.values())
    if not samples:
        return "-"
    name = max(worst, key=lambda k: (worst[k], -list(worst).index(k)))
    return f"{name} ({worst[name] / samples:.0%} of {samples} samples)"
