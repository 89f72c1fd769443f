"""Metrics of the thesis's experiments (chapter 4), as pure functions on per-frame arrays.

Each function takes what one run of the master produced, frame by frame, and returns a
small frozen result with :meth:`as_dict` for ``results.json``. Nothing here runs the
master, reads a file or plots: :mod:`handyman.apps.experiments` produces the arrays,
:mod:`handyman.apps.report` shows the numbers.

Definitions (units: task values in deg or mm, as on the link; time from the frame rate):

* **Drift** in an unintended DoF (thesis 4: "manipulation in one DoF had drifting of
  other DoF commands"): its *total* commanded travel ``Σ|v[k+1] − v[k]|``, its *peak*
  ``max|v|``, and the *fraction* of frames on which any unintended DoF is not zero.
* **Steady motion**: frames on which the operator's measuring joint moves at least at the
  recognisers' motion threshold in one direction, in runs of at least
  :data:`MIN_RUN_FRAMES` frames.
* **Jitter**: sign changes of the commanded displacement's frame-to-frame increments
  (zero increments skipped) within runs of steady motion, per second of steady motion.
  A command that follows the hand one way never changes sign; one that shakes does.
* **Flicker**: times per second of steady motion the recognised gesture leaves the
  intended one (thesis Fig. 4.3's "jitter while starting the manipulation").
* **Strokes**: an outward run of steady motion, up to the next outward run; the stroke's
  *peak* is the farthest the intended DoF's command got in the direction of motion.
  **Range of motion** is the largest and the mean stroke peak (and their share of the
  DoF's limit); **repeatability** the spread of stroke peaks (within a trial) and of trial
  means (across trials).
* **Recognition**: a confusion matrix of labelled gesture against recognised gesture (or
  none), with precision and recall per gesture.
* **Activations**: commands the master issued (entering a formation, a grasp, a
  manipulation, or changing the manipulation type), per minute.
* **Link**: payload and on-the-wire bit rates of one-byte datagrams; latency percentiles.

Against the operator's ground truth (``handyman.sim.operator.Truth``: phase and stroke
number per frame), not against the recognisers' own rate features:

* **Moving frames** (:func:`moving_frames`): the frames inside a stroke (phase out or
  back) on which every joint the manipulation's rules test for motion moves, by the
  operator's intent, at least at the motion floor (counts/s). A minimum-jerk stroke starts
  and ends at rest: with one-count glove resolution its first and last part move the joint
  by less than a count, and below the floor no estimator (and no rate set) can tell the
  joint from a held one, so those frames are not ones a recogniser can be asked to see.
* **Moving recall**: share of the moving frames of a stroke of the manipulation (labelled
  with it) that are recognised as it, in total and per direction, so a recogniser that
  sees one direction only shows as such.
* **Follow**: per stroke, the change of the command over the stroke (and the held frames
  after it, while the command settles) over the change a perfect follower would send:
  ``gain ×`` the measured joint's change in glove counts, clipped at the DoF's limits.
  A stroke whose perfect change is clipped to (almost) nothing is *saturated*.
* **Entry offset**: the intended DoF's command before the first stroke, in link
  quantizer steps.
* **False onsets**: a run of the master in one manipulation state that commands what the
  operator did not intend: entering it on a frame not labelled with its type, or any
  other DoF's command changing on frames not labelled with that DoF; per minute.
* **Longest unrecognised hold**: the longest time the master stayed in one state other
  than standby while no gesture was recognised.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import asdict, astuple, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ACTIVATION_KINDS",
    "DOF_NAMES",
    "FOLLOW_TARGET",
    "MIN_RUN_FRAMES",
    "NONE",
    "PHASE_BACK",
    "PHASE_OUT",
    "UDP_IPV4_OVERHEAD",
    "VISIBLE_COUNTS",
    "Activations",
    "Bandwidth",
    "Drift",
    "Flicker",
    "Follow",
    "Hold",
    "Jitter",
    "Latency",
    "MovingRecall",
    "Onsets",
    "Range",
    "Recognition",
    "Repeatability",
    "activations",
    "bandwidth",
    "confusion",
    "drift",
    "entry_offset",
    "false_onsets",
    "flicker",
    "follow",
    "jitter",
    "latency",
    "longest_unrecognised_hold",
    "moving_frames",
    "moving_recall",
    "range_of_motion",
    "repeatability",
    "runs",
    "state_kind",
    "steady_motion",
    "strokes",
    "visible_frames",
]

#: Task DoFs, the columns of every (n, 7) task array (``handyman.core.taskspace.Dof`` order).
DOF_NAMES: tuple[str, ...] = ("XR", "XT", "YR", "YT", "ZR", "ZT", "PG")
#: Shortest run of same-direction motion, in frames, that counts as the operator moving
#: (6 frames = 67 ms at 90 Hz: shorter runs are tremor crossing the threshold).
MIN_RUN_FRAMES = 6
#: Column of the confusion matrix for frames without a gesture.
NONE = "none"
#: Bytes of IPv4 (20) and UDP (8) header around every datagram.
UDP_IPV4_OVERHEAD = 28
#: Master state kinds whose entry counts as a command (standby is the safe return).
ACTIVATION_KINDS: tuple[str, ...] = ("formation", "grasp", "manipulation")
#: Ground-truth phases of a stroke (``handyman.sim.operator.Truth.phase``).
PHASE_OUT, PHASE_BACK = 2, 3
#: A stroke is followed when the command moved at least this share of what it should.
FOLLOW_TARGET = 0.8


def _rounded(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in d.items()}


def runs(mask: ArrayLike) -> list[tuple[int, int]]:
    """Half-open ``[start, stop)`` index ranges of the True runs of a (n,) bool array."""
    m = np.asarray(mask, dtype=bool)
    edges = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


# -- drift -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Drift:
    """Commanded displacement in the DoFs the operator did not intend to move.

    Attributes:
        intended: the DoF the operator moved.
        total: per unintended DoF, its commanded travel ``Σ|Δv|`` (deg or mm).
        peak: per unintended DoF, ``max|v|`` (deg or mm).
        fraction: fraction of the counted frames on which any unintended DoF is not 0.
        frames: frames counted for ``fraction``.
    """

    intended: str
    total: Mapping[str, float]
    peak: Mapping[str, float]
    fraction: float
    frames: int

    @property
    def any(self) -> bool:
        """True when any unintended DoF moved at all."""
        return any(v > 0 for v in self.peak.values())

    @property
    def total_sum(self) -> float:
        """Travel summed over the unintended DoFs."""
        return float(sum(self.total.values()))

    @property
    def peak_max(self) -> float:
        """The largest peak over the unintended DoFs."""
        return float(max(self.peak.values(), default=0.0))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "intended": self.intended,
            "total": dict(self.total),
            "peak": dict(self.peak),
            "fraction": self.fraction,
            "frames": self.frames,
        }


def drift(
    task: ArrayLike,
    intended: str,
    *,
    counted: ArrayLike | None = None,
    frames: ArrayLike | None = None,
    dofs: Sequence[str] = DOF_NAMES,
) -> Drift:
    """Drift in every DoF but ``intended``.

    Args:
        task: (n, len(dofs)) commanded task position per frame (deg, mm).
        intended: the DoF the operator moved (a name in ``dofs``).
        counted: (n,) bool, the frames whose change from the frame before counts in
            ``total`` (default: all). Leave out the frames where the task position is
            reset on purpose (a release returns it to zero).
        frames: (n,) bool, the frames over which ``fraction`` is taken (default: all).
            ``peak`` always covers every frame.
        dofs: column names of ``task``.

    Raises:
        ValueError: shapes disagree or ``intended`` is not a column.
    """
    v = np.asarray(task, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != len(dofs):
        raise ValueError(f"task must have shape (n, {len(dofs)}), got {v.shape}")
    if intended not in dofs:
        raise ValueError(f"intended DoF {intended!r} is not one of {', '.join(dofs)}")
    n = len(v)
    masks = []
    for name, m in (("counted", counted), ("frames", frames)):
        sel = np.ones(n, dtype=bool) if m is None else np.asarray(m, dtype=bool)
        if sel.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {sel.shape}")
        masks.append(sel)
    counted_m, frames_m = masks
    other = [i for i, d in enumerate(dofs) if d != intended]
    u = v[:, other]  # (n, 6)
    step = np.abs(np.diff(u, axis=0, prepend=u[:1]))  # (n, 6); row k: |v[k] - v[k-1]|
    travel = step[counted_m].sum(axis=0)
    peak = np.abs(u).max(axis=0) if n else np.zeros(len(other))
    moved = np.any(u[frames_m] != 0.0, axis=1)
    names = [dofs[i] for i in other]
    return Drift(
        intended=intended,
        total={k: float(x) for k, x in zip(names, travel, strict=True)},
        peak={k: float(x) for k, x in zip(names, peak, strict=True)},
        fraction=float(moved.mean()) if moved.size else 0.0,
        frames=int(frames_m.sum()),
    )


# -- motion, jitter, flicker -------------------------------------------------------------


def steady_motion(
    rate: ArrayLike,
    *,
    threshold: float,
    active: ArrayLike | None = None,
    min_frames: int = MIN_RUN_FRAMES,
) -> NDArray[np.int8]:
    """Direction of steady motion per frame: +1, -1, or 0 (not moving steadily).

    Args:
        rate: (n,) the measuring joint's rate (counts/s).
        threshold: smallest ``|rate|`` that counts as moving (counts/s).
        active: (n,) bool, frames on which the operator performs the manipulation
            (default: all).
        min_frames: shortest run of one direction that counts.
    """
    r = np.asarray(rate, dtype=np.float64)
    direction = (np.sign(r) * (np.abs(r) >= threshold)).astype(np.int8)  # (n,)
    if active is not None:
        direction[~np.asarray(active, dtype=bool)] = 0
    out = np.zeros_like(direction)
    for sign in (1, -1):
        for a, b in runs(direction == sign):
            if b - a >= min_frames:
                out[a:b] = sign
    return out


@dataclass(frozen=True)
class Jitter:
    """Sign changes of the commanded displacement during steady motion.

    Attributes:
        sign_changes: reversals of the increment's sign within runs of steady motion.
        seconds: duration of steady motion.
        per_second: ``sign_changes / seconds`` (0 when there was no steady motion).
    """

    sign_changes: int
    seconds: float
    per_second: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def jitter(values: ArrayLike, steady: ArrayLike, rate_hz: float) -> Jitter:
    """Jitter of one DoF's commanded values.

    Args:
        values: (n,) commanded displacement of the intended DoF.
        steady: (n,) nonzero on frames of steady motion (:func:`steady_motion`); each run
            of one nonzero value is a run of its own.
        rate_hz: frame rate.
    """
    v = np.asarray(values, dtype=np.float64)
    s = np.asarray(steady)
    if v.shape != s.shape or v.ndim != 1:
        raise ValueError(f"values and steady must both be (n,), got {v.shape} and {s.shape}")
    changes = 0
    frames = 0
    for sign in (1, -1):
        for a, b in runs(s == sign):
            frames += b - a
            d = np.sign(np.diff(v[a:b]))
            d = d[d != 0]
            changes += int(np.count_nonzero(d[1:] != d[:-1]))
    seconds = frames / rate_hz
    return Jitter(changes, seconds, changes / seconds if seconds > 0 else 0.0)


@dataclass(frozen=True)
class Flicker:
    """Dropouts of the intended gesture during steady motion.

    Attributes:
        dropouts: times the recognised gesture went from the intended one to anything
            else within a run of steady motion.
        seconds: duration of steady motion.
        per_second: ``dropouts / seconds``.
        recognised: fraction of steady frames recognised as the intended gesture.
    """

    dropouts: int
    seconds: float
    per_second: float
    recognised: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def flicker(
    gestures: Sequence[str | None], intended: str, steady: ArrayLike, rate_hz: float
) -> Flicker:
    """Flicker of the recognised gesture against ``intended`` on steady frames."""
    s = np.asarray(steady)
    hit = np.array([g == intended for g in gestures], dtype=bool)
    if hit.shape != s.shape:
        raise ValueError(f"gestures and steady disagree: {hit.shape} vs {s.shape}")
    drops = 0
    frames = 0
    good = 0
    for sign in (1, -1):
        for a, b in runs(s == sign):
            h = hit[a:b]
            frames += b - a
            good += int(h.sum())
            drops += int(np.count_nonzero(h[:-1] & ~h[1:]))
    seconds = frames / rate_hz
    return Flicker(
        drops,
        seconds,
        drops / seconds if seconds > 0 else 0.0,
        good / frames if frames else 0.0,
    )


# -- strokes, range of motion, repeatability ---------------------------------------------


def strokes(steady: ArrayLike, direction: int, end: int | None = None) -> list[tuple[int, int]]:
    """``[start, stop)`` of each stroke: an outward run up to the next outward run.

    Args:
        steady: (n,) steady-motion direction per frame (:func:`steady_motion`).
        direction: +1 or -1, the outward direction of the measuring joint.
        end: where the last stroke stops (default: after the last return run, or the
            outward run itself when none follows).
    """
    s = np.asarray(steady)
    out_runs = runs(s == direction)
    back_runs = runs(s == -direction)
    result = []
    for i, (a, b) in enumerate(out_runs):
        if i + 1 < len(out_runs):
            stop = out_runs[i + 1][0]
        elif end is not None:
            stop = end
        else:
            later = [d for c, d in back_runs if c >= b]
            stop = later[0] if later else b
        result.append((a, stop))
    return result


@dataclass(frozen=True)
class Range:
    """Range of motion reached in the intended DoF, stroke by stroke.

    A stroke's *peak* is the farthest the command got in the direction of motion
    (``max(direction · v)`` over the stroke, at least 0): the pose the robot was actually
    sent to. Its *excursion* is ``max − min`` over the stroke: how far the command
    followed the hand out and back, whatever offset it started from.

    Attributes:
        peak: the largest stroke peak (deg or mm).
        mean: the mean stroke peak.
        limit: the DoF's saturation in the direction of motion (deg or mm).
        reach: ``mean / limit`` (at most 1: the command saturates at the limit).
        strokes: strokes counted.
        peaks: each stroke's peak.
        excursions: each stroke's excursion.
    """

    peak: float
    mean: float
    limit: float
    reach: float
    strokes: int
    peaks: tuple[float, ...]
    excursions: tuple[float, ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        d = _rounded(asdict(self))
        d["peaks"] = list(self.peaks)
        d["excursions"] = list(self.excursions)
        return d


def range_of_motion(
    values: ArrayLike,
    stroke_spans: Sequence[tuple[int, int]],
    limit: float,
    direction: int = 1,
) -> Range:
    """Stroke peaks and excursions of the intended DoF's commanded values.

    Args:
        values: (n,) the intended DoF's command.
        stroke_spans: from :func:`strokes`.
        limit: the DoF's saturation in the direction of motion (> 0).
        direction: +1 when the command grows as the operator moves out, -1 when it falls.
    """
    v = np.asarray(values, dtype=np.float64)
    spans = [(a, b) for a, b in stroke_spans if b > a]
    peaks = tuple(max(0.0, float((direction * v[a:b]).max())) for a, b in spans)
    exc = tuple(float(v[a:b].max() - v[a:b].min()) for a, b in spans)
    mean = float(np.mean(peaks)) if peaks else 0.0
    return Range(
        peak=max(peaks, default=0.0),
        mean=mean,
        limit=float(limit),
        reach=mean / limit if limit > 0 else 0.0,
        strokes=len(peaks),
        peaks=peaks,
        excursions=exc,
    )


@dataclass(frozen=True)
class Repeatability:
    """How alike repeated strokes are.

    Attributes:
        stroke_sd: standard deviation of stroke peaks within a trial, averaged over the
            trials with at least two strokes (deg or mm); None when there are none.
        trial_sd: standard deviation of the trials' mean stroke peaks; None with fewer
            than two trials that have strokes.
        mean: mean of all stroke peaks.
        cv: ``stroke_sd / mean`` (None when undefined).
        trials: trials with at least one stroke.
    """

    stroke_sd: float | None
    trial_sd: float | None
    mean: float
    cv: float | None
    trials: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def repeatability(peaks_per_trial: Sequence[Sequence[float]]) -> Repeatability:
    """Spread of stroke peaks (sample standard deviations, ``ddof=1``)."""
    trials = [np.asarray(p, dtype=np.float64) for p in peaks_per_trial if len(p)]
    within = [float(np.std(p, ddof=1)) for p in trials if len(p) >= 2]
    stroke_sd = float(np.mean(within)) if within else None
    means = [float(p.mean()) for p in trials]
    trial_sd = float(np.std(means, ddof=1)) if len(means) >= 2 else None
    allp = np.concatenate(trials) if trials else np.zeros(0)
    mean = float(allp.mean()) if len(allp) else 0.0
    cv = stroke_sd / mean if stroke_sd is not None and mean > 0 else None
    return Repeatability(stroke_sd, trial_sd, mean, cv, len(trials))


# -- recognition -------------------------------------------------------------------------


@dataclass(frozen=True)
class Recognition:
    """Confusion of labelled against recognised gestures.

    Attributes:
        classes: labelled gestures, the rows.
        predicted: recognised gestures and :data:`NONE`, the columns.
        matrix: (len(classes), len(predicted)) frame counts.
        precision: per class, frames correctly recognised / frames recognised as it
            (None when never recognised).
        recall: per class, frames correctly recognised / frames labelled with it (None
            when never labelled).
        frames: frames counted.
    """

    classes: tuple[str, ...]
    predicted: tuple[str, ...]
    matrix: NDArray[np.int64]
    precision: Mapping[str, float | None]
    recall: Mapping[str, float | None]
    frames: int

    @property
    def accuracy(self) -> float:
        """Fraction of counted frames recognised as their label."""
        hits = sum(int(self.matrix[i, self.predicted.index(c)]) for i, c in enumerate(self.classes))
        return hits / self.frames if self.frames else 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "classes": list(self.classes),
            "predicted": list(self.predicted),
            "matrix": self.matrix.tolist(),
            "precision": dict(self.precision),
            "recall": dict(self.recall),
            "frames": self.frames,
            "accuracy": self.accuracy,
        }


def confusion(
    labels: Sequence[str],
    gestures: Sequence[str | None],
    classes: Sequence[str],
    *,
    counted: ArrayLike | None = None,
) -> Recognition:
    """Confusion matrix and per-gesture precision/recall.

    Args:
        labels: (n,) ground truth per frame; frames whose label is not in ``classes`` are
            not counted (transitions, for example).
        gestures: (n,) recognised gesture per frame, None for none.
        classes: the gesture names (rows; the columns add :data:`NONE`).
        counted: (n,) bool, further restricts the frames counted.
    """
    if len(labels) != len(gestures):
        raise ValueError(f"{len(labels)} labels for {len(gestures)} gestures")
    cls = tuple(classes)
    pred = (*cls, NONE)
    row = {c: i for i, c in enumerate(cls)}
    col = {c: i for i, c in enumerate(pred)}
    keep = np.ones(len(labels), dtype=bool) if counted is None else np.asarray(counted, bool)
    m = np.zeros((len(cls), len(pred)), dtype=np.int64)
    for lab, g, k in zip(labels, gestures, keep, strict=True):
        if k and lab in row:
            m[row[lab], col.get(g or NONE, col[NONE])] += 1
    precision: dict[str, float | None] = {}
    recall: dict[str, float | None] = {}
    for c, i in row.items():
        got, labelled = int(m[:, col[c]].sum()), int(m[i].sum())
        precision[c] = m[i, col[c]] / got if got else None
        recall[c] = m[i, col[c]] / labelled if labelled else None
    return Recognition(cls, pred, m, precision, recall, int(m.sum()))


# -- activations -------------------------------------------------------------------------


@dataclass(frozen=True)
class Activations:
    """Commands the master issued.

    Attributes:
        counts: per kind in :data:`ACTIVATION_KINDS`, status changes into that kind (for
            manipulation: entering it or changing the manipulation type).
        minutes: duration.
        per_minute: per kind, ``counts / minutes``; ``"total"`` sums the kinds.
    """

    counts: Mapping[str, int]
    minutes: float
    per_minute: Mapping[str, float]

    @property
    def total(self) -> int:
        """All commands issued."""
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "counts": dict(self.counts),
            "total": self.total,
            "minutes": self.minutes,
            "per_minute": dict(self.per_minute),
        }


def state_kind(state: str) -> str:
    """The kind of a master state name: ``manipulation3`` → ``manipulation``."""
    for kind in ("standby", "formation", "grasp", "manipulation"):
        if state.startswith(kind):
            return kind
    raise ValueError(f"not a master state: {state!r}")


def activations(
    states: Sequence[str], manipulation: Sequence[str | None], rate_hz: float
) -> Activations:
    """Count commands from the master's per-frame status.

    Every change of (state, manipulation type) into a formation, grasp or manipulation
    state is one command of that kind; the run starts in standby.

    Args:
        states: (n,) the master state's name per frame.
        manipulation: (n,) the manipulation type per frame, None outside manipulation.
        rate_hz: frame rate.
    """
    if len(states) != len(manipulation):
        raise ValueError(f"{len(states)} states for {len(manipulation)} types")
    counts = dict.fromkeys(ACTIVATION_KINDS, 0)
    prev: tuple[str, str | None] = ("standby", None)
    for s, m in zip(states, manipulation, strict=True):
        cur = (s, m)
        if cur != prev:
            kind = state_kind(s)
            if kind in counts:
                counts[kind] += 1
        prev = cur
    minutes = len(states) / rate_hz / 60.0
    per = {k: (v / minutes if minutes > 0 else 0.0) for k, v in counts.items()}
    per["total"] = sum(counts.values()) / minutes if minutes > 0 else 0.0
    return Activations(counts, minutes, per)


# -- link --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bandwidth:
    """Bit rates of a stream of equal-sized datagrams.

    Attributes:
        datagrams: datagrams sent.
        seconds: over this duration.
        payload_bytes: payload bytes per datagram.
        payload_bps: payload bits per second.
        wire_bps: bits per second including IPv4 and UDP headers.
    """

    datagrams: int
    seconds: float
    payload_bytes: int
    payload_bps: float
    wire_bps: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def bandwidth(
    datagrams: int, seconds: float, *, payload_bytes: int = 1, overhead: int = UDP_IPV4_OVERHEAD
) -> Bandwidth:
    """Bit rates of ``datagrams`` datagrams of ``payload_bytes`` over ``seconds``."""
    if seconds <= 0:
        raise ValueError(f"seconds must be positive, got {seconds}")
    per_s = datagrams / seconds
    return Bandwidth(
        datagrams,
        float(seconds),
        payload_bytes,
        8.0 * payload_bytes * per_s,
        8.0 * (payload_bytes + overhead) * per_s,
    )


@dataclass(frozen=True)
class Latency:
    """Latency percentiles in microseconds.

    Attributes:
        samples: how many latencies.
        p50_us, p99_us, max_us: median, 99th percentile and maximum.
    """

    samples: int
    p50_us: float
    p99_us: float
    max_us: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def latency(seconds: ArrayLike) -> Latency:
    """Percentiles (linear interpolation, numpy's default) of latencies in seconds."""
    x = np.asarray(seconds, dtype=np.float64) * 1e6
    if x.size == 0:
        raise ValueError("no latency samples")
    p50, p99 = np.percentile(x, [50, 99])
    return Latency(int(x.size), float(p50), float(p99), float(x.max()))


# -- against the operator's ground truth -------------------------------------------------


def _ratio(hits: int, frames: int) -> float | None:
    return hits / frames if frames else None


@dataclass(frozen=True)
class MovingRecall:
    """Recognition on the frames where the operator performs strokes of a manipulation.

    Attributes:
        frames, hits: stroke frames labelled with the manipulation, and those of them
            recognised as it; ``*_out`` / ``*_back`` the same per direction.
        recall, recall_out, recall_back: ``hits / frames`` (None without frames).
    """

    frames: int
    hits: int
    frames_out: int
    hits_out: int
    frames_back: int
    hits_back: int

    @property
    def recall(self) -> float | None:
        """Share of all stroke frames recognised."""
        return _ratio(self.hits, self.frames)

    @property
    def recall_out(self) -> float | None:
        """Share of the outward strokes' frames recognised."""
        return _ratio(self.hits_out, self.frames_out)

    @property
    def recall_back(self) -> float | None:
        """Share of the return strokes' frames recognised."""
        return _ratio(self.hits_back, self.frames_back)

    def __add__(self, other: MovingRecall) -> MovingRecall:
        return MovingRecall(*(a + b for a, b in zip(astuple(self), astuple(other), strict=True)))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            **asdict(self),
            "recall": self.recall,
            "recall_out": self.recall_out,
            "recall_back": self.recall_back,
        }


