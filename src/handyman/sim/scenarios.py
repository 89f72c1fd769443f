"""Virtual-operator scenarios: what the simulated person does, as TOML data.

A scenario is a list of steps; each step names a gesture (or ``@formation`` / ``@grasp``,
which the finger mode resolves), how long the posture is held, and for a manipulation the
strokes of its moving joints::

    description = "X-translation, repeated"
    modes = [2, 3, 5]              # optional: finger modes the scenario supports

    [[steps]]
    gesture = "@formation"         # mode 2 → formation2, 3 → formation3, 5 → standby
    hold = 1.5                     # s, held once the posture is reached

    [[steps]]
    gesture = "XT"
    hold = 0.5
    amplitude = 30.0               # counts the moving joints travel (sign: direction)
    speed = 150.0                  # peak counts/s of a stroke (default: the subject's own)
    repetitions = 10               # out-and-back strokes
    pause = 0.25                   # s held at each end of a stroke
    modes = [3, 5]                 # optional: the step is skipped in other modes

    [[steps]]
    activity = "everyday"          # instead of a gesture: unscripted hand movement
    duration = 300.0               # s (``minutes=`` of ``sim://`` overrides it)

Each subject of the virtual operator performs a step's ``amplitude`` and ``speed`` its own
way, scaled by its habitual amplitude and stroke speed (:mod:`handyman.sim.operator`).

An activity step performs movements that are no library gesture; its frames are labelled
with the activity's name. The one activity is ``everyday``: individual finger flexions
and extensions, fist, point, pinch, wrist flexion and deviation, glove adjustments and
rest poses in random order and speed (:mod:`handyman.sim.operator`). It takes only
``duration`` and ``modes``.

Built-in scenarios live in ``handyman/data/scenarios/`` and are opened by name
(``sim://XT``); any other ``.toml`` path works in their place. Problems raise
:class:`~handyman.errors.ScenarioError` with the file, the step's line and the key.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..core.tomltext import parse_toml
from ..errors import ScenarioError, SourceURLError

__all__ = [
    "ACTIVITIES",
    "EVERYDAY",
    "MODES",
    "Scenario",
    "Step",
    "builtin_scenarios",
    "load_scenario",
    "loads_scenario",
    "resolve_gesture",
    "resolve_scenario",
]

MODES = (2, 3, 5)
EVERYDAY = "everyday"  # the everyday-movement activity, also its frames' label
ACTIVITIES = (EVERYDAY,)
_GESTURE_KEYS = {"gesture", "hold", "amplitude", "speed", "repetitions", "pause", "transition"}
_ACTIVITY_KEYS = {"activity", "duration"}
_STEP_KEYS = _GESTURE_KEYS | _ACTIVITY_KEYS | {"modes"}
_TOP_KEYS = {"description", "modes", "steps"}
_FORMATION = {2: "formation2", 3: "formation3", 5: "standby"}  # standby doubles as 5-finger
_GRASP = {2: "grasp2", 3: "grasp3", 5: "grasp5"}


@dataclass(frozen=True)
class Step:
    """One step of a scenario (see the module docstring for the keys).

    Attributes:
        gesture: a gesture name, ``"@formation"`` or ``"@grasp"``; ``""`` for an
            activity step.
        hold: seconds the posture is held (before the strokes, for a manipulation).
        amplitude: counts the moving joints travel per stroke (0 for static gestures).
        speed: peak counts/s of a stroke, or None for the subject's own stroke speed.
        repetitions: out-and-back strokes (0 for static gestures).
        pause: seconds held at each end of a stroke.
        modes: finger modes the step is performed in.
        transition: seconds to reach the posture, or None for the operator's own timing.
        line: line of the step in its file (for messages), or None.
        activity: an activity from :data:`ACTIVITIES` instead of a gesture, or None.
        duration: seconds an activity lasts (0 for a gesture step).
    """

    gesture: str
    hold: float = 1.0
    amplitude: float = 0.0
    speed: float | None = None
    repetitions: int = 0
    pause: float = 0.25
    modes: tuple[int, ...] = MODES
    transition: float | None = None
    line: int | None = None
    activity: str | None = None
    duration: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """A named list of steps.

    Attributes:
        name: built-in name or file stem.
        description: one line of text.
        modes: finger modes the scenario supports.
        steps: the steps, in order.
        source: the file it was read from.
    """

    name: str
    description: str
    modes: tuple[int, ...]
    steps: tuple[Step, ...]
    source: str


def resolve_gesture(name: str, mode: int) -> str:
    """A step's gesture in finger ``mode``: ``@formation``/``@grasp`` become real names."""
    if name == "@formation":
        return _FORMATION[mode]
    if name == "@grasp":
        return _GRASP[mode]
    return name


def _modes(value: Any, src: str, line: int | None, key: str) -> tuple[int, ...]:
    if not isinstance(value, list) or not value or any(m not in MODES for m in value):
        raise ScenarioError(
            f"'{key}' must be a non-empty list of finger modes from {list(MODES)}, got {value!r}",
            source=src,
            line=line,
            column=key,
        )
    return tuple(int(m) for m in value)


def _number(
    step: dict[str, Any],
    key: str,
    default: float,
    src: str,
    line: int | None,
    *,
    positive: bool = False,
) -> float:
    raw = step.get(key, default)
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise ScenarioError(
            f"'{key}' must be a number, got {raw!r}", source=src, line=line, column=key
        )
    try:
        value = float(raw)  # a TOML integer may be too large for a float
    except OverflowError:
        value = math.inf
    if not math.isfinite(value):
        shown = "an integer too large for a float" if isinstance(raw, int) else repr(raw)
        raise ScenarioError(
            f"'{key}' must be a finite number, got {shown}", source=src, line=line, column=key
        )
    if key != "amplitude" and (value <= 0 if positive else value < 0):
        raise ScenarioError(
            f"'{key}' must be {'> 0' if positive else '>= 0'}, got {raw!r}",
            source=src,
            line=line,
            column=key,
        )
    return value


