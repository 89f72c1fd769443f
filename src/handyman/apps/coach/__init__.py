"""The gesture coach: how close one frame is to a target gesture, and what to change.

Given the gesture library, a target gesture and one frame's 22 features (10 angles in
counts, 12 rates in counts/s), :meth:`Coach.advise` returns a :class:`GestureAdvice`:

* per joint the target constrains: the current value, the accepted labels, the
  membership of the best of them, whether the value is inside that label's support
  (positive membership) and, if not, which way to move ("flex" raises the counts,
  towards the library's "90" sets; "extend" lowers them) and how far;
* for a manipulation, per tested rate: the direction the joint must move (the pattern
  may run either way; the one the frame is closer to is chosen), whether the rate is in
  a firing set, and the speeds that fire;
* the target's rules: how many fire, and the closest one with its strength and the term
  that limits it;
* the other gestures whose output sets fire in the master state (the confusable ones)
  and what the fuzzy recogniser reports there;
* ``strength``: the target's output-set strength (its best rule), the closeness score.

Every degree and strength is read from :meth:`handyman.core.fuzzy.engine.Engine.explain` on
a FIS holding only the target's rules, and the recognition from
:class:`~handyman.core.recognizers.fuzzy.FuzzyRecognizer`; this module adds only the geometry of the
sets (where their supports and peaks are) and words. It is pure: no clock, no I/O.
:func:`render` turns an advice into fixed-width text for a terminal or a file.

The coach lives in :mod:`.advisor` (:class:`Coach`), :mod:`.advice` (what it returns),
:mod:`.sets` (the sets' geometry), :mod:`.words` (:func:`describe_gesture`,
:func:`render`) and :mod:`.practice` (:class:`Practice`); this package gathers their
public names.
"""

from __future__ import annotations

from .advice import JOINT_WORDS, GestureAdvice, JointAdvice, RateAdvice, RuleAdvice
from .advisor import Coach, check_gesture, expected_gesture, practice_state
from .practice import Practice, Task, TaskResult, summary_lines
from .words import describe_gesture, render

__all__ = [
    "JOINT_WORDS",
    "Coach",
    "GestureAdvice",
    "JointAdvice",
    "Practice",
    "RateAdvice",
    "RuleAdvice",
    "Task",
    "TaskResult",
    "check_gesture",
    "describe_gesture",
    "expected_gesture",
    "practice_state",
    "render",
    "summary_lines",
]
