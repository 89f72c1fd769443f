"""The ``handyman eval`` report: :func:`write_eval_report` (targets, the thesis's claims,
the task-position figures, metrics per finger mode, recognition, false activations, link,
provenance) and its sections for following, the speed sweep, mixed sessions and everyday
movement."""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...core.hand.default import DEFAULT_HAND_NAME
from ...core.vocabulary import DOFS
from .figures import _bars, _confusion_figure, _subject_figure, _sweep_figure, _thesis_figure
from .page import _MISSING, Page, _provenance_table, _subject_phrase, write_json
from .summary import markdown_summary

if TYPE_CHECKING:
    from ..experiments import ExperimentResults

__all__ = ["write_eval_report"]


def _regenerate(results: Mapping[str, Any]) -> str:
    return str(results["provenance"]["command"])


def write_eval_report(out: Path, experiment: ExperimentResults) -> Path:
    """Write ``index.html``, the figures and ``results.json`` of ``handyman eval``.

    ``experiment.results`` must carry ``provenance``, ``config`` and ``claims``, and may
    carry ``targets`` (:func:`handyman.apps.experiments.check_targets`). The page names the
    subject set; the sweep, following/entry, mixed-session and everyday-movement sections
    appear when their results are there. Returns the path of ``index.html``.
    """
    out.mkdir(parents=True, exist_ok=True)
    results = experiment.results
    write_json(out / "results.json", results)
    lib = experiment.library
    names = [n for n in lib.names if lib.gestures[n].motion is not None]
    engines = list(results["config"]["engines"])
    summary = results["manipulation"]["summary"]
    page = Page("handyman eval: the thesis's chapter 4 experiments, measured", results)
    cfg = results["config"]
    page.para(
        f"Virtual operator: {_subject_phrase(cfg)}, "
        f"{cfg['trials']} trial(s) each, seeds {cfg['seed']}..{cfg['seed'] + cfg['trials'] - 1}, "
        f"finger modes {', '.join(map(str, cfg['modes']))} and the pistol grip; recognisers "
        f"{', '.join(engines)} on the same recordings. Every number on this page is in "
        "results.json.",
        cls="meta",
    )
    if cfg.get("subject_note"):
        page.para(f"Note: {cfg['subject_note']}.", cls="differs")
    page.code(_regenerate(results))

    if results.get("targets"):
        page.heading("What a user needs, measured", anchor="targets")
        page.table(
            ["#", "target", "measured here", "verdict", "note"],
            [
                [
                    str(i + 1),
                    page.cell(f"targets.{i}.target"),
                    page.cell(f"targets.{i}.measured"),
                    page.cell(f"targets.{i}.verdict", cls=_TARGET_CLASS[t["verdict"]]),
                    page.cell(f"targets.{i}.note"),
                ]
                for i, t in enumerate(results["targets"])
            ],
        )

    page.heading("The thesis's claims beside our measurements", anchor="claims")
    rows = []
    for i, _ in enumerate(results["claims"]):
        base = f"claims.{i}"
        rows.append(
            [
                str(i + 1),
                page.cell(f"{base}.thesis"),
                page.cell(f"{base}.measured"),
                page.cell(f"{base}.verdict", cls=results["claims"][i]["verdict"]),
                page.cell(f"{base}.note"),
            ]
        )
    page.table(["#", "thesis", "measured here", "verdict", "where we differ, and why"], rows)

    page.heading("Task position per frame (thesis Figs. 4.1–4.6)", anchor="figures")
    page.para(
        "One trial per manipulation type (first subject, first trial, three-finger mode; "
        "the pistol grip in its own mode): the commanded task position of every DoF as sent "
        "on the link, the intended DoF bold; below, the manipulation gesture recognised on "
        "each frame. Left fuzzy logic, right the command algorithm, on the same frames."
    )
    for m in (x for x in DOFS if (x, engines[0]) in experiment.examples):
        traces = {e: experiment.examples[(m, e)] for e in engines if (m, e) in experiment.examples}
        src = _thesis_figure(out / f"fig-{m}.png", m, traces, names)
        page.figure(src, f"{m}: task position and recognised gesture per frame")

    for mode in summary:
        title = "pistol grip" if mode == "pistol" else f"{mode}-finger mode"
        page.heading(f"Metrics, {title}", anchor=f"mode-{mode}")
        tables = (
            (
                ["type / engine", "trials", "drift: trials", "while performing",
                 "entering the posture", "travel (deg/mm)", "peak", "frames with drift",
                 "other type recognised", "jitter (/s)", "dropouts (/s) first stroke", "later",
                 "recognised"],
                [("trials", 0), ("trials_with_drift", 0), ("trials_with_performing_drift", 0),
                 ("trials_with_entering_drift", 0), ("drift_total_sum", 1),
                 ("drift_peak_max", 1), ("drift_fraction", 3), ("unintended_recognition", 4),
                 ("jitter", 2), ("flicker_onset", 2), ("flicker_later", 2), ("recognised", 3)],
            ),
            (
                ["type / engine", "limit (deg/mm)", "entry offset", "ROM: mean peak",
                 "largest peak", "reach", "follow", "strokes", "stroke SD", "trial SD"],
                [("limit", 0), ("onset_offset", 1), ("rom_mean", 1), ("rom_peak", 1),
                 ("reach", 2), ("follow", 2), ("strokes", 1), ("stroke_sd", 2),
                 ("trial_sd", 2)],
            ),
        )  # fmt: skip
        for header, columns in tables:
            rows = []
            for m, per in summary[mode].items():
                for e in per:
                    k = f"manipulation.summary.{mode}.{m}.{e}"
                    rows.append([f"{m} {e}", *[page.cell(f"{k}.{c}", d) for c, d in columns]])
            page.table(header, rows)
        if mode != "pistol":
            drift = _bars(
                out / f"drift-{mode}.png",
                summary,
                mode,
                "drift_fraction",
                "share of frames with another DoF moved",
                engines,
                f"Drift, {title}: share of the frames on which a DoF\nother than the "
                "intended one was off zero (0 is ideal)",
            )
            reach = _bars(
                out / f"reach-{mode}.png",
                summary,
                mode,
                "reach",
                "mean stroke peak / DoF limit",
                engines,
                f"Range of motion, {title}:\nhow far a stroke takes the DoF (1 = its limit)",
            )
            page.figures([(drift, f"Drift, {title}"), (reach, f"Range of motion, {title}")])
    page.para(
        "Drift: trials in which any DoF other than the intended one was commanded away from "
        "zero while the master held the object; 'while performing' counts only changes on "
        "frames labelled with the manipulation, 'entering' those while the hand moved from "
        "the grasp into the manipulation's posture; travel is the summed commanded movement "
        "of the unintended DoFs (mean per trial); frames with drift is the share of the "
        "manipulation's frames on which any unintended DoF is not zero; other type "
        "recognised: share of those frames recognised as another manipulation. Jitter: "
        "reversals of the commanded displacement per second of steady operator motion. "
        "Dropouts: the intended gesture lost per second of steady motion. Entry offset: the "
        "intended DoF's command before the first stroke. ROM: each stroke's peak command in "
        "the direction of motion; reach: mean peak over the DoF's limit; follow: mean stroke "
        "excursion (max − min) over the limit, how far the command followed the hand. SD: "
        "sample standard deviations of stroke peaks (within a trial) and of trial means "
        "(across trials, per subject). All means are over trials."
    )

    trials = results["manipulation"].get("trials") or []
    if len({t["subject"] for t in trials}) > 1:
        page.figure(
            _subject_figure(out / "subjects.png", trials, engines),
            "Per subject: recall on the frames where the manipulating joint moves, and the "
            "share of strokes the command followed, per type (results.json: "
            "manipulation.trials).",
        )
    _following_section(page, summary, engines)
    if results.get("sweep"):
        _sweep_section(page, out, results["sweep"], engines)
    rec = results.get("recognition")
    if results.get("sessions"):
        _sessions_section(page, results["sessions"], engines)
    if rec:
        page.heading("Recognition over mixed sessions", anchor="recognition")
        page.para(
            f"The session scenario in modes {', '.join(map(str, cfg['modes']))}, closed loop "
            "(the recogniser sees the master's state). Frames between postures are not "
            "counted; a manipulation's frames count while its tested joints move."
        )
        header = ["gesture", *[f"{e} {w}" for e in engines for w in ("precision", "recall")]]
        rows = []
        first = rec["engines"][engines[0]]
        for g in first["classes"]:
            rows.append(
                [
                    g,
                    *[
                        page.cell(f"recognition.engines.{e}.{w}.{g}", 3)
                        for e in engines
                        for w in ("precision", "recall")
                    ],
                ]
            )
        rows.append(
            [
                "all (accuracy)",
                *[
                    c
                    for e in engines
                    for c in (
                        page.cell(f"recognition.engines.{e}.accuracy", 3),
                        page.cell(f"recognition.engines.{e}.frames"),
                    )
                ],
            ]
        )
        page.table(header, rows)
        page.figure(_confusion_figure(out / "confusion.png", rec), "Confusion matrices")

    _everyday_section(page, results.get("everyday") or {}, engines)
    page.heading("Everyday movements (NinaPro): false activations", anchor="ninapro")
    if results["ninapro"]:
        header = [
            "file",
            "minutes",
            *[
                f"{e} {k}"
                for e in engines
                for k in (
                    "formations",
                    "grasps",
                    "manipulations",
                    "commands /min",
                    "false onsets /min",
                    "longest unrecognised hold (s)",
                )
            ],
        ]
        rows = []
        for i, item in enumerate(results["ninapro"]):
            rows.append(
                [
                    Path(item["file"]).name,
                    page.cell(f"ninapro.{i}.{engines[0]}.minutes", 2),
                    *[
                        page.cell(f"ninapro.{i}.{e}.{k}", d)
                        for e in engines
                        for k, d in (
                            ("counts.formation", 0),
                            ("counts.grasp", 0),
                            ("counts.manipulation", 0),
                            ("per_minute.total", 2),
                            ("onsets.per_minute", 2),
                            ("longest_hold.seconds", 1),
                        )
                    ],
                ]
            )
        page.table(header, rows)
    else:
        page.para(
            "Not run: no recording given (handyman eval --ninapro FILE.mat ...). "
            "NinaPro data are not part of this repository."
        )

    page.heading("Link and latency", anchor="link")
    rows = [
        [
            label,
            page.cell(f"link.{k}.payload_bytes"),
            page.cell(f"link.{k}.payload_bps", 0),
            page.cell(f"link.{k}.wire_bps", 0),
        ]
        for label, k in (
            ("one byte per frame (ours)", "one_byte"),
            ("22 raw sensors, 8 bit", "raw_sensors_8bit"),
            ("22 joint angles, float32", "float32_angles"),
        )
    ]
    rows.append(
        [
            "thesis (2.1)",
            "<td>" + _MISSING + "</td>",
            page.cell("link.thesis_bps", 0),
            "<td>" + _MISSING + "</td>",
        ]
    )
    page.table(["stream", "bytes/frame", "payload bit/s", "wire bit/s (IPv4+UDP)"], rows)
    page.table(
        ["engine", "frames", "p50 (µs)", "p99 (µs)", "max (µs)"],
        [
            [
                e,
                page.cell(f"latency.{e}.samples"),
                page.cell(f"latency.{e}.p50_us", 1),
                page.cell(f"latency.{e}.p99_us", 1),
                page.cell(f"latency.{e}.max_us", 1),
            ]
            for e in results["latency"]
        ],
    )
    page.para(
        "Latency: a glove frame entering the master's per-frame path until its byte has "
        "left the UDP socket (127.0.0.1), over one session; the frame budget at 90 Hz is "
        "11.1 ms."
    )
    if results.get("object_motion"):
        _object_motion_section(page, results["object_motion"])
    page.heading("Provenance", anchor="provenance")
    _provenance_table(page, ["elapsed (s)", page.cell("elapsed_s", 1)])
    (out / "summary.md").write_text(markdown_summary(results), encoding="utf-8")
    index = out / "index.html"
    index.write_text(page.render(), encoding="utf-8")
    return index