def loads_scenario(text: str, *, name: str, source: str = "<string>") -> Scenario:
    """Parse scenario TOML text (gesture names are checked later, against the library).

    Raises:
        ScenarioError: bad TOML, unknown or ill-typed keys, no steps.
    """
    data = parse_toml(text, source=source, error=ScenarioError)
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ScenarioError(
            f"unknown key {unknown[0]!r} (a scenario has {', '.join(sorted(_TOP_KEYS))})",
            source=source,
            column=unknown[0],
        )
    # tomllib keeps no positions: find each [[steps]] header to name lines in messages.
    step_lines = [
        i + 1  # TOML lines end at \n (str.splitlines breaks at U+2028 and more too)
        for i, ln in enumerate(text.split("\n"))
        if re.match(r"\s*\[\[\s*steps\s*\]\]", ln)
    ]
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise ScenarioError("no [[steps]]", source=source, column="steps")
    modes = _modes(data.get("modes", list(MODES)), source, None, "modes")
    steps = []
    for i, raw in enumerate(raw_steps):
        line = step_lines[i] if i < len(step_lines) else None
        bad = sorted(set(raw) - _STEP_KEYS)
        if bad:
            raise ScenarioError(
                f"step {i + 1}: unknown key {bad[0]!r} (known: {', '.join(sorted(_STEP_KEYS))})",
                source=source,
                line=line,
                column=bad[0],
            )
        if "activity" in raw:
            steps.append(_activity_step(raw, i, modes, source, line))
            continue
        if "duration" in raw:
            raise ScenarioError(
                f"step {i + 1}: 'duration' belongs to an activity step (activity = ...)",
                source=source,
                line=line,
                column="duration",
            )
        gesture = raw.get("gesture")
        if not isinstance(gesture, str) or not gesture:
            raise ScenarioError(
                f"step {i + 1}: 'gesture' must be a name",
                source=source,
                line=line,
                column="gesture",
            )
        reps = raw.get("repetitions", 0)
        if isinstance(reps, bool) or not isinstance(reps, int) or reps < 0:
            raise ScenarioError(
                f"step {i + 1}: 'repetitions' must be an integer >= 0, got {reps!r}",
                source=source,
                line=line,
                column="repetitions",
            )
        speed = raw.get("speed")
        transition = raw.get("transition")
        steps.append(
            Step(
                gesture=gesture,
                hold=_number(raw, "hold", 1.0, source, line),
                amplitude=_number(raw, "amplitude", 0.0, source, line),
                speed=None
                if speed is None
                else _number(raw, "speed", 0.0, source, line, positive=True),
                repetitions=reps,
                pause=_number(raw, "pause", 0.25, source, line),
                modes=_modes(raw.get("modes", list(modes)), source, line, "modes"),
                transition=None
                if transition is None
                else _number(raw, "transition", 0.0, source, line, positive=True),
                line=line,
            )
        )
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError("'description' must be text", source=source, column="description")
    return Scenario(name, description, modes, tuple(steps), source)


def _activity_step(
    raw: dict[str, Any], i: int, modes: tuple[int, ...], source: str, line: int | None
) -> Step:
    activity = raw["activity"]
    if activity not in ACTIVITIES:
        raise ScenarioError(
            f"step {i + 1}: unknown activity {activity!r} (known: {', '.join(ACTIVITIES)})",
            source=source,
            line=line,
            column="activity",
        )
    other = sorted(set(raw) & _GESTURE_KEYS)
    if other:
        raise ScenarioError(
            f"step {i + 1}: an activity step takes no {other[0]!r} (only duration, modes)",
            source=source,
            line=line,
            column=other[0],
        )
    if "duration" not in raw:
        raise ScenarioError(
            f"step {i + 1}: an activity step needs a 'duration' (seconds)",
            source=source,
            line=line,
            column="duration",
        )
    return Step(
        gesture="",
        hold=0.0,
        modes=_modes(raw.get("modes", list(modes)), source, line, "modes"),
        line=line,
        activity=str(activity),
        duration=_number(raw, "duration", 0.0, source, line, positive=True),
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file.

    Raises:
        ScenarioError: the file is not UTF-8 text or is malformed.
        FileNotFoundError: it does not exist.
    """
    p = Path(path)
    text = ScenarioError.read_text(p)
    return loads_scenario(text, name=p.stem, source=str(p))


def _builtin_dir() -> Any:
    return resources.files("handyman") / "data" / "scenarios"


def builtin_scenarios() -> tuple[str, ...]:
    """Names of the built-in scenarios."""
    return tuple(sorted(f.name[:-5] for f in _builtin_dir().iterdir() if f.name.endswith(".toml")))


def resolve_scenario(target: str, *, url: str | None = None) -> Scenario:
    """A built-in scenario by name, or a scenario file by path.

    A target with a ``/`` or ending in ``.toml`` is a path; anything else a built-in name.

    Raises:
        SourceURLError: an unknown built-in name.
        ScenarioError: a malformed file.
    """
    if "/" in target or target.endswith(".toml"):
        return load_scenario(target)
    names = builtin_scenarios()
    if target not in names:
        where = f"{url}: " if url else ""
        raise SourceURLError(
            f"{where}unknown scenario {target!r} (built-in: {', '.join(names)}; "
            f"or give a path to a .toml file)"
        )
    f = _builtin_dir() / f"{target}.toml"
    return loads_scenario(f.read_text(encoding="utf-8"), name=target, source=f"<built-in {target}>")