def moving_frames(
    phase: ArrayLike, positions: ArrayLike, rate_hz: float, floor: float
) -> NDArray[np.bool_]:
    """(n,) stroke frames (phase out or back) on which every joint of ``positions`` moves
    at ``floor`` counts/s or faster.

    Args:
        phase: (n,) ground-truth phase.
        positions: (n, j) intended positions of the joints that must move, counts.
        rate_hz: frame rate, Hz.
        floor: the slowest speed that counts as motion, counts/s.
    """
    ph = np.asarray(phase)
    x = np.asarray(positions, dtype=np.float64)
    if ph.ndim != 1 or x.ndim != 2 or len(x) != len(ph):
        raise ValueError(f"phase must be (n,) and positions (n, j), got {ph.shape}, {x.shape}")
    stroke = (ph == PHASE_OUT) | (ph == PHASE_BACK)
    if len(x) < 2 or x.shape[1] == 0:
        return stroke
    speed = np.abs(np.gradient(x, axis=0)) * rate_hz  # (n, j) central differences
    return stroke & np.all(speed >= floor, axis=1)


#: Counts: a stroke frame is *visible* once the measured joint's reading has left the
#: stroke's first reading by this much (a held joint's read-out toggles between two
#: adjacent counts, so a 1-count change is not yet motion the glove shows).
VISIBLE_COUNTS = 2


