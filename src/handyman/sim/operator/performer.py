"""The scenario performer: a scenario's steps laid out on a timeline (stages 1-3)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.features import ANGLE_INPUTS
from ...errors import ScenarioError
from ..scenarios import Scenario, resolve_gesture
from .everyday import _everyday
from .subjects import _J, JOINTS, NOMINAL_AMPLITUDE, NOMINAL_STROKE_SPEED, Subject
from .timeline import _BACK, _OUT, _Timeline

if TYPE_CHECKING:
    pass

TRANSITION = "transition"  # label of frames moving between postures

TRIAL_SIGMA = 1.5  # counts: how much one repetition of a posture differs from the next


def _within(lib: Any, current: str, name: str) -> bool:
    """Whether gesture ``current``'s posture lies inside manipulation ``name``'s: every
    joint ``name`` constrains, ``current`` constrains to the same label (the pistol grasp
    in PG's, whose index is free). A person holding ``current`` is then already in
    ``name``'s posture and starts its strokes from there."""
    new, held = lib.gestures[name], lib.gestures.get(current)
    if held is None or new.motion is None or not new.posture:
        return False
    return all(held.posture.get(joint) == labels for joint, labels in new.posture.items())


def _timeline(
    scenario: Scenario,
    subject: Subject,
    mode: int,
    lib: Any,
    rng: np.random.Generator,
    stroke_speed: float | None = None,
    amplitude: float | None = None,
    minutes: float | None = None,
) -> _Timeline:
    zero = np.zeros(len(JOINTS))
    tl = _Timeline()
    q = zero
    current = ""
    for step in scenario.steps:
        if mode not in step.modes:
            continue
        if step.activity is not None:
            if not current:  # an activity starts from the open hand
                q = subject.posture(lib, "standby")
            duration = step.duration if minutes is None else 60.0 * minutes
            q = _everyday(tl, q, duration, subject, lib, rng)
            current = step.activity
            continue
        name = resolve_gesture(step.gesture, mode)
        gesture = lib.gestures.get(name)
        if gesture is None:
            raise ScenarioError(
                f"unknown gesture {name!r} (library: {', '.join(lib.gestures)})",
                source=scenario.source,
                line=step.line,
                column="gesture",
            )
        moving = gesture.motion is not None and step.repetitions > 0 and step.amplitude != 0
        if (step.repetitions > 0 or step.amplitude != 0) and gesture.motion is None:
            raise ScenarioError(
                f"{name} is a static gesture: it takes no amplitude or repetitions",
                source=scenario.source,
                line=step.line,
                column="amplitude",
            )
        if name != current and current and _within(lib, current, name):
            current = name  # already in the posture (the pistol grasp is PG's): no move
        if name != current:
            target = subject.posture(lib, name)
            target[: len(ANGLE_INPUTS)] += rng.normal(0.0, TRIAL_SIGMA, len(ANGLE_INPUTS))
            if not current:  # the first performed step starts in its posture
                q = target
            else:
                distance = float(np.max(np.abs(target - q)))
                dur = step.transition or float(
                    np.clip(
                        (0.25 + distance / 300.0) / subject.speed * rng.uniform(0.9, 1.1), 0.3, 0.8
                    )
                )
                tl.move(dur, q, target, TRANSITION, subject, rng)
                q = target
            current = name
        tl.add(step.hold * rng.uniform(0.9, 1.1), q, q, zero, zero, name)
        if not moving:
            continue
        direction = np.zeros(len(JOINTS))
        for joint, sign in gesture.motion.joints:
            direction[_J[joint]] = float(sign)
        if stroke_speed is not None:
            mean = stroke_speed
        elif step.speed is not None:  # a step's speed is a peak (1.875 x the mean)
            mean = step.speed / 1.875 * subject.stroke_speed / NOMINAL_STROKE_SPEED
        else:
            mean = subject.stroke_speed
        if amplitude is not None:
            nominal = float(np.copysign(amplitude, step.amplitude))
        else:
            nominal = step.amplitude * subject.amplitude / NOMINAL_AMPLITUDE
        first = tl.end
        for _ in range(step.repetitions):
            amp = nominal * rng.uniform(0.85, 1.15)
            stroke = abs(amp) / (mean * rng.uniform(0.9, 1.1))
            out = direction * amp
            number = max(tl.stroke, default=-1) + 1
            tl.add(stroke, q, q, zero, out, name, _OUT, number)
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, out, out, name)
            tl.add(stroke, q, q, out, zero, name, _BACK, number + 1)
            last = tl.end
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, zero, zero, name)
        tl.strokes.append((first, last))
    if not current:
        raise ScenarioError(f"no step is performed in {mode}-finger mode", source=scenario.source)
    return tl