_TARGET_CLASS = {"met": "agrees", "not met": "differs", "not run": "partly"}


def _following_section(page: Page, summary: Mapping[str, Any], engines: Sequence[str]) -> None:
    """Follow per stroke and the entry offset, per mode, type and engine."""
    first = next(iter(next(iter(summary.values())).values()))
    if "follow_fraction" not in first[engines[0]]:
        return
    page.heading("Following each stroke, and the entry", anchor="following")
    page.para(
        "Against the operator's ground truth. Follow: per stroke, the change of the command "
        "sent (through the stroke and up to 0.3 s of hold after it) over gain × the change "
        "of the measured joint's glove count, clipped at the DoF's limits; a stroke is "
        "followed at >= 0.80. Saturated: strokes the limit left nothing to follow. Entry "
        "offset: the largest command of the intended DoF before the first stroke, in link "
        "quantizer steps (2 deg, 1 mm); at most 1 is clean. Recall on moving frames: share "
        "of the stroke frames on which the operator moves the tested joints at the motion "
        "floor or faster that are recognised as the manipulation."
    )
    columns = [
        ("follow_fraction", 2),
        ("follow_fraction_out", 2),
        ("follow_fraction_back", 2),
        ("follow_median", 2),
        ("strokes_measured", 0),
        ("strokes_saturated", 0),
        ("trials_saturated_before_first", 0),
        ("entry_offset_steps", 1),
        ("entry_offset_steps_max", 1),
        ("moving_recall", 2),
        ("moving_recall_out", 2),
        ("moving_recall_back", 2),
    ]
    rows = []
    for mode, per_type in summary.items():
        for m, per in per_type.items():
            for e in per:
                k = f"manipulation.summary.{mode}.{m}.{e}"
                rows.append(
                    [f"{m} mode {mode} {e}", *[page.cell(f"{k}.{c}", d) for c, d in columns]]
                )
    page.table(
        [
            "type / engine",
            "strokes followed",
            "out",
            "back",
            "median follow",
            "strokes scored",
            "saturated",
            "trials at the limit before the first stroke",
            "entry offset (steps)",
            "largest",
            "recall on moving frames",
            "out",
            "back",
        ],
        rows,
    )