def visible_frames(
    moving: ArrayLike, stroke: ArrayLike, counts: ArrayLike, threshold: int = VISIBLE_COUNTS
) -> NDArray[np.bool_]:
    """(n,) the ``moving`` frames on which the glove already shows the stroke: from the
    first frame whose reading differs from the stroke's first reading by ``threshold``
    counts or more, to the stroke's end.

    No causal recogniser can report a stroke before its reading moves: the frames before
    that are the limit of the sensor (8-bit read-out with hysteresis), not of recognition.

    Args:
        moving: (n,) the frames that count (:func:`moving_frames`).
        stroke: (n,) ground-truth stroke number, -1 outside strokes.
        counts: (n,) raw count of the joint the stroke is measured on.
        threshold: counts.
    """
    mv = np.asarray(moving, dtype=bool)
    st = np.asarray(stroke)
    c = np.asarray(counts, dtype=np.float64)
    if not (mv.shape == st.shape == c.shape) or mv.ndim != 1:
        raise ValueError(
            f"moving, stroke and counts must all be (n,), got {mv.shape}, {st.shape}, {c.shape}"
        )
    seen = np.zeros(mv.shape, dtype=bool)
    for k in np.unique(st[st >= 0]):
        idx = np.flatnonzero(st == k)
        seen[idx] = np.maximum.accumulate(np.abs(c[idx] - c[idx[0]]) >= threshold)
    return mv & seen


