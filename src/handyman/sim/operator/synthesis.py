"""The virtual operator end to end: a scenario performed by a subject, through the glove."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.sensors import SENSORS_22
from ...edges.glove.recording import Recording
from ...errors import ScenarioError
from ..scenarios import MODES, Scenario
from .body import enslaving_matrix, minimum_jerk
from .glove import _band_noise, _sensor_map, _tugs, crosstalk, glove_slip, readout, spikes, tremor
from .performer import _timeline
from .subjects import JOINTS, _prototype, get_subject
from .timeline import _MOVE, _OUT
from .truth import Truth

if TYPE_CHECKING:
    from numpy.typing import NDArray


def simulate(scenario: Scenario, **kwargs: Any) -> Recording:
    """Generate the glove frames of a subject performing ``scenario``.

    Keyword arguments as :func:`simulate_with_truth`; returns only the recording.
    """
    return simulate_with_truth(scenario, **kwargs)[0]


def simulate_with_truth(
    scenario: Scenario,
    *,
    subject: int = 0,
    seed: int = 0,
    mode: int = 3,
    rate: float = 90.0,
    library: Any = None,
    url: str | None = None,
    fit: float = 1.0,
    stroke_speed: float | None = None,
    amplitude: float | None = None,
    button: bool = False,
    minutes: float | None = None,
) -> tuple[Recording, Truth]:
    """Generate the glove frames of ``subject`` performing ``scenario``, with the truth.

    Args:
        scenario: what to perform (:func:`~handyman.sim.scenarios.resolve_scenario`).
        subject: built-in subject 0..N_SUBJECTS-1.
        seed: session seed (timing jitter, noise); the subject stays the same person.
        mode: finger mode 2, 3 or 5 (picks the formation and grasp gestures).
        rate: frame rate, Hz.
        library: a gesture library; default :func:`handyman.edges.library.load_library`'s.
        url: recorded in the result's metadata.
        fit: glove misfit factor (:mod:`handyman.sim.operator`, "Glove fit"); 1 is the
            subject as built in.
        stroke_speed: mean stroke speed, counts/s, for every stroke (overrides the
            scenario's and the subject's speed; each stroke still varies by ±10 %).
        amplitude: stroke amplitude, counts, for every manipulation step (overrides the
            scenario's and the subject's; each stroke still varies by ±15 %).
        button: also give the wrist button (:mod:`handyman.sim.operator`, "Wrist
            button"); without it ``Recording.button`` is None.
        minutes: length of every activity step (everyday movement), minutes; default
            the scenario's ``duration``.

    Returns:
        A labelled 22-sensor :class:`~handyman.edges.glove.recording.Recording` and the
        operator's :class:`Truth`.

    Raises:
        ScenarioError: the scenario names an unknown gesture, gives a static gesture a
            motion, or does not support ``mode``.
        ValueError: subject, mode, rate, stroke speed, amplitude or minutes out of range.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode}")
    if mode not in scenario.modes:
        raise ScenarioError(
            f"scenario {scenario.name!r} is not performed in {mode}-finger mode "
            f"(modes: {', '.join(map(str, scenario.modes))})",
            source=scenario.source,
            column="modes",
        )
    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate}")
    for key, value in (("stroke_speed", stroke_speed), ("amplitude", amplitude),
                       ("minutes", minutes)):  # fmt: skip
        if value is not None and not value > 0:
            raise ValueError(f"{key} must be positive, got {value}")
    subj = get_subject(subject, fit=fit)
    if library is None:
        from ...edges.library import load_library

        library = load_library()
    rng = np.random.default_rng([seed, subject, mode])
    tl = _timeline(scenario, subj, mode, library, rng, stroke_speed, amplitude, minutes)

    n = int(np.floor(tl.end * rate + 1e-9))
    t = np.arange(n) / rate  # (n,)
    t0 = np.array(tl.t0)
    seg = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(t0) - 1)  # (n,)
    dur = np.array(tl.dur)[seg]  # (n,)
    tau = (t - t0[seg]) / dur  # (n,)
    s = minimum_jerk(tau)[:, None]  # (n, 1)
    phase = np.array(tl.phase, dtype=np.int8)[seg]  # (n,)
    p0, p1 = np.array(tl.p0)[seg], np.array(tl.p1)[seg]  # (n, 12)
    m0, m1 = np.array(tl.m0)[seg], np.array(tl.m1)[seg]
    e = enslaving_matrix(subj.enslaving, subj.crosstalk)
    e_off = e - np.eye(len(JOINTS))
    motion = m0 + (m1 - m0) * s  # (n, 12) intended manipulation displacement
    transient = (p1 - p0) * (2.0 * s * (1.0 - s))  # (n, 12) zero at both ends of a move
    # Per-joint onset delays: joint j starts delay[j] late and still arrives at the end.
    delay = np.array(tl.delay)[seg]  # (n, 12)
    elapsed = (t - t0[seg])[:, None]  # (n, 1)
    s_joint = minimum_jerk((elapsed - delay) / (dur[:, None] - delay))  # (n, 12)
    # Overshoot settles back after its transition, before the next one starts: a joint
    # given less time than ``settle`` overshoots less, in proportion.
    over = np.array(tl.over)  # (segments, 12)
    moves = np.flatnonzero(np.array(tl.phase) == _MOVE)
    ends = t0[moves] + np.array(tl.dur)[moves]  # (moves,)
    gap = np.r_[t0[moves[1:]], tl.end] - ends
    settle = np.maximum(np.minimum(subj.settle, gap), 1e-9)
    over[moves] *= np.minimum(1.0, gap / subj.settle)[:, None]
    q = p0 + (p1 + over[seg] - p0) * s_joint + motion @ e.T + transient @ e_off.T  # (n, 12)
    last = np.searchsorted(ends, t, side="right") - 1  # (n,) the transition that ended last
    since = (t - ends[np.maximum(last, 0)]) / settle[np.maximum(last, 0)] if len(moves) else t
    settling = (last >= 0) & (since < 1.0) & (phase != _MOVE)
    residue = over[moves[last[settling]]] if len(moves) else np.zeros((0, len(JOINTS)))
    q[settling] += residue * (1.0 - minimum_jerk(since[settling]))[:, None]

    rest = _prototype(library, "standby")
    base, d = _sensor_map(rest)
    nominal = crosstalk(base + (q - rest) @ d.T, base, subj.abduction)  # (n, 22)
    bend = base + subj.gain * (nominal - base) + subj.offset
    bend += _tugs(tl.tugs, t)

    noise_rng = np.random.default_rng([seed, subject, mode, 1])
    k = len(SENSORS_22)
    bend += tremor(noise_rng, n, rate, subj.tremor_hz, subj.tremor)
    bend += subj.sway * _band_noise(noise_rng, n, rate, k, lambda f: 1.0 / (1.0 + (f / 0.7) ** 4))
    periods = noise_rng.uniform(30.0, 120.0, k)
    phases = noise_rng.uniform(0.0, 2 * np.pi, k)
    amps = subj.drift * noise_rng.uniform(0.3, 1.0, k)
    bend += amps * np.sin(2 * np.pi * t[:, None] / periods + phases)
    bend += noise_rng.normal(0.0, subj.noise, (n, k))
    bend += glove_slip(noise_rng, t, subj.slip)
    counts = readout(bend, subj.hysteresis)  # (n, 22)
    counts = spikes(np.random.default_rng([seed, subject, mode, 3]), counts, rate, subj.spike_rate)

    labels = np.array(tl.label, dtype=str)[seg]
    meta = {
        "scenario": scenario.name,
        "subject": str(subject),
        "seed": str(seed),
        "mode": str(mode),
    }
    if fit != 1.0:
        meta["fit"] = f"{fit:g}"
    if url:
        meta["source"] = url
    tc = np.clip(tau, 0.0, 1.0)
    ds = 30.0 * tc * tc * (1.0 - tc) * (1.0 - tc) / dur  # (n,) minimum-jerk ds/dt, 1/s
    speed = np.where(phase >= _OUT, ds * np.max(np.abs(m1 - m0), axis=1), 0.0)
    truth = Truth(phase, np.array(tl.stroke, dtype=np.int64)[seg], speed, q)
    pressed = _button(tl.strokes, t, np.random.default_rng([seed, subject, mode, 2]))
    return Recording(t, counts, rate, labels, pressed if button else None, meta, url), truth


def _button(
    strokes: list[tuple[float, float]], t: NDArray[np.float64], rng: np.random.Generator
) -> NDArray[np.bool_]:
    """(n,) wrist button: pressed ~0.2 s before a manipulation step's strokes to ~0.2 s after."""
    pressed = np.zeros(len(t), dtype=bool)
    for first, last in strokes:
        lead, lag = rng.uniform(0.15, 0.25, 2)
        pressed |= (t >= first - lead) & (t < last + lag)
    return pressed
