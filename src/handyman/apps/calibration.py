"""Per-user calibration: fit the gesture library's membership functions to one person.

The shipped library's sets were set for a nominal glove (thesis Table 3.2, widened for an
uncalibrated one, ``docs/gestures.md``). A glove that sits differently on another hand
reads every joint with its own gain and offset, and each person holds each gesture a
little differently, so a set may miss the posture it was made for. :func:`calibrate`
takes the frames one person recorded while holding each gesture (the guided session of
``handyman calibrate``) and returns a *user library*: the same gestures, rules, codes and
states, with the joint sets and the rate sets moved to that person. It is pure: feature
frames in, a frozen :class:`Calibration` out. The session, the files and the clock are
the CLI's (:mod:`handyman.cli.calibrate`).

What is fitted, per angle joint (each step only moves sets; labels and rules stay):

1. **Gain and offset.** Each label's recorded centre (the mean over the gestures that
   require it of their median reading) against the base set's core centre gives a
   straight line ``user = gain · base + offset`` (offset only when one label was
   recorded), and every set of the joint, recorded or not, is mapped through it. An
   increasing affine map leaves every overlap between two sets of the joint unchanged,
   so this step alone keeps the uniqueness proof (:func:`handyman.core.gestures.check_uniqueness`)
   exactly as it was.
2. **Coverage.** Each recorded label's set must give every value of that label's
   recorded range (the 0.5–99.5 % quantiles of each gesture requiring it, pooled, plus
   :data:`MARGIN` counts) a membership of at least :data:`COVER`. A set that does is
   left as step 1 made it; otherwise it is shifted, and only when shifting cannot do it,
   centred on the range and widened. Values of a gesture that accepts several labels
   count for the label whose step-1 set holds them best.
3. **Back-off.** Step 2 can make neighbouring sets overlap. While the uniqueness check
   fails, the joints that told a failing pair apart in the base library are moved back
   along base → step 1 → step 2 (in quarter steps), and a note says so.

The rate sets (one ladder shared by the twelve rate inputs) are mapped to this person's
motion. Everything is read from the base library (its sets, their labels and its motion
floor, the smallest foot: :func:`handyman.apps.experiments.motion_threshold`) and every rate is
computed by :func:`handyman.core.features.compute_features`, so another ladder or another rate
estimator is fitted the same way:

* **Noise.** The held hand's rate noise is the :data:`NOISE_PERCENTILE` percentile of
  ``|rate|`` over the held (static) gestures' frames, on the rate inputs some manipulation
  tests, computed from counts with one-sample spikes removed (:func:`despike`, a running
  median of 3, applied by :func:`samples_from_recording`), and never below what the rate
  estimator makes of a one-count step (:func:`quantum_rate`): a real glove's read-out
  glitch and an 8-bit count's flip move no rate set.
* **Floor.** The fitted motion floor is ``max(noise, min(base floor, slowest stroke /
  SPEED_TO_FOOT))``, a manipulation's stroke speed being the 90th percentile of its
  tested joints' slowest rate: the shipped library's design rule (a still hand fires no
  moving set), and a floor no higher than the base's where the noise allows, low enough
  that the slowest stroke still fires it. A library with a still set (one covering 0,
  the shipped one's ``still``) keeps its floor at least at the base floor, the still
  set's foot: the estimator reads a held joint as exactly 0 and a moving one above that
  foot, so a lower floor would gain no stroke, and the map keeps the still set clear of
  every moving set.
* **Strokes.** Every set's feet and peaks move by ``|v| -> floor + (|v| - base floor) ·
  k``, sign kept, values on the range's edge kept. ``k`` is ``floor / base floor`` (the
  ladder scaled as a whole), larger only where the ladder's outermost set ends inside the
  range below :data:`TOP_MARGIN` times this person's fastest stroke (99th percentile of
  the tested joints' fastest rate), so their fast strokes stay inside the ladder.

Finally the base library, the fitted postures with the base rate sets, and the fitted
postures with the fitted rate sets are evaluated in batch (the engine on all recorded
frames at once, in every master state each gesture is admissible in): per-gesture recall.
A manipulation frame counts while its tested joints move faster than the lower of the
base and the fitted floor, the same frames for all three (a floor is credited with the
strokes it gains and charged with those it loses; a held posture that fires a
manipulation where both are admissible costs the held gesture's recall). The fitted rate
sets are kept unless they recognise the frames worse than the base ones, and the fitted
postures unless they do worse than the base library; a note says what was kept. A part
that does worse is dropped on its own, so a poor rate fit never costs the posture fit.

A user library is an ordinary library file (:func:`dumps_library`, :func:`save_library`);
:func:`load_user_library` also checks that it still fits its base library (same gestures,
labels, codes, states and motions; sets inside their ranges), naming file, line and field.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike, fspath
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..core.features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS, compute_features
from ..core.fuzzy.system import MembershipFunction, Variable
from ..core.gestures import (
    DEFAULT_THRESHOLD,
    KINDS,
    GestureLibrary,
    check_uniqueness,
    field_line,
    loads_library,
    set_overlap,
)
from ..errors import LibraryError, RecordingError
from ..sim.scenarios import resolve_gesture
from .evaluation import runs
from .experiments import gesture_expected, motion_threshold

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from ..edges.glove.recording import Recording

__all__ = [
    "COVER",
    "MARGIN",
    "MIN_FRAMES",
    "NOISE_PERCENTILE",
    "SETTLE_SECONDS",
    "SPEED_TO_FOOT",
    "TIME_EPS",
    "TOP_MARGIN",
    "Calibration",
    "JointFit",
    "SetChange",
    "calibrate",
    "check_user_library",
    "despike",
    "dumps_library",
    "held_rate_noise",
    "load_user_library",
    "plan",
    "quantum_rate",
    "recall",
    "samples_from_recording",
    "save_library",
]

#: Membership a recorded value must at least have in its label's fitted set. Any
#: membership above 0 fires the set; this keeps a recorded value off the set's foot.
COVER = 0.1
#: Counts added on both sides of a label's recorded range before it is covered: another
#: session of the same person holds a posture about this much differently (the virtual
#: operator's trial-to-trial spread is 1.5 counts σ, its slow drift up to 3 counts).
MARGIN = 5.0
#: Percentile of the held hand's rates (despiked counts, :func:`despike`) the fitted
#: motion floor must clear: the shipped library's own design rule (docs/gestures.md).
NOISE_PERCENTILE = 99.99
#: A manipulation's stroke speed (90th percentile of its tested joints' rate) over the
#: motion floor: the ratio the earlier shipped ladder was designed with (150 counts/s
#: strokes, floor at 50).
SPEED_TO_FOOT = 3.0
#: How far past this person's fastest recorded stroke rate the rate ladder must reach.
TOP_MARGIN = 1.25
#: Seconds dropped at the start of each recorded run: the rate estimator's long windows
#: (45 and 25 frames, :data:`handyman.core.features.RATE_WINDOWS`) still see the move into the
#: posture. Measured on subjects 1, 3, 5 (fit 3, seed 1): the held hand's 99.99th
#: percentile rate is 61-120 counts/s after 0.25 s, up to 11.5 after 0.5 s, 0 after 0.75 s.
SETTLE_SECONDS = 0.75
#: Seconds of slack when ``seconds`` of frames are taken (frame times are floats).
TIME_EPS = 1e-9
#: Fewest frames a gesture needs after settling: ``handyman calibrate --seconds 1`` (its
#: shortest) leaves 22 at 90 Hz after the 0.75 s settle.
MIN_FRAMES = 20
#: Limits of a joint's fitted gain; beyond them the recording is not of the gestures asked.
GAIN_LIMITS = (0.25, 4.0)
#: Limits of the fitted motion floor over the base library's (1.2 to 12 counts/s for the
#: shipped floor of 4; with its still set only the upper limit can bind).
RATE_SCALE_LIMITS = (0.3, 3.0)
_LEVELS = (2.0, 1.75, 1.5, 1.25, 1.0, 0.75, 0.5, 0.25, 0.0)  # base=0, step 1=1, step 2=2
_QUANTILES = (0.5, 99.5)
_SHIFT_EPS = 1e-6  # counts


# ====================================================================== results
@dataclass(frozen=True)
class JointFit:
    """Step 1 for one angle joint: ``user = gain · base + offset``.

    Attributes:
        joint: the joint (an :data:`~handyman.core.features.ANGLE_INPUTS` name).
        gain: fitted gain (1 when fewer than two labels were recorded).
        offset: fitted offset, counts.
        labels: the labels whose recordings fixed the line.
        level: how far the joint's sets went: 2 fitted and covering, 1 gain and offset
            only, 0 the base sets (in between: a blend, after a back-off).
    """

    joint: str
    gain: float
    offset: float
    labels: tuple[str, ...]
    level: float


@dataclass(frozen=True)
class SetChange:
    """One set that calibration moved.

    Attributes:
        input: the input variable's name.
        label: the set's label.
        before: the base library's parameters.
        after: the user library's parameters.
    """

    input: str
    label: str
    before: tuple[float, ...]
    after: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class Calibration:
    """What :func:`calibrate` returns.

    Attributes:
        library: the user library (the base library itself when ``kept_base``).
        base: the base library.
        recall_before: gesture -> recall of the base library on its recorded frames
            (mean over the master states it is admissible in); None without counted frames.
        recall_after: the same for ``library``.
        frames: gesture -> counted frames (a manipulation's only while it moves).
        joints: joint -> its :class:`JointFit`.
        noise: the held hand's rate noise, counts/s (:func:`held_rate_noise`, at least
            :func:`quantum_rate`); None when no held posture was recorded.
        speeds: manipulation -> its stroke speed, counts/s (90th percentile of its tested
            joints' slowest rate).
        rate_floor: (base, fitted) motion floor, counts/s: the smallest rate-set foot;
            frames of a manipulation count while its tested joints move faster than the
            lower one.
        rate_slope: ``k`` of the rate map ``|v| -> floor + (|v| - base floor) · k``.
        rates_fitted: True when ``library`` has the fitted rate sets (which may equal the
            base's), False when the fitted ones did worse and the base's were kept.
        changes: the sets that moved.
        notes: what was adjusted, backed off or kept, one line each.
        kept_base: True when the fitted postures were no better and the base was kept.
        overlap: (base, fitted) largest overlap of two gestures sharing a state.
        threshold: the uniqueness threshold the user library keeps.
    """

    library: GestureLibrary
    base: GestureLibrary
    recall_before: Mapping[str, float | None] = field(hash=False)
    recall_after: Mapping[str, float | None] = field(hash=False)
    frames: Mapping[str, int] = field(hash=False)
    joints: Mapping[str, JointFit] = field(hash=False)
    noise: float | None
    speeds: Mapping[str, float] = field(hash=False)
    rate_floor: tuple[float, float]
    rate_slope: float
    rates_fitted: bool
    changes: tuple[SetChange, ...]
    notes: tuple[str, ...]
    kept_base: bool
    overlap: tuple[float, float]
    threshold: float = DEFAULT_THRESHOLD

    def __post_init__(self) -> None:
        for name in ("recall_before", "recall_after", "frames", "joints", "speeds"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    @property
    def accuracy_before(self) -> float:
        """Frame-weighted recall of the base library over every recorded gesture."""
        return _weighted(self.recall_before, self.frames)

    @property
    def accuracy_after(self) -> float:
        """Frame-weighted recall of the user library over every recorded gesture."""
        return _weighted(self.recall_after, self.frames)

    def table(self) -> str:
        """The summary as plain text: per-gesture recall, then what changed."""

        def pct(x: float | None) -> str:
            return "   -" if x is None else f"{100 * x:5.1f}"

        rows = [f"{'gesture':<14}{'frames':>7}{'default %':>11}{'calibrated %':>14}"]
        for name in self.frames:
            rows.append(
                f"{name:<14}{self.frames[name]:>7}{pct(self.recall_before[name]):>11}"
                f"{pct(self.recall_after[name]):>14}"
            )
        rows.append(
            f"{'all':<14}{sum(self.frames.values()):>7}{pct(self.accuracy_before):>11}"
            f"{pct(self.accuracy_after):>14}"
        )
        rows.append("")
        rows.append(f"{'joint':<8}{'gain':>7}{'offset':>9}  {'from':<10}{'level':>6}")
        for j in self.joints.values():
            rows.append(
                f"{j.joint:<8}{j.gain:>7.3f}{j.offset:>+9.1f}  {'/'.join(j.labels) or '-':<10}"
                f"{j.level:>6.2f}"
            )
        noise = "-" if self.noise is None else f"{self.noise:.1f}"
        rows.append(
            f"rates: motion floor {self.rate_floor[0]:g} -> {self.rate_floor[1]:.1f} counts/s "
            f"(held hand's noise {noise}, slope {self.rate_slope:.3f}"
            f"{'' if self.rates_fitted else ', base rate sets kept'})"
        )
        rows.append(
            f"uniqueness: largest shared overlap {self.overlap[0]:.3f} -> {self.overlap[1]:.3f}"
            f" (threshold {self.threshold:g})"
        )
        rows.extend(f"note: {n}" for n in self.notes)
        return "\n".join(rows)


def _weighted(recall: Mapping[str, float | None], frames: Mapping[str, int]) -> float:
    hits = sum((recall[g] or 0.0) * n for g, n in frames.items() if recall[g] is not None)
    total = sum(n for g, n in frames.items() if recall[g] is not None)
    return hits / total if total else 0.0


# ====================================================================== the plan
def plan(lib: GestureLibrary, mode: int | None = None) -> tuple[str, ...]:
    """The gestures a calibration session asks for, in the order it asks.

    Standby first, then the formations, the grasps and the manipulations (file order
    within each kind). ``mode`` 2, 3 or 5 keeps the gestures that finger mode uses (its
    formation and grasp, the manipulations admissible in its manipulation state) and the
    pistol grip's; None keeps every gesture.
    """
    if mode is None:
        wanted = set(lib.names)
    else:
        wanted = {"standby", resolve_gesture("@formation", mode), resolve_gesture("@grasp", mode)}
        for name, g in lib.gestures.items():
            states = set(g.admissible)
            manipulation = {f"manipulation{mode}", "manipulation_pistol"} & states
            if (g.kind == "manipulation" and manipulation) or (
                g.kind == "grasp" and "manipulation_pistol" in states
            ):
                wanted.add(name)
    order = {k: i for i, k in enumerate(KINDS)}
    names = [n for n in lib.names if n in wanted]
    return tuple(sorted(names, key=lambda n: order[lib.gestures[n].kind]))


# ====================================================================== samples
def despike(raw: ArrayLike) -> NDArray[np.int64]:
    """Counts with one-sample spikes removed: a running median of 3 frames per sensor.

    A value that jumps away for one frame and back is replaced by its neighbours'; steps,
    ramps and strokes (monotone over three frames) pass unchanged, and so do the first
    and the last frame.

    Args:
        raw: (n, k) counts, consecutive frames.

    Returns:
        (n, k) int64 counts.
    """
    x = np.asarray(raw).astype(np.int64)  # (n, k)
    out = x.copy()
    if len(x) >= 3:
        out[1:-1] = np.median(np.stack([x[:-2], x[1:-1], x[2:]]), axis=0).astype(np.int64)
    return out


def samples_from_recording(
    recording: Recording,
    names: Sequence[str],
    *,
    seconds: float | None = None,
    settle: float = SETTLE_SECONDS,
    min_frames: int = MIN_FRAMES,
    spikes: bool = True,
) -> dict[str, NDArray[np.float64]]:
    """Feature frames per gesture from a labelled calibration recording.

    Features are computed over the whole recording (so rates are continuous), from its
    counts with one-sample spikes removed (:func:`despike`; ``spikes=False`` keeps them):
    calibration fits the person, not the glove's read-out glitches. With
    ``seconds``, a gesture keeps only the first ``seconds`` of its first run of frames
    (what ``handyman calibrate --seconds`` records from a labelled source); then each run
    loses its first ``settle`` seconds.

    Returns:
        gesture -> (n, 22) features, for every name in ``names``.

    Raises:
        RecordingError: the recording has no labels, or too few frames of a gesture;
            names the file and the ``label`` column.
    """
    src = recording.source or recording.meta.get("source") or "<recording>"
    if recording.labels is None:
        raise RecordingError(
            "a calibration recording needs a label column (the gesture held on each frame)",
            source=src,
            column="label",
        )
    raw = despike(recording.raw) if spikes else recording.raw
    features = compute_features(raw, recording.rate)  # (n, 22)
    drop = round(settle * recording.rate)
    out: dict[str, NDArray[np.float64]] = {}
    for name in names:
        spans = runs(recording.labels == name)
        if seconds is not None:
            # Only the first run, its first `seconds` (t never decreases: a prefix).
            spans = [
                (a, a + int(np.sum(recording.t[a:b] < recording.t[a] + seconds - TIME_EPS)))
                for a, b in spans[:1]
            ]
        keep = np.zeros(len(recording), dtype=bool)
        for a, b in spans:
            keep[a + drop : b] = True  # each run settles first
        n = int(keep.sum())
        if n < min_frames:
            what = "no frames" if not spans else f"only {n} frames after settling"
            raise RecordingError(
                f"{what} labelled {name!r}; calibration needs at least {min_frames} of every "
                f"gesture it asks for ({', '.join(names)})",
                source=src,
                column="label",
            )
        out[name] = features[keep]
    return out


# ====================================================================== evaluation
def recall(
    lib: GestureLibrary,
    samples: Mapping[str, ArrayLike],
    *,
    counted_by: GestureLibrary | None = None,
    threshold: float | None = None,
) -> tuple[dict[str, float | None], dict[str, int]]:
    """Per-gesture recall of ``lib`` on labelled feature frames, in batch.

    One engine call on every gesture's counted frames gives each output set's strength;
    then, for every master state a gesture is admissible in, a frame is recognised as the
    gesture when its set is the only one of that state's gestures that fires. That is
    :class:`~handyman.core.recognizers.fuzzy.FuzzyRecognizer`'s decision in the state (a lone firing
    set defuzzifies to exactly its code, two firing sets are ambiguous, a library
    invariant) without building one engine per state. A gesture's recall is the fraction
    of its (frame, state) pairs recognised as it.

    Args:
        lib: the library to evaluate.
        samples: gesture -> (n, 22) features.
        counted_by: the library whose motion threshold selects a manipulation's counted
            frames (default ``lib``): pass the base library to compare two libraries
            on the same frames.
        threshold: the motion threshold itself, counts/s (overrides ``counted_by``).

    Returns:
        (gesture -> recall or None without counted frames, gesture -> counted frames).
    """
    ref = counted_by if counted_by is not None else lib
    counted = {}
    for name, F in samples.items():
        X = np.asarray(F, dtype=np.float64)
        counted[name] = X[gesture_expected(ref, name, X, threshold)]
    names = [n for n in counted if len(counted[n])]
    out: dict[str, float | None] = dict.fromkeys(counted)
    if names:
        X = np.vstack([counted[n] for n in names])  # (m, 22)
        fired = lib.fis().engine().set_strengths(X, on_out_of_range="ignore")[0] > 0  # (m, g)
        k = 0
        for name in names:
            m = len(counted[name])
            rows = fired[k : k + m]  # (m_g, g)
            k += m
            col = lib.names.index(name)
            hits = 0
            states = lib.gestures[name].admissible
            for state in states:
                adm = [lib.names.index(n) for n in lib.admissible(state)]
                alone = rows[:, col] & (rows[:, adm].sum(axis=1) == 1)
                hits += int(alone.sum())
            out[name] = hits / (m * len(states))
    return out, {n: len(F) for n, F in counted.items()}


# ====================================================================== fitting
def _core(params: Sequence[float]) -> tuple[float, float]:
    """(left, right) end of a trimf/trapmf core."""
    return (params[1], params[1]) if len(params) == 3 else (params[1], params[2])


def _clip_params(params: Sequence[float], lo: float, hi: float) -> tuple[float, ...]:
    return tuple(float(min(max(p, lo), hi)) for p in params)


def _mu(params: Sequence[float], x: NDArray[np.float64]) -> NDArray[np.float64]:
    return MembershipFunction("x", "trimf" if len(params) == 3 else "trapmf", tuple(params))(x)


def _cover(
    params: Sequence[float], lo: float, hi: float, rng: tuple[float, float]
) -> tuple[float, ...]:
    """Step 2: ``params`` changed as little as possible so that all of [lo, hi] has
    membership >= COVER: unchanged if it does already, else shifted, else centred on
    [lo, hi] and widened; clipped to ``rng``."""
    left, right = _core(params)
    a, d = params[0], params[-1]
    # A shift t keeps the shape. mu(lo) >= COVER needs t <= t_max (lo on the rising side
    # or the core; on the falling side mu(hi) <= mu(lo) binds), mu(hi) >= COVER t >= t_min.
    t_max = lo - a - COVER * (left - a)
    t_min = hi - d + COVER * (d - right)
    if t_min <= 0.0 <= t_max:
        return _clip_params(params, *rng)
    # Stop a hair inside the bound: a shoulder (a == b) shifted exactly onto lo by a
    # rounded t could miss it.
    t_min, t_max = t_min + _SHIFT_EPS, t_max - _SHIFT_EPS
    if t_min <= t_max:
        t = min(max(0.0, t_min), t_max)
        return _clip_params([v + t for v in params], *rng)
    shift = (lo + hi) / 2.0 - (left + right) / 2.0
    p = [v + shift for v in params]
    left, right = left + shift, right + shift
    if lo < left:
        p[0] = min(p[0], (lo - COVER * left) / (1.0 - COVER))
    if hi > right:
        p[-1] = max(p[-1], (hi - COVER * right) / (1.0 - COVER))
    return _clip_params(p, *rng)


def _blend(
    base: Sequence[float], step1: Sequence[float], step2: Sequence[float], level: float
) -> tuple[float, ...]:
    if level >= 1.0:
        t = level - 1.0
        return tuple(s1 + t * (s2 - s1) for s1, s2 in zip(step1, step2, strict=True))
    return tuple(b + level * (s1 - b) for b, s1 in zip(base, step1, strict=True))


@dataclass
class _JointPlan:
    gain: float
    offset: float
    labels: tuple[str, ...]
    base: list[tuple[float, ...]]
    step1: list[tuple[float, ...]]
    step2: list[tuple[float, ...]]


def _fit_joint(
    var: Variable,
    lib: GestureLibrary,
    samples: Mapping[str, NDArray[np.float64]],
    notes: list[str],
) -> _JointPlan:
    col = ANGLE_INPUTS.index(var.name)
    labels = [mf.name for mf in var.mfs]
    base = [mf.params for mf in var.mfs]
    rng = var.range
    single: dict[str, list[NDArray[np.float64]]] = {lbl: [] for lbl in labels}
    multi: list[tuple[tuple[str, ...], NDArray[np.float64]]] = []
    for name, F in samples.items():
        accepted = lib.gestures[name].posture.get(var.name)
        if not accepted:
            continue
        x = F[:, col]
        if len(accepted) == 1:
            single[accepted[0]].append(x)
        else:
            multi.append((accepted, x))
    # Step 1: a line through (base core centre, recorded centre) of each recorded label.
    pts = [
        (sum(_core(base[labels.index(lbl)])) / 2.0, float(np.mean([np.median(x) for x in xs])))
        for lbl, xs in single.items()
        if xs
    ]
    used = tuple(lbl for lbl, xs in single.items() if xs)
    gain, offset = 1.0, 0.0
    if len(pts) >= 2:
        bx, ux = np.array(pts).T
        gain = float(np.polyfit(bx, ux, 1)[0])
        lo_g, hi_g = GAIN_LIMITS
        if not lo_g <= gain <= hi_g:
            notes.append(
                f"{var.name}: fitted gain {gain:.2f} is outside {lo_g:g}..{hi_g:g}; clipped"
            )
            gain = min(max(gain, lo_g), hi_g)
        offset = float(np.mean(ux - gain * bx))
    elif pts:
        offset = pts[0][1] - pts[0][0]
    step1 = [_clip_params([gain * v + offset for v in p], *rng) for p in base]
    # Step 2: cover each label's recorded range; several accepted labels: the best holder.
    pooled: dict[str, list[NDArray[np.float64]]] = {lbl: list(xs) for lbl, xs in single.items()}
    for accepted, x in multi:
        idx = [labels.index(lbl) for lbl in accepted]
        mu = np.stack([_mu(step1[i], x) for i in idx])  # (k, n)
        best = np.argmax(mu, axis=0)
        for k, lbl in enumerate(accepted):
            if np.any(best == k):
                pooled[lbl].append(x[best == k])
    step2 = list(step1)
    for i, lbl in enumerate(labels):
        xs = [x for x in pooled[lbl] if len(x)]
        if not xs:
            continue
        lo = min(float(np.percentile(x, _QUANTILES[0])) for x in xs) - MARGIN
        hi = max(float(np.percentile(x, _QUANTILES[1])) for x in xs) + MARGIN
        step2[i] = _cover(step1[i], lo, hi, rng)
    return _JointPlan(gain, offset, used, base, step1, step2)


def _tested_rate_columns(lib: GestureLibrary) -> list[int]:
    """Feature columns of the rate inputs some manipulation's rules test."""
    tested = {f"D_{j}" for g in lib.gestures.values() if g.motion for j in g.motion.rates}
    return [FEATURE_NAMES.index(n) for n in RATE_INPUTS if n in tested]


def held_rate_noise(lib: GestureLibrary, samples: Mapping[str, ArrayLike]) -> float | None:
    """The held hand's rate noise, counts/s: the :data:`NOISE_PERCENTILE` percentile of
    ``|rate|`` over the static gestures' frames, on the rate inputs some manipulation of
    ``lib`` tests (only those fire a rule). None when no static gesture is in ``samples``.

    Pass frames computed from despiked counts (:func:`samples_from_recording` does):
    a single one-sample spike of h counts is a rate of about 10·h counts/s for six frames
    of the shipped estimator, and would set this percentile on its own.
    """
    cols = _tested_rate_columns(lib)
    held = [
        np.abs(np.asarray(F, dtype=np.float64)[:, cols]).ravel()
        for n, F in samples.items()
        if lib.gestures[n].is_static
    ]
    if not held or not cols:
        return None
    return float(np.percentile(np.concatenate(held), NOISE_PERCENTILE))


def quantum_rate(rate_hz: float) -> float:
    """The largest ``|rate|`` :func:`handyman.core.features.compute_features` gives for a
    one-count step: what an 8-bit count flipping once (quantisation, a glove's read-out
    hysteresis) looks like to the rate inputs, counts/s."""
    n = max(int(4 * rate_hz), 8)  # long enough for a long estimator window to fill
    raw = np.full((2 * n, len(FEATURE_NAMES)), 128, dtype=np.int64)  # (2n, 22)
    raw[n:] += 1
    rates = compute_features(raw, rate_hz)[n // 2 :, len(ANGLE_INPUTS) :]  # after the start
    return float(np.max(np.abs(rates)))


@dataclass(frozen=True)
class _RateFit:
    noise: float | None
    speeds: dict[str, float]
    floor0: float
    floor: float
    slope: float

    def apply(self, var: Variable) -> tuple[MembershipFunction, ...]:
        """``var``'s sets through ``|v| -> floor + (|v| - floor0) · slope``."""
        lo, hi = var.range
        out = []
        for mf in var.mfs:
            p = [
                v
                if v in (lo, hi)
                else float(np.sign(v)) * (self.floor + (abs(v) - self.floor0) * self.slope)
                for v in mf.params
            ]
            out.append(MembershipFunction(mf.name, mf.type, _clip_params(p, lo, hi)))
        return tuple(out)


def _rate_fit(
    lib: GestureLibrary,
    samples: Mapping[str, NDArray[np.float64]],
    rate_hz: float,
    notes: list[str],
) -> _RateFit:
    """The person's motion floor and stroke speeds, and the rate map that follows."""
    floor0 = motion_threshold(lib)
    held = held_rate_noise(lib, samples)
    quantum = quantum_rate(rate_hz)
    noise = None if held is None else max(held, quantum)
    speeds: dict[str, float] = {}
    fastest = 0.0
    for name, F in samples.items():
        motion = lib.gestures[name].motion
        if motion is not None:
            cols = [FEATURE_NAMES.index(f"D_{j}") for j in motion.rates]
            r = np.abs(F[:, cols])  # (n, j)
            speeds[name] = float(np.percentile(r.min(axis=1), 90))
            fastest = max(fastest, float(np.percentile(r.max(axis=1), 99)))
    same = _RateFit(noise, speeds, floor0, floor0, 1.0)
    if noise is None or not speeds:
        notes.append("rates: not fitted (needs held postures and manipulations recorded)")
        return same
    if floor0 <= 0.0:
        notes.append("rates: not fitted (a base rate set reaches 0: no motion floor to move)")
        return same
    slowest = min(speeds, key=lambda n: speeds[n])
    var = lib.inputs[len(ANGLE_INPUTS)]
    # A still set (covering 0) is the estimator's own "at rest": the floor is its foot
    # and never goes below it (the map keeps still and moving sets apart).
    lowest = floor0 if any(mf.params[0] < 0 < mf.params[-1] for mf in var.mfs) else 0.0
    floor = max(noise, lowest, min(floor0, speeds[slowest] / SPEED_TO_FOOT))
    lo_s, hi_s = RATE_SCALE_LIMITS
    if not lo_s <= floor / floor0 <= hi_s:
        notes.append(
            f"rates: fitted floor {floor:.1f} is outside {lo_s:g}..{hi_s:g} times the base "
            f"floor {floor0:g}; clipped"
        )
        floor = min(max(floor, lo_s * floor0), hi_s * floor0)
    slope = floor / floor0
    edge = min(abs(v) for v in var.range)
    top = max(abs(v) for mf in var.mfs for v in mf.params)  # the ladder's outer end
    want = min(TOP_MARGIN * fastest, edge)
    if top < edge and top > floor0 and floor + (top - floor0) * slope < want:
        slope = (want - floor) / (top - floor0)
        notes.append(
            f"rates: ladder stretched to end at {want:.0f} counts/s ({TOP_MARGIN:g} x the "
            f"fastest stroke rate, {fastest:.0f})"
        )
    notes.append(
        f"rates: motion floor {floor0:g} -> {floor:.1f} counts/s (held hand's rate noise "
        f"{noise:.1f} counts/s at {NOISE_PERCENTILE:g} %, despiked, at least {quantum:.1f} for "
        f"a one-count step; slowest manipulation {slowest} {speeds[slowest]:.0f} counts/s)"
    )
    if noise > speeds[slowest] / SPEED_TO_FOOT:
        notes.append(
            f"rates: the floor stays above the held hand's noise, less than "
            f"{SPEED_TO_FOOT:g} times below "
            f"{slowest}'s speed: perform {slowest} faster to make it easier to recognise"
        )
    return _RateFit(noise, speeds, floor0, floor, slope)


def _build(
    base: GestureLibrary,
    joints: Mapping[str, _JointPlan],
    levels: Mapping[str, float],
    rates: _RateFit | None,
    description: str,
) -> GestureLibrary:
    """The library with the joints' sets at ``levels`` and the rate sets through
    ``rates`` (None: the base library's)."""
    inputs = []
    neutral = dict(base.neutral)
    for var in base.inputs:
        jp = joints.get(var.name)
        if jp is not None:
            level = levels[var.name]
            mfs = tuple(
                MembershipFunction(mf.name, mf.type, _blend(b, s1, s2, level))
                for mf, b, s1, s2 in zip(var.mfs, jp.base, jp.step1, jp.step2, strict=True)
            )
            # Don't-care joints' comfortable value, in this glove's counts (prototypes).
            b = base.neutral[var.name]
            mapped = b + min(level, 1.0) * (jp.gain * b + jp.offset - b)
            neutral[var.name] = min(max(mapped, var.range[0]), var.range[1])
            inputs.append(Variable(var.name, var.range, mfs))
        elif var.name in RATE_INPUTS and rates is not None:
            inputs.append(Variable(var.name, var.range, rates.apply(var)))
        else:
            inputs.append(var)
    return GestureLibrary(
        name=base.name,
        inputs=tuple(inputs),
        output=base.output,
        gestures=base.gestures,
        neutral=neutral,
        description=description,
        source="<calibrated>",
    )


def _joint_overlap(lib: GestureLibrary, a: str, b: str, joint: str) -> float:
    """Largest overlap of gestures ``a`` and ``b``'s accepted sets on ``joint`` (1 when
    either does not care)."""
    la, lb = lib.gestures[a].posture.get(joint), lib.gestures[b].posture.get(joint)
    if not la or not lb:
        return 1.0
    sets = {mf.name: mf for mf in lib.inputs[ANGLE_INPUTS.index(joint)].mfs}
    return max(set_overlap(sets[x], sets[y]) for x, y in itertools.product(la, lb))


def _separating_joints(base: GestureLibrary, a: str, b: str, threshold: float) -> list[str]:
    """Angle joints on which the base library keeps gestures ``a`` and ``b`` apart."""
    return [j for j in ANGLE_INPUTS if _joint_overlap(base, a, b, j) <= threshold]


def calibrate(
    base: GestureLibrary,
    samples: Mapping[str, ArrayLike],
    *,
    threshold: float = DEFAULT_THRESHOLD,
    who: str = "",
    rate_hz: float = 90.0,
) -> Calibration:
    """Fit ``base`` to one person's recorded gestures (module docstring).

    Args:
        base: the library to start from.
        samples: gesture name -> (n, 22) feature frames (:func:`handyman.core.features.
            compute_features` order, from despiked counts: :func:`samples_from_recording`)
            recorded while the person held or performed it; any subset of the library's
            gestures.
        threshold: the uniqueness threshold the user library must keep.
        who: words for the user library's description (e.g. the glove URL).
        rate_hz: the frames' rate, Hz (for :func:`quantum_rate`).

    Returns:
        The frozen :class:`Calibration`.

    Raises:
        ValueError: no samples, an unknown gesture, or frames of the wrong shape.
    """
    if not samples:
        raise ValueError("calibration needs the frames of at least one gesture")
    frames: dict[str, NDArray[np.float64]] = {}
    for name, F in samples.items():
        if name not in base.gestures:
            raise ValueError(f"unknown gesture {name!r} (library: {', '.join(base.names)})")
        X = np.asarray(F, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES) or len(X) == 0:
            raise ValueError(
                f"{name}: features must have shape (n, {len(FEATURE_NAMES)}), n > 0; got {X.shape}"
            )
        if not np.isfinite(X).all():
            raise ValueError(f"{name}: features must be finite")
        frames[name] = X
    notes: list[str] = []
    joints = {
        v.name: _fit_joint(v, base, frames, notes) for v in base.inputs if v.name in ANGLE_INPUTS
    }
    rates = _rate_fit(base, frames, rate_hz, notes)
    description = f"{base.description} -- calibrated" + (f" for {who}" if who else "")
    levels = dict.fromkeys(joints, _LEVELS[0])
    backed: dict[str, list[str]] = {}
    # Pairs the base library itself lets overlap are not calibration's to fix.
    base_report = check_uniqueness(base, threshold)
    known = {(a, b) for a, b, _ in base_report.violations}
    if known:
        notes.append(
            "the base library fails its own uniqueness check for "
            + ", ".join(f"{a}/{b}" for a, b in sorted(known))
        )
    while True:
        lib = _build(base, joints, levels, rates, description)
        report = check_uniqueness(lib, threshold)
        violations = [(a, b) for a, b, _ in report.violations if (a, b) not in known]
        moved = False
        for a, b in violations:
            # Any one separating joint back under the threshold parts the pair: take
            # the one that is closest to it.
            room = [j for j in _separating_joints(base, a, b, threshold) if levels[j] > 0]
            if room:
                j = min(room, key=lambda j: _joint_overlap(lib, a, b, j))
                levels[j] = _LEVELS[_LEVELS.index(levels[j]) + 1]
                backed.setdefault(j, []).append(f"{a}/{b}")
                moved = True
        if not moved:
            # With the shipped library only an empty list gets here: a pair's separating
            # joints at level 0 hold the base sets, whose overlap is under the threshold.
            # A base whose rules tell a pair apart on no single joint can leave some.
            break
    for j, pairs in backed.items():
        notes.append(
            f"{j}: backed off to level {levels[j]:g} of 2 to keep "
            f"{', '.join(dict.fromkeys(pairs))} apart"
        )
    # Every library is scored on the same frames: a manipulation's while its tested
    # joints move faster than the lower floor (strictly: a set's foot fires 0), so a
    # floor is credited with the strokes it gains and charged with those it loses.
    moving = float(np.nextafter(min(rates.floor, rates.floor0), np.inf))
    same_rates = rates.floor == rates.floor0 and rates.slope == 1.0
    postures = lib if same_rates else _build(base, joints, levels, None, description)
    before, counted = recall(base, frames, threshold=moving)
    after, _ = recall(lib, frames, threshold=moving)
    fitted = after if same_rates else recall(postures, frames, threshold=moving)[0]
    score = {k: _weighted(r, counted) for k, r in (("base", before), ("p", fitted), ("r", after))}
    kept, fitted_rates = True, False
    if violations:
        notes.append(
            "could not keep "
            + ", ".join(f"{a}/{b}" for a, b in violations)
            + " apart by backing off one joint: base kept"
        )
    elif max(score["p"], score["r"]) < score["base"]:
        notes.append(
            f"the fitted library recognised the recorded frames worse ({score['base']:.3f} "
            f"with the base library, {max(score['p'], score['r']):.3f} fitted): base kept"
        )
    else:
        kept = False
        fitted_rates = same_rates or score["r"] >= score["p"]
        if not fitted_rates:
            notes.append(
                f"the fitted rate sets recognised the recorded frames worse ({score['r']:.3f}, "
                f"{score['p']:.3f} with the base rate sets): base rate sets kept"
            )
            lib, after = postures, fitted
    if kept:
        lib, after, report = base, before, base_report
    changes = tuple(
        SetChange(vb.name, mb.name, mb.params, mu.params)
        for vb, vu in zip(base.inputs, lib.inputs, strict=True)
        for mb, mu in zip(vb.mfs, vu.mfs, strict=True)
        if mb.params != mu.params and (vb.name in ANGLE_INPUTS or vb.name == RATE_INPUTS[0])
    )
    fits = {
        j: JointFit(j, jp.gain, jp.offset, jp.labels, 0.0 if kept else levels[j])
        for j, jp in joints.items()
    }
    return Calibration(
        library=lib,
        base=base,
        recall_before=before,
        recall_after=after,
        frames=counted,
        joints=fits,
        noise=rates.noise,
        speeds=rates.speeds,
        rate_floor=(rates.floor0, rates.floor if fitted_rates else rates.floor0),
        rate_slope=rates.slope if fitted_rates else 1.0,
        rates_fitted=fitted_rates,
        changes=changes,
        notes=tuple(notes),
        kept_base=kept,
        overlap=(base_report.max_shared(), report.max_shared()),
        threshold=threshold,
    )


# ====================================================================== files
def _toml_str(s: str) -> str:
    out = ['"']
    for ch in s:
        code = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_key(s: str) -> str:
    bare = s and all(c.isascii() and (c.isalnum() or c in "_-") for c in s)
    return s if bare else _toml_str(s)


def _toml_num(x: float) -> str:
    return repr(float(x))


def _toml_array(xs: Sequence[float]) -> str:
    return "[" + ", ".join(_toml_num(x) for x in xs) + "]"


def _labels(lbls: Sequence[str]) -> str:
    if len(lbls) == 1:
        return _toml_str(lbls[0])
    return "[" + ", ".join(_toml_str(x) for x in lbls) + "]"


def dumps_library(lib: GestureLibrary, *, header: Sequence[str] = ()) -> str:
    """A library as TOML text that :func:`handyman.core.gestures.loads_library` reads back to
    an equal library (every field but ``source``; floats keep every bit).

    Args:
        lib: the library (a user library from :func:`calibrate`, or any loaded one).
        header: comment lines written first (without ``#``).
    """
    angles = lib.inputs[: len(ANGLE_INPUTS)]
    rates = lib.inputs[len(ANGLE_INPUTS) :]
    out = [f"# {line}".rstrip() for line in header]
    if out:
        out.append("")
    out += [
        "[library]",
        f"name = {_toml_str(lib.name)}",
        f"description = {_toml_str(lib.description)}",
        f"output = {_toml_str(lib.output.name)}",
        f"output_range = {_toml_array(lib.output.range)}",
        f"output_halfwidth = {_toml_num(_halfwidth(lib))}",
        "",
        "[angles]",
        f"range = {_toml_array(angles[0].range)}",
        "",
        "[angles.sets]",
    ]
    for v in angles:
        sets = ", ".join(f"{_toml_key(mf.name)} = {_toml_array(mf.params)}" for mf in v.mfs)
        out.append(f"{_toml_key(v.name)} = {{ {sets} }}")
    out += ["", "[angles.neutral]"]
    out += [f"{_toml_key(j)} = {_toml_num(lib.neutral[j])}" for j in ANGLE_INPUTS]
    out += [
        "",
        "[rates]",
        "inputs = [" + ", ".join(_toml_str(v.name) for v in rates) + "]",
        f"range = {_toml_array(rates[0].range)}",
        "",
        "[rates.sets]",
    ]
    out += [f"{_toml_key(mf.name)} = {_toml_array(mf.params)}" for mf in rates[0].mfs]
    for g in lib.gestures.values():
        key = f"gestures.{_toml_key(g.name)}"
        out += [
            "",
            f"[{key}]",
            f"code = {g.code}",
            f"kind = {_toml_str(g.kind)}",
            f"description = {_toml_str(g.description)}",
            f"source = {_toml_str(g.source)}",
            "admissible = [" + ", ".join(_toml_str(s) for s in g.admissible) + "]",
        ]
        if g.still:
            out.append("still = [" + ", ".join(_toml_str(j) for j in g.still) + "]")
        if g.posture:
            out += ["", f"[{key}.posture]"]
            out += [f"{_toml_key(j)} = {_labels(lbls)}" for j, lbls in g.posture.items()]
        if g.motion is not None:
            m = g.motion
            joints = ", ".join(f"[{_toml_str(j)}, {d}]" for j, d in m.joints)
            out += [
                "",
                f"[{key}.motion]",
                f"joints = [{joints}]",
                "rates = [" + ", ".join(_toml_str(j) for j in m.rates) + "]",
                f"dof = {_toml_str(m.dof)}",
                f"measured_on = {_toml_str(m.measured_on)}",
            ]
        if g.prototype_overrides:
            out += ["", f"[{key}.prototype]"]
            out += [f"{_toml_key(j)} = {_toml_num(v)}" for j, v in g.prototype_overrides.items()]
    return "\n".join(out) + "\n"


def _halfwidth(lib: GestureLibrary) -> float:
    p = lib.output.mfs[0].params
    return float(p[1] - p[0])


def save_library(
    lib: GestureLibrary, path: str | PathLike[str], *, header: Sequence[str] = ()
) -> Path:
    """Write ``lib`` as TOML to ``path`` and its generated FIS next to it (same name,
    ``.fis``); returns the ``.fis`` path. Both texts are made before either file is
    opened, and a write that fails removes the files it created.

    Raises:
        OSError: a file could not be written (no file it created is left behind).
    """
    from ..core.fuzzy.fisfile import dumps_fis

    p = Path(path)
    fis_path = p.with_suffix(".fis")
    texts = ((p, dumps_library(lib, header=header)), (fis_path, dumps_fis(lib.fis())))
    created: list[Path] = []
    try:
        for target, text in texts:
            new = not target.exists()
            with open(target, "w", encoding="utf-8", newline="\n") as f:
                if new:
                    created.append(target)
                f.write(text)
    except OSError:
        for target in created:
            target.unlink(missing_ok=True)
        raise
    return fis_path


def check_user_library(
    user: GestureLibrary, base: GestureLibrary, *, text: str | None = None
) -> None:
    """Check that a user library still fits ``base``: the same inputs and labels, output,
    gestures (codes, kinds, states, postures, motions, still joints), and every set inside its
    variable's range. ``text`` (the user library's TOML) locates the line.

    Raises:
        LibraryError: naming the user library's file, the line and the field.
    """

    def fail(path: str, problem: str) -> LibraryError:
        line = None
        if text is not None:
            # "gestures" has no header of its own: point at the first gesture's.
            at = f"gestures.{user.names[0]}" if path == "gestures" else path
            line = field_line(text, at)
        return LibraryError(f"{path}: {problem}", source=user.source, line=line)

    what = f"the base library ({base.source})"
    for vb, vu in zip(base.inputs, user.inputs, strict=True):
        table = "angles.sets" if vb.name in ANGLE_INPUTS else "rates.sets"
        where = f"{table}.{vb.name}" if vb.name in ANGLE_INPUTS else table
        lb, lu = [m.name for m in vb.mfs], [m.name for m in vu.mfs]
        if lb != lu:
            raise fail(where, f"labels {', '.join(lu)} differ from {what}: {', '.join(lb)}")
        if vb.range != vu.range:
            rng = "angles.range" if vb.name in ANGLE_INPUTS else "rates.range"
            raise fail(rng, f"range {list(vu.range)} differs from {what}: {list(vb.range)}")
        lo, hi = vu.range
        for mf in vu.mfs:
            if mf.params[0] < lo or mf.params[-1] > hi:
                at = f"{where}.{mf.name}" if vb.name in ANGLE_INPUTS else f"{table}.{mf.name}"
                raise fail(
                    at,
                    f"set [{', '.join(f'{v:g}' for v in mf.params)}] reaches outside the "
                    f"range [{lo:g}, {hi:g}]",
                )
    for name in base.names:
        if name not in user.gestures:
            raise fail("gestures", f"gesture {name!r} of {what} is missing")
    for name, gu in user.gestures.items():
        gb = base.gestures.get(name)
        if gb is None:
            raise fail(f"gestures.{name}", f"{what} has no gesture {name!r}")
        for attr in ("code", "kind", "admissible", "posture", "motion", "still"):
            if getattr(gu, attr) != getattr(gb, attr):
                raise fail(
                    f"gestures.{name}.{attr}",
                    f"{_show(getattr(gu, attr))} differs from {what}: {_show(getattr(gb, attr))}",
                )
    if user.names != base.names:
        raise fail("gestures", f"gestures are in another order than in {what}")
    if user.output != base.output:  # built from the gestures' codes: checked after them
        raise fail("library.output", f"the output variable differs from {what}")


def _show(value: object) -> str:
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {'/'.join(v)}" for k, v in value.items()) + "}"
    if isinstance(value, tuple):
        return "[" + ", ".join(map(str, value)) + "]"
    return str(value)


def load_user_library(path: str | PathLike[str], base: GestureLibrary) -> GestureLibrary:
    """Load a user library and check it against ``base`` (:func:`check_user_library`).

    Raises:
        LibraryError: the file is not a valid library, or does not fit ``base``; the
            message names the file, the line and the field.
    """
    shown = fspath(path)
    text = LibraryError.read_text(shown)
    user = loads_library(text, source=shown)
    check_user_library(user, base, text=text)
    return user