def moving_recall(
    gestures: Sequence[str | None],
    labels: Sequence[str] | NDArray[np.str_],
    phase: ArrayLike,
    intended: str,
    moving: ArrayLike | None = None,
) -> MovingRecall:
    """Recall of ``intended`` on its stroke frames.

    Args:
        gestures: (n,) recognised gesture per frame, None for none.
        labels: (n,) ground-truth label per frame.
        phase: (n,) ground-truth phase (:data:`PHASE_OUT`, :data:`PHASE_BACK`, else not a
            stroke).
        intended: the manipulation performed.
        moving: (n,) the stroke frames that count (:func:`moving_frames`); None for all.
    """
    ph = np.asarray(phase)
    lab = np.asarray(labels)
    hit = np.fromiter((g == intended for g in gestures), dtype=bool, count=len(gestures))
    mv = np.ones(ph.shape, dtype=bool) if moving is None else np.asarray(moving, dtype=bool)
    if not (ph.shape == lab.shape == hit.shape == mv.shape) or ph.ndim != 1:
        raise ValueError(
            "gestures, labels, phase and moving must all be (n,), got "
            f"{hit.shape}, {lab.shape}, {ph.shape}, {mv.shape}"
        )
    mine = (lab == intended) & mv
    out, back = mine & (ph == PHASE_OUT), mine & (ph == PHASE_BACK)
    no, nb = int(out.sum()), int(back.sum())
    ho, hb = int((hit & out).sum()), int((hit & back).sum())
    return MovingRecall(no + nb, ho + hb, no, ho, nb, hb)


