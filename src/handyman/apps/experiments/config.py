"""What ``handyman eval`` runs: the manipulation types, the subject sets, the speed sweep
presets, the targets' thresholds and :class:`EvalConfig`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ...core.master.guard import GuardConfig
from ...core.recognizers import ENGINES
from ...core.vocabulary import DOFS, MODE_DOFS, SIX_DOF, Dof, Mode

if TYPE_CHECKING:
    pass


MANIPULATIONS: tuple[str, ...] = DOFS
#: The pistol grip's mode name in results (the master's ``Mode.PISTOL``).
PISTOL = "pistol"
_PISTOL_SIM_MODE = 5  # the PG scenario has no formation step: any finger mode gives the same frames

#: ``progress(done, total, message)``: called after each unit of work.
Progress = Callable[[int, int, str], None]

#: The named subject sets of ``handyman eval --subjects``.
SUBJECT_SETS: tuple[str, ...] = ("held-out", "design", "all")
#: Recall a manipulation needs on its stroke frames, by mean stroke speed (issue 13):
#: (from, to, recall), counts/s, ``from <= v < to`` (the last band includes ``to``).
SPEED_TARGETS: tuple[tuple[float, float, float], ...] = ((20.0, 40.0, 0.75), (40.0, 300.0, 0.90))
#: Per band of :data:`SPEED_TARGETS`, the frames its recall is judged on: ``moving`` (every
#: stroke frame at the motion floor or faster) or ``visible`` (those on which the glove
#: already shows the stroke, :func:`handyman.apps.evaluation.visible_frames`). On moving frames
#: 0.90 is above what the glove can show at 40-150 counts/s (its ceiling, the share of
#: visible frames, is 0.77-0.89 there: ``docs/results.md``, "The glove's ceiling"), so the
#: faster band is judged on the frames a causal recogniser can see; the table also gives
#: recall on every moving frame.
SPEED_TARGET_FRAMES: tuple[str, ...] = ("moving", "visible")
#: A command that moved a DoF before the first stroke by more than this many link
#: quantizer steps entered with an offset.
ENTRY_TARGET_STEPS = 1.0
#: False manipulation onsets per minute of everyday movement a user tolerates.
ONSETS_TARGET_PER_MINUTE = 0.1
#: Longest state held with nothing recognised a user tolerates, s.
HOLD_TARGET_S = 10.0
#: Mixed sessions: recall pooled over static and moving frames needed.
SESSION_RECALL_TARGET = 0.95
#: Held frames after a stroke in which the command may still catch up, s.
SETTLE_S = 0.3
#: A claim resting on following (:func:`compare_with_thesis`) needs at least this share
#: of strokes followed; the target (:func:`check_targets`) is every stroke.
FOLLOW_SHARE_GATE = 0.8


@dataclass(frozen=True)
class Sweep:
    """One speed sweep preset: every type at each mean stroke speed and amplitude.

    Attributes:
        speeds: mean stroke speeds, counts/s.
        amplitudes: stroke amplitudes, counts.
        all_modes: run in every requested finger mode (else only the example mode, three
            fingers when requested).
        repetitions: out-and-back strokes per recording.
    """

    speeds: tuple[float, ...]
    amplitudes: tuple[float, ...]
    all_modes: bool
    repetitions: int = 3


#: ``handyman eval --sweep quick|full`` (``off`` runs none).
SWEEPS: dict[str, Sweep] = {
    "quick": Sweep((20.0, 30.0, 60.0, 150.0, 300.0), (30.0,), all_modes=False),
    "full": Sweep(
        (20.0, 25.0, 30.0, 40.0, 60.0, 100.0, 150.0, 200.0, 300.0),
        (15.0, 30.0, 60.0),
        all_modes=True,
    ),
}


def speed_target(speed: float) -> float | None:
    """The recall :data:`SPEED_TARGETS` asks for at mean stroke speed ``speed`` (counts/s),
    None outside the bands."""
    band = _speed_band(speed)
    return None if band is None else SPEED_TARGETS[band][2]


def speed_target_frames(speed: float) -> str | None:
    """The frames (:data:`SPEED_TARGET_FRAMES`) the target at ``speed`` is judged on."""
    band = _speed_band(speed)
    return None if band is None else SPEED_TARGET_FRAMES[band]


def _speed_band(speed: float) -> int | None:
    for i, (lo, hi, _) in enumerate(SPEED_TARGETS):
        if lo <= speed < hi or (speed == hi and hi == SPEED_TARGETS[-1][1]):
            return i
    return None


@dataclass(frozen=True)
class SubjectSet:
    """The simulated subjects a run scores.

    Attributes:
        subjects: built-in subject indices.
        name: ``held-out``, ``design``, ``all`` or ``list`` (given by number).
        note: why the set is not what was asked for (empty when it is).
    """

    subjects: tuple[int, ...]
    name: str
    note: str = ""


def select_subjects(spec: str) -> SubjectSet:
    """The subjects of ``--subjects SPEC``: ``held-out`` (the default: subjects nothing is
    tuned on), ``design``, ``all``, or a comma-separated list of indices.

    While :data:`~handyman.sim.operator.HELD_OUT_SUBJECTS` is empty, ``held-out`` falls
    back to the design subjects and says so in :attr:`SubjectSet.note`.

    Raises:
        ValueError: an unknown name, or an index outside the built-in subjects.
    """
    from ...sim.operator import DESIGN_SUBJECTS, HELD_OUT_SUBJECTS, N_SUBJECTS

    spec = spec.strip()
    if spec == "held-out":
        if HELD_OUT_SUBJECTS:
            return SubjectSet(tuple(HELD_OUT_SUBJECTS), "held-out")
        return SubjectSet(
            tuple(DESIGN_SUBJECTS),
            "design",
            "no held-out subjects are defined yet (HELD_OUT_SUBJECTS is empty): scored on "
            "the design subjects, which the recogniser may have been tuned on",
        )
    if spec == "design":
        return SubjectSet(tuple(DESIGN_SUBJECTS), "design")
    if spec == "all":
        return SubjectSet(tuple(range(N_SUBJECTS)), "all")
    try:
        subjects = tuple(dict.fromkeys(int(x) for x in spec.split(",")))
    except ValueError:
        raise ValueError(
            f"subjects must be {', '.join(SUBJECT_SETS)} or indices like 0,1,5; got {spec!r}"
        ) from None
    bad = [k for k in subjects if not 0 <= k < N_SUBJECTS]
    if bad:
        raise ValueError(f"subject {bad[0]} is not built in (0..{N_SUBJECTS - 1})")
    held = set(HELD_OUT_SUBJECTS)
    name = (
        "held-out"
        if held and set(subjects) <= held
        else "design"
        if not set(subjects) & held and set(subjects) <= set(DESIGN_SUBJECTS)
        else "list"
    )
    return SubjectSet(subjects, name)


# -- the grid ----------------------------------------------------------------------------


@dataclass(frozen=True)
class EvalConfig:
    """What ``handyman eval`` runs.

    Attributes:
        subjects: built-in subject indices; empty (the default) for
            :func:`select_subjects` of ``held-out``.
        trials: trials per subject and scenario.
        modes: finger modes for the six-DoF types (2, 3, 5).
        seed: base seed; trial k uses ``seed + k``.
        engines: recognisers compared.
        ninapro: NinaPro ``.mat`` files to replay.
        sessions: also run the mixed ``session`` scenario for the confusion matrix.
        fit: the simulated gloves' misfit factor (``sim://...&fit=``; 1 = as built in).
        library: where the recognisers' library came from (recorded; the library itself
            is :func:`run_experiments`'s ``library``), None for the shipped one.
        subject_set: which set ``subjects`` is (:attr:`SubjectSet.name`); empty (the
            default) to work it out from ``subjects``.
        subject_note: why the set is not the one asked for, or "".
        sweep: the speed sweep preset (:data:`SWEEPS`) or ``"off"``.
        everyday: the everyday-movement scenario (a built-in name or a ``.toml`` path),
            or None for none.
        everyday_minutes: how much everyday movement to run, minutes, over the subjects
            in turn.
        guard: the master's guard in every run.
    """

    subjects: tuple[int, ...] = ()
    trials: int = 2
    modes: tuple[int, ...] = (2, 3, 5)
    seed: int = 7
    engines: tuple[str, ...] = ENGINES
    ninapro: tuple[str, ...] = ()
    sessions: bool = True
    fit: float = 1.0
    library: str | None = None
    subject_set: str = ""
    subject_note: str = ""
    sweep: str = "quick"
    everyday: str | None = "everyday"
    everyday_minutes: float = 20.0
    guard: GuardConfig = field(default_factory=GuardConfig)

    def __post_init__(self) -> None:
        if not self.subjects:
            chosen = select_subjects("held-out")
            object.__setattr__(self, "subjects", chosen.subjects)
            object.__setattr__(self, "subject_set", self.subject_set or chosen.name)
            object.__setattr__(self, "subject_note", self.subject_note or chosen.note)
        elif not self.subject_set:
            spec = ",".join(map(str, self.subjects))
            object.__setattr__(self, "subject_set", select_subjects(spec).name)
        if self.sweep != "off" and self.sweep not in SWEEPS:
            raise ValueError(f"sweep must be off, {', '.join(SWEEPS)}; got {self.sweep!r}")
        if not self.everyday_minutes >= 0:
            raise ValueError(f"everyday_minutes must be >= 0, got {self.everyday_minutes}")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "subjects": list(self.subjects),
            "subject_set": self.subject_set,
            "subject_note": self.subject_note,
            "trials": self.trials,
            "modes": list(self.modes),
            "seed": self.seed,
            "engines": list(self.engines),
            "ninapro": list(self.ninapro),
            "sessions": self.sessions,
            "fit": self.fit,
            "library": self.library,
            "sweep": self.sweep,
            "everyday": self.everyday,
            "everyday_minutes": self.everyday_minutes,
            "guard": self.guard.as_dict(),
        }


def eval_cells(config: EvalConfig) -> list[tuple[str, str, int]]:
    """(manipulation, mode name, simulator mode) for every scenario ``handyman eval``
    runs: each six-DoF type in every finger mode that has it, and the pistol grip once."""
    cells = [
        (m, str(mode), mode)
        for mode in config.modes
        for m in SIX_DOF
        if Dof(m) in MODE_DOFS[Mode(str(mode))]
    ]
    cells.append(("PG", PISTOL, _PISTOL_SIM_MODE))
    return cells


class _Counter:
    """Counts finished units of work and reports each to a :data:`Progress` callback."""

    def __init__(self, progress: Progress | None, total: int) -> None:
        self.progress = progress
        self.total = total
        self.done = 0

    def step(self, what: str) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total, what)