def _sweep_section(page: Page, out: Path, sweep: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Speed sweep: recall against mean stroke speed", anchor="sweep")
    targets = "; ".join(
        f">= {t['recall']:.2f} from {t['from']:g} to {t['to']:g} counts/s"
        + (f" on {t['frames']} frames" if "frames" in t else "")
        for t in sweep["targets"]
    )
    page.para(
        f"Sweep {sweep['preset']}: every type at mean stroke speeds "
        f"{', '.join(f'{v:g}' for v in sweep['speeds'])} counts/s and amplitudes "
        f"{', '.join(f'{a:g}' for a in sweep['amplitudes'])} counts, "
        f"{sweep['repetitions']} out-and-back strokes per recording, finger modes "
        f"{', '.join(sweep['modes'])}, subjects {', '.join(map(str, sweep['subjects']))}, "
        "both recognisers on the same frames through the master's per-frame path. Recall is "
        "taken on the frames the operator's ground truth says the joint moves (labelled "
        "with the manipulation, stroke out or back): recognised when the master's command "
        "follows its joint. Visible frames are those on which the glove already shows the "
        "stroke: its reading has left the stroke's first reading by 2 counts (a held joint "
        "toggles between two adjacent counts); no causal recogniser can see the frames "
        "before, and the share of visible frames is the glove's ceiling. "
        f"Target: {targets}, in each direction. "
        "At the glove's 0.6-1.6 deg per count, 20 counts/s is about 12-32 deg/s."
    )
    src = _sweep_figure(out / "sweep.png", sweep, engines)
    page.figure(
        src,
        "Recall against mean stroke speed, one panel per manipulation type: blue fuzzy "
        "logic, orange the command algorithm, grey the glove's ceiling; a point in the red "
        "area misses the target for that speed band.",
    )
    header = ["type / engine", *[f"{v:g} counts/s" for v in sweep["speeds"]]]
    rows = []
    for m in sweep["by_speed"]:
        for e in engines:
            keys = (
                ("recall", ", moving"),
                ("recall_worse_direction", ", moving, worse direction"),
                ("visible_recall", ", visible"),
                ("visible_worse_direction", ", visible, worse direction"),
                ("ceiling", ": the glove's ceiling"),
            )
            for key, label in keys:
                if key not in sweep["by_speed"][m][e]:
                    continue
                rows.append(
                    [
                        f"{m} {e}{label}",
                        *[
                            page.cell(f"sweep.by_speed.{m}.{e}.{key}.{i}", 2)
                            for i in range(len(sweep["speeds"]))
                        ],
                    ]
                )
    page.table(header, rows)
    page.table(
        ["engine", "cells scored", "below target", "worst type", "mode", "amplitude (counts)",
         "speed (counts/s)", "recall out", "recall back", "target"],
        [
            [
                e,
                page.cell(f"sweep.verdict.{e}.rows"),
                page.cell(f"sweep.verdict.{e}.below_target"),
                *(
                    [
                        page.cell(f"sweep.verdict.{e}.worst.{k}", d)
                        for k, d in (("type", 0), ("mode", 0), ("amplitude", 0), ("speed", 0),
                                     ("recall_out", 2), ("recall_back", 2), ("target", 2))
                    ]
                    if sweep["verdict"][e]["worst"] is not None
                    else []
                ),
            ]
            for e in engines
        ],
    )  # fmt: skip
    page.para(
        "Every (mode, type, amplitude, speed) cell, pooled over subjects, with follow per "
        "cell, is in results.json (sweep.rows)."
    )


def _sessions_section(page: Page, sessions: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Mixed sessions: does every manipulation work?", anchor="sessions")
    page.para(
        "The session scenario per finger mode: whether the master reached every "
        "manipulation the session performs (in a manipulation state with that type), and "
        "recall pooled over the frames of static gestures and the frames on which the "
        "operator's ground truth says a manipulation's joint moves (recall), or only those "
        "of them the glove already shows (recall, visible; the speed sweep's visible "
        "frames). A moving frame counts when the master's command follows the joint."
    )
    modes = list(sessions["summary"][engines[0]])
    keys = [("sessions", 0), ("reaching_all", 0), ("recall", 3)]
    if "recall_visible" in sessions["summary"][engines[0]][modes[0]]:
        keys.append(("recall_visible", 3))
    names = {"sessions": "sessions", "reaching_all": "reaching all", "recall": "recall",
             "recall_visible": "recall, visible"}  # fmt: skip
    page.table(
        ["mode", *[f"{e} {names[k]}" for e in engines for k, _ in keys]],
        [
            [
                m,
                *[page.cell(f"sessions.summary.{e}.{m}.{k}", d) for e in engines for k, d in keys],
            ]
            for m in modes
        ],
    )
    missing = [
        (i, e)
        for i, s in enumerate(sessions["sessions"])
        for e in engines
        if not s[e]["reaches_all"]
    ]
    if missing:
        page.table(
            ["session", "mode", "subject", "trial", "engine", "manipulations never reached"],
            [
                [
                    f"{i + 1}",
                    page.cell(f"sessions.sessions.{i}.mode"),
                    page.cell(f"sessions.sessions.{i}.subject"),
                    page.cell(f"sessions.sessions.{i}.trial"),
                    f'<td class="text">{html.escape(e)}</td>',
                    f'<td class="text">'
                    f"{html.escape(', '.join(sessions['sessions'][i][e]['missing']))}</td>",
                ]
                for i, e in missing
            ],
        )


def _everyday_section(page: Page, everyday: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Everyday movement: commands nobody intended", anchor="everyday")
    if "summary" not in everyday:
        page.para(f"Not run: {everyday.get('skipped', 'not asked for')}.")
        return
    page.para(
        f"Scenario {everyday['scenario']!r}, subjects "
        f"{', '.join(map(str, everyday['subjects']))} in turn. No manipulation is intended: "
        "a false onset is the master entering a manipulation state on a frame not labelled "
        "with it, or a DoF's command changing there (once per manipulation run and DoF). "
        "Longest unrecognised hold: the longest time one state other than standby was held "
        "while no gesture was recognised."
    )
    page.table(
        ["engine", "minutes", "false onsets", "per minute", "longest unrecognised hold (s)",
         "in state", "commands issued"],
        [
            [
                e,
                page.cell("everyday.minutes", 1),
                page.cell(f"everyday.summary.{e}.onsets"),
                page.cell(f"everyday.summary.{e}.per_minute", 2),
                page.cell(f"everyday.summary.{e}.longest_hold_s", 1),
                page.cell(f"everyday.summary.{e}.longest_hold_state"),
                page.cell(f"everyday.summary.{e}.commands"),
            ]
            for e in engines
        ],
    )  # fmt: skip


_EMPTY = "<td>" + _MISSING + "</td>"


def _object_motion_section(page: Page, motion: Mapping[str, Any]) -> None:
    """Mixed sessions replayed on the simulated hand (``results["object_motion"]``,
    :func:`handyman.apps.experiments.hand_replay.eval_hand_motion`): the object's
    unintended motion per manipulation and the stroke-to-object latency without a link."""
    page.heading("The object's motion on the simulated hand", anchor="object-motion")
    rows = []
    for dof, u in motion["unintended"].items():
        k = f"object_motion.unintended.{dof}"
        lat = f"object_motion.latency.{dof}.total_ms"
        rows.append(
            [
                f"{dof} ({u['unit']})",
                page.cell(f"{k}.sessions"),
                page.cell(f"{k}.commanded_median", 1),
                page.cell(f"{k}.rotation_deg_median", 3),
                page.cell(f"{k}.rotation_deg_max", 3),
                page.cell(f"{k}.translation_mm_median", 3),
                page.cell(f"{k}.translation_mm_max", 3),
                page.cell(f"{lat}.p50", 0) if dof in motion["latency"] else _EMPTY,
                page.cell(f"{lat}.p95", 0) if dof in motion["latency"] else _EMPTY,
            ]
        )
    page.table(
        [
            "manipulation (unit)",
            "sessions",
            "commanded DoF's range (median)",
            "unintended rotation, deg (median)",
            "(max)",
            "unintended translation, mm (median)",
            "(max)",
            "stroke → object p50 (ms)",
            "p95 (ms)",
        ],
        rows,
    )
    subjects = ", ".join(str(s) for s in motion["subjects"])
    hand = motion.get("hand", DEFAULT_HAND_NAME)
    page.para(
        f"The mixed session of subject(s) {subjects} (3-finger mode, {motion['engine']} "
        f"recogniser) replayed byte by byte on the simulated hand {hand} in-process, on "
        "glove time "
        "(no link, no second process). Unintended motion: the largest distance of each DoF "
        "not commanded from where it was when the manipulation began, the physical "
        "counterpart of the command's drift. Stroke → object: from the stroke's onset in "
        "the glove stream to the object's first 0.1 deg or mm in the stroke's direction "
        "(docs/demo.md, 'The object's motion'); the stages are in results.json."
    )