@dataclass(frozen=True)
class Follow:
    """How the command followed each stroke (see the module docstring).

    Attributes:
        follow: per stroke, commanded change / perfect change; None when the perfect
            change is below the smallest measurable change (a saturated or tiny stroke).
        direction: per stroke, +1 outward, -1 back.
        commanded: per stroke, the command's change (task units).
        ideal: per stroke, the perfect follower's change (task units).
        saturated: strokes whose perfect change the DoF's limit clipped to almost nothing.
        saturated_first: the command sat at the limit the first stroke moves towards
            before that stroke began (a trigger already fully pulled before the first
            pull).
        target: the follow a stroke needs to count as followed.
    """

    follow: tuple[float | None, ...]
    direction: tuple[int, ...]
    commanded: tuple[float, ...]
    ideal: tuple[float, ...]
    saturated: int
    saturated_first: bool
    target: float = FOLLOW_TARGET

    def _share(self, direction: int | None) -> tuple[int, int]:
        vals = [
            f
            for f, d in zip(self.follow, self.direction, strict=True)
            if f is not None and (direction is None or d == direction)
        ]
        return sum(f >= self.target for f in vals), len(vals)

    @property
    def measured(self) -> int:
        """Strokes with a follow value."""
        return self._share(None)[1]

    @property
    def followed(self) -> int:
        """Strokes followed at least :attr:`target`."""
        return self._share(None)[0]

    @property
    def fraction(self) -> float | None:
        """Share of the measured strokes followed (None without any)."""
        return _ratio(*self._share(None))

    @property
    def fraction_out(self) -> float | None:
        """Share of the measured outward strokes followed."""
        return _ratio(*self._share(1))

    @property
    def fraction_back(self) -> float | None:
        """Share of the measured return strokes followed."""
        return _ratio(*self._share(-1))

    @property
    def median(self) -> float | None:
        """Median follow over the measured strokes."""
        vals = [f for f in self.follow if f is not None]
        return float(np.median(vals)) if vals else None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "follow": list(self.follow),
            "direction": list(self.direction),
            "commanded": list(self.commanded),
            "ideal": list(self.ideal),
            "strokes": len(self.follow),
            "measured": self.measured,
            "followed": self.followed,
            "fraction": self.fraction,
            "fraction_out": self.fraction_out,
            "fraction_back": self.fraction_back,
            "median": self.median,
            "saturated": self.saturated,
            "saturated_first": self.saturated_first,
            "target": self.target,
        }


def follow(
    values: ArrayLike,
    counts: ArrayLike,
    stroke: ArrayLike,
    phase: ArrayLike,
    *,
    gain: float,
    lower: float,
    upper: float,
    settle: int,
    min_change: float,
    edge: int = 3,
    target: float = FOLLOW_TARGET,
) -> Follow:
    """Follow of every stroke of one DoF.

    A stroke is the run of frames with one ``stroke`` number (>= 0). The command's change
    runs from the frame before the stroke to the last frame of the stroke's *settling
    window*: the stroke and up to ``settle`` held frames after it (phase 0, before any
    transition or next stroke), because the command lags the hand by the rate
    estimator's window. The measured joint's change is the mean of up to ``edge`` held
    frames after the stroke minus the mean of up to ``edge`` held frames before it (the
    stroke's own end frames when none are held), which keeps one frame of glove noise out
    of the reference.

    Args:
        values: (n,) the DoF's command (task units), as sent.
        counts: (n,) the measured joint's raw glove count.
        stroke: (n,) ground-truth stroke number per frame, -1 outside strokes.
        phase: (n,) ground-truth phase (0 held, 1 transition, :data:`PHASE_OUT`,
            :data:`PHASE_BACK`).
        gain: the DoF's task units per count (signed).
        lower, upper: the DoF's saturation (task units).
        settle: held frames after a stroke in which the command may still catch up.
        min_change: the smallest perfect change that is scored (task units, e.g. one
            link quantizer step); smaller ones are not scored.
        edge: frames averaged at each end for the joint's change.
        target: the follow that counts as followed.
    """
    v = np.asarray(values, dtype=np.float64)
    c = np.asarray(counts, dtype=np.float64)
    s = np.asarray(stroke)
    ph = np.asarray(phase)
    n = len(v)
    if not (v.shape == c.shape == s.shape == ph.shape == (n,)):
        raise ValueError(
            f"values, counts, stroke and phase must all be (n,), got {v.shape}, {c.shape}, "
            f"{s.shape}, {ph.shape}"
        )
    held = (s < 0) & (ph == 0)  # (n,)
    spans = [(a, b) for a, b in runs(s >= 0)]
    # one run may hold two strokes back to back (no pause): split where the number changes
    split: list[tuple[int, int]] = []
    for a, b in spans:
        cuts = [a, *(a + 1 + np.flatnonzero(np.diff(s[a:b]) != 0)).tolist(), b]
        split += [(int(x), int(y)) for x, y in itertools.pairwise(cuts)]
    fol: list[float | None] = []
    dirs: list[int] = []
    cmd: list[float] = []
    ideal: list[float] = []
    saturated = 0
    saturated_first = False
    for i, (a, b) in enumerate(split):
        nxt = split[i + 1][0] if i + 1 < len(split) else n
        before = [k for k in range(max(a - edge, 0), a) if held[k]]
        e = b
        while e < min(nxt, b + settle) and held[e]:
            e += 1
        after = list(range(b, min(e, b + edge)))
        c0 = float(c[before].mean()) if before else float(c[a])
        c1 = float(c[after].mean()) if after else float(c[b - 1])
        v0 = float(v[a - 1]) if a > 0 else float(v[a])
        want = gain * (c1 - c0)
        best = float(np.clip(v0 + want, lower, upper)) - v0
        got = float(v[e - 1]) - v0
        dirs.append(1 if int(ph[a]) == PHASE_OUT else -1)
        cmd.append(got)
        ideal.append(best)
        if abs(best) < min_change:
            fol.append(None)
            if abs(want) >= min_change:
                saturated += 1
                saturated_first = saturated_first or i == 0
        else:
            fol.append(got / best)
    return Follow(
        tuple(fol), tuple(dirs), tuple(cmd), tuple(ideal), saturated, saturated_first, target
    )


def entry_offset(values: ArrayLike, first_stroke: int, step: float) -> float:
    """The largest ``|command|`` before frame ``first_stroke``, in link quantizer steps.

    Args:
        values: (n,) the intended DoF's command (task units).
        first_stroke: the frame the operator's first stroke starts on.
        step: the link's quantizer step for the DoF (task units, > 0).
    """
    if not step > 0:
        raise ValueError(f"step must be positive, got {step}")
    v = np.asarray(values, dtype=np.float64)[: max(first_stroke, 0)]
    return float(np.abs(v).max() / step) if v.size else 0.0


@dataclass(frozen=True)
class Onsets:
    """Manipulation commands nobody intended.

    Attributes:
        entries: entries into a manipulation state on a frame not labelled with its type.
        changes: (run, DoF) pairs in which a DoF's command changed on frames not labelled
            with it, other than a counted entry's own DoF.
        frames: per onset, the frame it happened on.
        minutes: duration.
    """

    entries: int
    changes: int
    frames: tuple[int, ...]
    minutes: float

    @property
    def onsets(self) -> int:
        """All false onsets."""
        return self.entries + self.changes

    @property
    def per_minute(self) -> float:
        """Onsets per minute (0 over no time)."""
        return self.onsets / self.minutes if self.minutes > 0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "onsets": self.onsets,
            "entries": self.entries,
            "changes": self.changes,
            "frames": list(self.frames),
            "minutes": self.minutes,
            "per_minute": self.per_minute,
        }


def false_onsets(
    states: Sequence[str],
    manipulation: Sequence[str | None],
    task: ArrayLike,
    labels: Sequence[str] | NDArray[np.str_],
    rate_hz: float,
    *,
    dofs: Sequence[str] = DOF_NAMES,
) -> Onsets:
    """Count false manipulation onsets (see :class:`Onsets`).

    Every run of frames with one manipulation state and type is looked at once: entering
    it on a frame not labelled with its type is one onset; a DoF whose command changes
    inside the run on a frame not labelled with that DoF is one more (per DoF, and not
    again for the entry's own DoF). Changes outside manipulation states (the return to
    zero on a release) are not commands to move.

    Args:
        states: (n,) master state name per frame.
        manipulation: (n,) manipulation type per frame, None outside manipulation.
        task: (n, len(dofs)) the command as sent.
        labels: (n,) ground-truth label per frame.
        rate_hz: frame rate.
        dofs: column names of ``task`` (manipulation types are DoF names).
    """
    v = np.asarray(task, dtype=np.float64)
    lab = np.asarray(labels)
    n = len(states)
    if len(manipulation) != n or v.shape != (n, len(dofs)) or lab.shape != (n,):
        raise ValueError(
            f"states ({n}), manipulation ({len(manipulation)}), task {v.shape} and labels "
            f"{lab.shape} disagree"
        )
    moved = np.vstack([np.zeros((min(n, 1), len(dofs)), bool), v[1:] != v[:-1]])  # (n, 7)
    in_manip = np.array([state_kind(x) == "manipulation" for x in states], dtype=bool)
    key = [(s, m) if k else None for s, m, k in zip(states, manipulation, in_manip, strict=True)]
    entries = changes = 0
    frames: list[int] = []
    a = 0
    while a < n:
        b = a + 1
        while b < n and key[b] == key[a]:
            b += 1
        run = key[a]
        if run is not None:
            m = run[1]
            counted: set[str] = set()
            if lab[a] != m:
                entries += 1
                frames.append(a)
                if m is not None:
                    counted.add(m)
            for j, d in enumerate(dofs):
                if d in counted:
                    continue
                bad = np.flatnonzero(moved[a:b, j] & (lab[a:b] != d))
                if bad.size:
                    changes += 1
                    frames.append(a + int(bad[0]))
        a = b
    return Onsets(entries, changes, tuple(sorted(frames)), n / rate_hz / 60.0)


@dataclass(frozen=True)
class Hold:
    """The longest time one state other than standby was held with nothing recognised.

    Attributes:
        seconds: its duration (0 when there was none).
        state: the state, or None.
        start: its first frame, or None.
    """

    seconds: float
    state: str | None
    start: int | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def longest_unrecognised_hold(
    states: Sequence[str], gestures: Sequence[str | None], rate_hz: float, *, rest: str = "standby"
) -> Hold:
    """The longest run of frames in one state other than ``rest`` with no gesture
    recognised (a run ends when a gesture is recognised or the state changes)."""
    if len(states) != len(gestures):
        raise ValueError(f"{len(states)} states for {len(gestures)} gestures")
    best: tuple[int, str | None, int | None] = (0, None, None)
    start: int | None = None
    for i, (s, g) in enumerate(zip(states, gestures, strict=True)):
        idle = s != rest and g is None
        if start is not None and (not idle or states[start] != s):
            if i - start > best[0]:
                best = (i - start, states[start], start)
            start = None
        if idle and start is None:
            start = i
    if start is not None and len(states) - start > best[0]:
        best = (len(states) - start, states[start], start)
    return Hold(best[0] / rate_hz, best[1], best[2])
