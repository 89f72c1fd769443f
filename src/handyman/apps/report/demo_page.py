"""The ``handyman demo`` report: :func:`write_demo_report`.

The page, top to bottom: what ran; how to read it (the scenario in words, the one time
base) and the glossary (gestures with their postures, DoFs, the master's state diagram),
both from :mod:`.demo_guide`; the outcome; the animation and its frame strip; intended
against recognised against commanded per manipulation; the per-frame timeline; the
slave's snapshots; both recognisers on the same frames; recognition; missed frames; link
and timing; files and provenance. Each section is one function, called in that order by
:func:`write_demo_report` (a new section goes in as one more call).

Every time on the page is glove time: seconds since the glove's first frame.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...core.hand.default import DEFAULT_HAND_NAME
from .demo_guide import glossary, glossary_section, how_to_read_section
from .diagrams import draw_gesture_postures, draw_state_diagram
from .figures import _demo_engines, _demo_timeline
from .page import (
    Page,
    _provenance_table,
    format_duration,
    format_size,
    format_value,
    lookup,
    write_json,
)

if TYPE_CHECKING:
    from ..demo import DemoRun

__all__ = ["write_demo_report"]

_BEHIND_S = 0.05  # s the slave's simulation may run behind before the page says so
_EMPTY = "<td>–</td>"  # a cell with nothing to show
_ENGINE_LABEL = {"fuzzy": "fuzzy logic", "command": "command algorithm"}


def write_demo_report(out: Path, run: DemoRun, results: dict[str, Any]) -> Path:
    """Write ``index.html``, the figures and ``results.json`` of ``handyman demo``.

    ``results`` is :func:`handyman.apps.demo.demo_results` plus ``provenance``; the
    figures are drawn first, then the animation is waited for (it renders meanwhile in
    its own process) and ``results["animation"]`` and ``results["glossary"]`` are added.
    Returns the path of ``index.html``.
    """
    from ...edges.library import load_library
    from ..demo import slave_per_frame

    out.mkdir(parents=True, exist_ok=True)
    library = run.library if run.library is not None else load_library()
    lib_names = results["recognition"][next(iter(results["recognition"]))]["classes"]
    figures = {
        "timeline": _demo_timeline(out / "timeline.png", run, slave_per_frame(run), lib_names),
        "engines": _demo_engines(out / "engines.png", run),
        "states": draw_state_diagram(out / "states.png"),
        "postures": draw_gesture_postures(out / "postures.png", library),
    }
    results["glossary"] = glossary(library)
    animation = run.finish_animation()
    if animation is not None:
        results["animation"] = animation
    # The folder as a user would mail it, but for this page and results.json (written next).
    results["folder_bytes"] = sum(
        p.stat().st_size
        for p in out.rglob("*")
        if p.is_file() and p.name not in ("index.html", "results.json")
    )
    write_json(out / "results.json", results)
    page = Page("handyman demo: a virtual operator's glove drives a simulated robot hand", results)
    _intro(page)
    how_to_read_section(page)
    glossary_section(page, figures)
    _outcome(page)
    _animation(page)
    _review(page)
    _timeline(page, figures)
    if results.get("object_motion"):
        _object_motion_section(page, out, run, results)
    _snapshots(page)
    _engines(page, figures)
    _recognition(page)
    if "missed" in results:
        _missed_section(page, results)
    _link(page)
    _files(page)
    _provenance_table(page)
    index = out / "index.html"
    index.write_text(page.render(), encoding="utf-8")
    return index


def _intro(page: Page) -> None:
    results = page.results
    cfg = results["config"]
    fit = cfg.get("fit", 1.0)
    page.para(
        f"A virtual operator (simulated subject {cfg['subject']}, seed {cfg['seed']}, "
        f"{cfg['mode']}-finger mode"
        + (f", glove misfit {fit:g}" if fit != 1.0 else "")
        + f") wears a simulated data glove and performs the '{cfg['scenario']}' scenario. "
        f"The master recognises each glove frame's hand posture with the "
        f"{_ENGINE_LABEL.get(cfg['engine'], cfg['engine'])} recogniser"
        + (f" and the user library {cfg['library']}" if cfg.get("library") else "")
        + ", turns it into a task command and sends "
        + (
            "one sealed datagram (authenticated mode) per glove frame"
            if cfg.get("auth")
            else "one byte per glove frame"
        )
        + " over UDP on 127.0.0.1 to a separate slave process driving the "
        + (
            f"simulated MuJoCo robot hand {_hand_words(results)}"
            if cfg["robot"] == "sim"
            else "no robot (--robot none)"
        )
        + f". The glove was played at {cfg['speed']:g}× real time. Every number on this "
        "page is in results.json.",
        cls="meta",
    )
    page.code(str(results["provenance"]["command"]))


def _hand_words(results: Mapping[str, Any]) -> str:
    """``hand15 (thumb, index, middle, ring, little)``: the hand's name and its fingers as
    the slave's pose log names them."""
    motion = results.get("object_motion") or {}
    name = motion.get("hand") or results["config"].get("hand") or DEFAULT_HAND_NAME
    fingers = motion.get("fingers") or []
    return f"{name} ({len(fingers)} fingers: {', '.join(fingers)})" if fingers else name


def _outcome(page: Page) -> None:
    results = page.results
    page.heading("Outcome", anchor="outcome")
    live = results["config"]["engine"]
    page.table(
        ["check", "value"],
        [
            ["master's final state", page.cell("consistency.master_final")],
            ["slave's final state", page.cell("consistency.slave_final")],
            ["slave in step with the master", page.cell("consistency.state_in_step")],
            [
                "slave's final task position equals the master's last sent",
                page.cell("consistency.task_matches"),
            ],
            [
                "offline replay of the frames equals the live master",
                page.cell("consistency.offline_matches_live"),
            ],
            [
                f"recognition accuracy, counted frames ({live})",
                page.cell(f"recognition.{live}.accuracy", 3),
            ],
            [
                "manipulation switches to a type the operator did not mean",
                page.cell("review.spurious_switches", cls="bad")
                if results["review"]["spurious_switches"]
                else page.cell("review.spurious_switches"),
            ],
            ["glove frames", page.cell("glove.frames")],
            ["glove time (s)", page.cell("glove.seconds", 1)],
            ["datagrams sent", page.cell("link.sent")],
            ["datagrams received by the slave", page.cell("link.received")],
        ],
    )
    wrong = results["review"]["spurious_recognitions"]
    if wrong:
        page.para(
            f"The recogniser saw a manipulation gesture the operator did not mean {len(wrong)} "
            "time(s), briefly: "
            + "; ".join(
                f"{w['gesture']} at {w['t']:.2f} s for {w['frames']} frame(s)"
                + (" (the master switched to it)" if w["master_followed"] else " (held back)")
                for w in wrong
            )
            + ". Held back means the guard's dwell did not let it through, so nothing "
            "moved; the table of manipulations below has the details."
        )


def _animation(page: Page) -> None:
    anim = page.results.get("animation")
    if anim is None:
        return
    page.heading("The session as moving pictures", anchor="animation")
    if "error" in anim:
        page.para(f"No animation: {anim['error']}")
        return
    page.raw(
        f'<video src="{html.escape(anim["file"])}" controls loop muted playsinline '
        f'preload="metadata" width="{int(anim["size"][0] * 1.5)}" '
        f'height="{int(anim["size"][1] * 1.5)}"></video>'
    )
    page.para(
        f"The slave's simulated hand (left) as the live slave moved it, one picture every "
        f"{1 / anim['fps']:.1f} s of glove time; right: the glove time, what the operator "
        "does (the scenario), the gesture the master recognised, the master's state and a "
        "bar per DoF of the task position it sent (the commanded type outlined; full scale "
        "40 deg or 20 mm). The slave kept its poses (handyman slave --poses) and each is "
        "shown at the glove time of the frame the master was sending then, so the hand "
        "lags the panel by the link and the controller. "
        f"The video is a sibling file ({anim['file']}, "
        f"{format_size(int(anim['bytes']))}, H.264) rather than embedded in the page: the "
        "report is a folder of figures anyway, and the page stays small. The whole folder "
        "zipped is small enough to mail (see Files)."
    )
    strip = anim["strip"]
    page.figure(
        strip["file"],
        "Key moments (glove time): for each state the master held at least 0.6 s, the "
        "moment its commanded DoF was furthest out (in a manipulation) or its last moment.",
    )


def _review(page: Page) -> None:
    review = page.results["review"]
    if not review["per_manipulation"]:
        return
    page.heading("Each manipulation: intended, recognised, commanded (live run)", anchor="review")
    rows = []
    for i, m in enumerate(review["per_manipulation"]):
        k = f"review.per_manipulation.{i}"
        rows.append(
            [
                m["intended"],
                page.cell(f"{k}.from", 2),
                page.cell(f"{k}.to", 2),
                page.cell(f"{k}.recognised_share", 2),
                page.cell(f"{k}.others_text"),
                page.cell(f"{k}.entry_offset", 2),
                page.cell(f"{k}.types_text"),
                page.cell(f"{k}.peak", 0),
                page.cell(f"{k}.unit"),
                page.cell(f"{k}.moved_text"),
            ]
        )
    page.table(
        [
            "intended (scenario)",
            "from (s)",
            "to (s)",
            "recognised as intended (share of its frames)",
            "recognised otherwise (frames)",
            "master entered it, after the label's start (s)",
            "types the master commanded meanwhile",
            "peak commanded",
            "unit",
            "other DoFs' net change",
        ],
        rows,
    )
    n_spurious = review["spurious_switches"]
    page.para(
        "Intended: the scenario's label (what the operator means). Recognised: the gesture "
        "on each of those frames; none includes the rest between strokes. Entered: when "
        "the master first switched to this type, searched from the end of the posture "
        "before (negative: already in the transition); the guard's dwell (results.json: "
        "config.guard) holds it back at least that long. Commanded: the largest |task "
        "position| of the intended DoF and the net change of the others over the span "
        "(deg or mm by DoF). "
        f"Spurious manipulation switches (to a type the operator did not mean): {n_spurious}."
    )


def _timeline(page: Page, figures: Mapping[str, str]) -> None:
    results = page.results
    page.heading("Per frame: gesture, master and slave state, task position", anchor="timeline")
    page.figure(
        figures["timeline"],
        "Glove time on the x axis. Top: the gesture recognised on each frame. Second: the "
        "master's state and the slave's (its state and mode on the same scale; the slave "
        "has release instead of formations). Bottom two: the task position the master "
        "sent, rotations in degrees and translations in millimetres.",
    )
    rows = [
        [f"change {i + 1}", page.cell(f"changes.{i}.t", 2), page.cell(f"changes.{i}.master")]
        for i in range(len(results["changes"]))
    ]
    page.table(["", "glove time (s)", "master state (and manipulation type) from then on"], rows)


def _snapshots(page: Page) -> None:
    results = page.results
    if not results["snapshots"]:
        return
    page.heading("The slave's simulated hand at key moments", anchor="snapshots")
    cells = []
    for i, snap in enumerate(results["snapshots"]):
        label = str(lookup(results, f"snapshots.{i}.label"))
        when = snap["glove_t"]
        caption = (f"glove t ≈ {format_value(when, 1)} s: " if when is not None else "") + label
        cells.append(
            f'<figure><img src="{html.escape(snap["file"])}" alt="{html.escape(label)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    page.raw(
        "<details><summary>The slave's own snapshots, full quality (click to show)</summary>"
        f'<div class="snaps">{"".join(cells)}</div></details>'
    )
    page.para(
        "Written by the slave process (handyman slave --robot sim --snapshots DIR) at the "
        "end of every task state, and when it stops. The glove time is that of the last "
        "frame the master had sent by then."
    )


def _engines(page: Page, figures: Mapping[str, str]) -> None:
    results = page.results
    page.heading(
        "Each manipulation of the session, both recognisers on the same frames",
        anchor="manipulations",
    )
    page.figure(
        figures["engines"],
        "The same glove frames through the master with each recogniser (offline): task "
        "position of every DoF (rotations in deg, translations in mm); dotted lines mark "
        "where the operator starts each manipulation.",
    )
    header = [
        "type / engine",
        "frames",
        "unintended travel (deg or mm)",
        "unintended recognised (share)",
        "jitter (/s)",
        "dropouts (/s)",
        "recognised (share)",
        "strokes",
        "ROM mean (deg or mm)",
        "ROM peak (deg or mm)",
    ]
    rows = []
    for m, per in results["manipulations"].items():
        for e in per:
            k = f"manipulations.{m}.{e}"
            rows.append(
                [
                    f"{m} {e}",
                    page.cell(f"{k}.frames"),
                    page.cell(f"{k}.unintended_travel", 1),
                    page.cell(f"{k}.unintended_recognition", 3),
                    page.cell(f"{k}.jitter", 2),
                    page.cell(f"{k}.dropouts", 2),
                    page.cell(f"{k}.recognised", 3),
                    page.cell(f"{k}.strokes"),
                    page.cell(f"{k}.rom_mean", 1),
                    page.cell(f"{k}.rom_peak", 1),
                ]
            )
    page.table(header, rows)
    page.para(
        "Unintended travel: commanded movement of the other DoFs while the operator performs "
        "this manipulation. Unintended recognised: share of its frames recognised as another "
        "manipulation. Jitter: reversals of the commanded displacement per second of steady "
        "motion. Dropouts: the intended gesture lost per second of steady motion. ROM: each "
        "stroke's peak command in the direction of motion, in the type's unit. Definitions: "
        "handyman.apps.evaluation."
    )
    for i, item in enumerate(results["not_entered"]):
        states = ", ".join(lookup(results, f"not_entered.{i}.master_states"))
        page.para(
            f"The operator performed {item['manipulation']} on {item['frames']} frames, but the "
            f"live master never entered it: it was in {states} then, where the gestures "
            "leading to it are not admissible (docs/state-machines.md), so the rows above "
            "show nothing commanded."
        )


def _recognition(page: Page) -> None:
    results = page.results
    page.heading("Recognition", anchor="recognition")
    engines = list(results["recognition"])
    rows = [
        [g, *[page.cell(f"recognition.{e}.recall.{g}", 3) for e in engines]]
        for g in results["recognition"][engines[0]]["classes"]
    ]
    rows.append(
        [
            "all frames counted (accuracy)",
            *[page.cell(f"recognition.{e}.accuracy", 3) for e in engines],
        ]
    )
    page.table(["gesture", *[f"{e} recall" for e in engines]], rows)
    review = results["review"]
    page.para(
        "Labelled frames, closed loop (the recogniser sees the master's state); between "
        "postures nothing is counted, and a manipulation's frames count while its tested "
        "joints move. Recall alone hides what happens between postures: in the live run "
        f"the master made {review['spurious_switches']} spurious manipulation switch(es) "
        f"and the recogniser saw {len(review['spurious_recognitions'])} brief run(s) of a "
        "manipulation gesture the operator did not mean (Outcome; the entry offsets are "
        "in the table of manipulations)."
    )


def _link(page: Page) -> None:
    results = page.results
    t = results["timings"]
    page.heading("Link, latency and timing", anchor="link")
    page.table(
        ["item", "value"],
        [
            ["lost datagrams", page.cell("link.lost")],
            ["invalid datagrams", page.cell("link.invalid")],
            ["from unknown peers", page.cell("link.unknown_peer")],
            ["gaps > 1.5 frames at the slave", page.cell("link.gaps")],
            ["watchdog link losses (> 0.1 s without a byte)", page.cell("link.link_losses")],
            ["values ignored by the slave", page.cell("link.ignored")],
            [
                "payload bit/s (per second of glove time)",
                page.cell("link.bandwidth.payload_bps", 0),
            ],
            ["wire bit/s with IPv4 + UDP headers", page.cell("link.bandwidth.wire_bps", 0)],
            ["master per-frame latency p50 (ms)", page.cell("latency_ms.p50", 3)],
            ["master per-frame latency p99 (ms)", page.cell("latency_ms.p99", 3)],
            ["master per-frame latency max (ms)", page.cell("latency_ms.max", 1)],
            ["master state change → slave in step, p50 (ms)", page.cell("link.lag.p50_ms", 1)],
            ["master state change → slave in step, max (ms)", page.cell("link.lag.max_ms", 1)],
            ["state changes followed", page.cell("link.lag.changes")],
            [
                "slave listening, after the demo started it (s)",
                page.cell("timings.slave_start_s", 1),
            ],
            *(
                [["master's recogniser built, meanwhile (s)", page.cell("timings.recognizer_s", 1)]]
                if "recognizer_s" in t
                else []
            ),
            *(
                [["both ready: the live run starts (s)", page.cell("timings.ready_s", 1)]]
                if "ready_s" in t
                else []
            ),
            ["master's live run, wall clock (s)", page.cell("timings.master_s", 1)],
            ["start to slave stopped (s)", page.cell("timings.live_s", 1)],
            *(
                [
                    [
                        "animation rendered, in the background: wall clock (s)",
                        page.cell("animation.wall_s", 1),
                    ],
                    ["animation rendered: CPU (s)", page.cell("animation.cpu_s", 1)],
                ]
                if "cpu_s" in results.get("animation", {})
                else []
            ),
            *(
                [
                    [f"authenticated mode: datagrams {k}", page.cell(f"link.auth.{k}")]
                    for k in results["link"]["auth"]
                ]
                if results["link"].get("auth")
                else []
            ),
        ],
    )
    lat = results["latency_ms"]
    page.para(
        "Latency: a glove frame entering the master's per-frame path (features, recogniser, "
        "state machine, displacement, schedule) until its byte has left the UDP socket; "
        f"typically {format_duration(lat['p50'] / 1e3 if lat.get('p50') is not None else None)}"
        " (p50). "
        "State change → slave in step: from the master's first state word of a change to the "
        "slave's log event, by wall clock; the slave acts on the second copy, one frame "
        "later, i.e. 1/(90·speed) s. A gap or watchdog loss is the slave's loop pausing "
        "(the simulation or a snapshot taking longer than a frame), not the network. "
        "Start-up times are wall-clock seconds since the demo started the slave (the "
        "progress lines count from the command's own start, a moment earlier)."
    )
    if results.get("session"):
        _session_latency(page)


#: ``session info``'s stages, in the order a frame passes them, with what they are.
_SESSION_STAGES = (
    ("glove_read_to_recognised", "glove read → recognised (master: features, recogniser)"),
    ("recognised_to_sent", "recognised → sent (guard, state machine, schedule, socket)"),
    ("sent_to_received", "sent → received (UDP on 127.0.0.1, the slave's receive loop)"),
    ("received_to_commanded", "received → commanded (slave state machine → hand target)"),
    ("commanded_to_moved", "commanded → moved (controller and physics, per run of commands)"),
    ("glove_read_to_received", "glove read → received (end to end to the slave)"),
    ("glove_read_to_moved", "glove read → moved (end to end to the object)"),
)


def _session_latency(page: Page) -> None:
    """The recorded session's per-stage latency (``demo --record``; ``session info``)."""
    session = page.results["session"]
    rows = []
    for key, label in _SESSION_STAGES:
        if session["latency"].get(key) is None:
            continue
        k = f"session.latency.{key}"
        rows.append(
            [label, page.cell(f"{k}.n"), page.cell(f"{k}.p50_ms", 2),
             page.cell(f"{k}.p95_ms", 2), page.cell(f"{k}.p99_ms", 2)]
        )  # fmt: skip
    page.heading("Per-stage latency of the recorded session", anchor="session")
    page.table(["stage", "n", "p50 (ms)", "p95 (ms)", "p99 (ms)"], rows)
    page.para(
        f"From the session file {html.escape(session['file'])} "
        f"({format_size(int(session['size_bytes']))}, {session['duration_s']:.1f} s), "
        "every stream of both sides on one time base (handyman session info prints the "
        "same; docs/sessions.md). The stages are stamped per record on each host's clock "
        "(here one machine, one monotonic clock); the end-to-end rows are measured on their "
        "own, not summed."
    )


def _files(page: Page) -> None:
    results = page.results
    anim = results.get("animation", {})
    extra = (
        f'<li><a href="{html.escape(anim["file"])}">{html.escape(anim["file"])}</a>: the '
        "animation (H.264 MP4), "
        f'<a href="{html.escape(anim["strip"]["file"])}">{html.escape(anim["strip"]["file"])}'
        "</a>: its key frames; animation.json describes them; slave-poses.npz: the poses "
        "they are rendered from</li>"
        if "file" in anim
        else ""
    )
    size = format_size(int(results["folder_bytes"]))
    page.heading("Files", anchor="files")
    page.raw(
        '<ul><li><a href="results.json">results.json</a>: every number above</li>'
        '<li><a href="master.jsonl">master.jsonl</a>, <a href="slave.jsonl">slave.jsonl</a>: '
        "the two processes' logs (docs/protocol.md, Logs)</li>"
        f"{extra}</ul>"
    )
    page.para(
        f"The folder holds {size} besides this page and results.json (a few hundred kB "
        "more): zipped, it is small enough to mail."
    )


def _missed_section(page: Page, results: Mapping[str, Any]) -> None:
    """Frames a gesture was expected on but not recognised, with the coach's advice for
    one frame of each of the longest spans (``results["missed"]``,
    :func:`handyman.apps.demo.missed_frames`)."""
    missed = results["missed"]
    page.heading(
        "Missed frames: where the operator's (simulated) hand did not make the gesture "
        "the recogniser expects",
        anchor="missed",
    )
    page.table(
        ["frames", "count"],
        [
            ["counted for recognition", page.cell("missed.counted")],
            ["expected gesture not recognised", page.cell("missed.missed")],
            ["spans of consecutive missed frames", page.cell("missed.spans")],
            *[[g, page.cell(f"missed.by_gesture.{g}")] for g in missed["by_gesture"]],
        ],
    )
    if not missed["shown"]:
        page.para("The fuzzy recogniser recognised every counted frame as its gesture.")
        return
    rows = []
    for i in range(len(missed["shown"])):
        k = f"missed.shown.{i}"
        rows.append(
            [
                f"span {i + 1}",
                page.cell(f"{k}.expected"),
                page.cell(f"{k}.start_t", 2),
                page.cell(f"{k}.frames"),
                page.cell(f"{k}.state"),
                page.cell(f"{k}.recognised"),
                page.cell(f"{k}.strength", 2),
                page.cell(f"{k}.posture", 2),
                page.cell(f"{k}.firing"),
                page.cell(f"{k}.worst"),
                page.cell(f"{k}.hint"),
            ]
        )
    page.table(
        [
            "span",
            "expected",
            "from (s)",
            "frames",
            "master state",
            "recognised",
            "closeness",
            "posture",
            "also firing",
            "most in the way",
            "what to change (middle frame)",
        ],
        rows,
    )
    page.para(
        "The fuzzy recogniser on the same frames (offline). Counted frames as in the "
        "recognition table; for each of the longest spans of consecutive missed frames, "
        "the gesture coach's advice for its middle frame in the state the recogniser saw: "
        "closeness is the expected gesture's firing strength, posture the same without "
        "its rate terms, and each input outside its label's range with the move that "
        "brings it in (handyman coach gives the same advice live; docs/coach.md). The "
        "full advice is in results.json."
    )


def _object_motion_section(page: Page, out: Path, run: DemoRun, results: Mapping[str, Any]) -> None:
    """The object's motion from the slave's pose log (``results["object_motion"]``,
    :func:`handyman.apps.demo.motion.object_motion`): pose against command per DoF, the
    tracking error and unintended motion per manipulation, the stroke-to-object latency."""
    from ..demo.motion import pose_on_glove_time
    from .motion_figures import plot_latency_stages, plot_pose_vs_command

    motion = results["object_motion"]
    page.heading("The object's motion, measured", anchor="object-motion")
    found = pose_on_glove_time(run)
    if found is not None:
        series, pose_t = found
        tr = run.trace
        page.figure(
            plot_pose_vs_command(
                out / "object_pose.png",
                tr.t,
                tr.sent,
                pose_t,
                series.pose,
                manipulation=tr.manipulation,
            ),
            f"The slave's object-pose log of {_hand_words(results)} (pose.jsonl, "
            f"{format_value(motion['rate'], 0)} records/s) on glove time: the held object's "
            "displacement from its pose at grasp, measured in the simulation, against the "
            "task position the master sent. Rotations in deg, translations and the trigger "
            "in mm.",
        )
    rows = []
    for dof in motion["tracking"]:
        k, u = f"object_motion.tracking.{dof}", f"object_motion.unintended.{dof}"
        unit = motion["tracking"][dof]["unit"]
        has = dof in motion["unintended"]
        rows.append(
            [
                f"{dof} ({unit})",
                page.cell(f"{k}.error.rms", 2),
                page.cell(f"{k}.error.p95", 2),
                page.cell(f"{k}.physics.p95", 2),
                page.cell(f"{u}.commanded", 2) if has else _EMPTY,
                page.cell(f"{u}.rotation_deg", 3) if has else _EMPTY,
                page.cell(f"{u}.translation_mm", 3) if has else _EMPTY,
            ]
        )
    page.table(
        [
            "manipulation (unit)",
            "tracking error RMS",
            "tracking error p95",
            "of it after the controller's target (p95)",
            "commanded DoF's range",
            "unintended rotation, max (deg)",
            "unintended translation, max (mm)",
        ],
        rows,
    )
    page.para(
        "Tracking error: |object pose − commanded| in the commanded DoF over the records "
        "with the object held in that manipulation; most of it is the commanded speed limit "
        "and the latency below, the part after the controller's target is the simulated "
        "grasp's give. Unintended motion: the largest distance of each other DoF from its "
        "value when the manipulation began (the physical counterpart of the command's "
        "drift in the table above)."
    )
    lat = motion.get("latency")
    if not lat:
        return
    by_type = lat["by_type"]
    if by_type["all"]["moved"]:
        page.figure(
            plot_latency_stages(
                out / "latency.png", by_type, goal_ms=lat["goal_p95_ms"], stages=lat["stages"]
            ),
            "Where the time goes from a stroke's onset in the glove stream to the object's "
            "first motion, per manipulation type.",
        )
    else:
        page.para("No stroke of this run moved the object: there is no latency to show.")
    from .motion_figures import STAGE_LABELS

    rows = []
    for dof in by_type:
        k = f"object_motion.latency.by_type.{dof}"
        rows.append(
            [
                dof,
                page.cell(f"{k}.strokes"),
                page.cell(f"{k}.moved"),
                page.cell(f"{k}.total_ms.p50", 0),
                page.cell(f"{k}.total_ms.p95", 0),
                *[page.cell(f"{k}.stages_p50_ms.{st}", 0) for st in lat["stages"]],
            ]
        )
    page.table(
        [
            "type",
            "strokes",
            "moved the object",
            "total p50 (ms)",
            "total p95 (ms)",
            *[f"{STAGE_LABELS.get(st, st)} p50 (ms)" for st in lat["stages"]],
        ],
        rows,
    )
    worst = by_type.get("all", {}).get("total_ms", {}).get("p95")
    verdict = (
        ""
        if worst is None
        else f" Over all strokes p95 is {worst:.0f} ms: "
        + ("within" if worst <= lat["goal_p95_ms"] else "over")
        + f" the goal of {lat['goal_p95_ms']:g} ms."
    )
    page.para(
        "Onset: the first frame of the operator's stroke on which the joint its DoF is "
        f"measured on has moved {lat['onset_counts']:g} raw counts. First motion: the "
        f"object {lat['motion_threshold']:g} deg or mm from where it was when the command "
        "reached the slave. One time base, glove time: the glove side in frames; from a "
        "byte's send on, the slave's clock (the same monotonic clock as the master's) "
        f"counts at its real length, so at {lat['speed']:g}× speed the slave side is what "
        "an operator at real time would wait. Stage medians do not add up to the total's "
        "median exactly. Strokes that did not move the object (not recognised, blocked, "
        "in the dead band) are counted apart." + verdict
    )
    behind = motion["sim_behind_s"]["p50"]
    if behind > _BEHIND_S:
        page.para(
            f"The slave's simulation ran {behind:.2f} s behind real time (median) in this run "
            f"and the slave received {results['link']['received']} of "
            f"{results['link']['sent']} datagrams: the machine was too busy for the slave to "
            "keep up. Strokes whose object motion came only after the next stroke began are "
            "not counted above, and the stages after the send include the slave's wait "
            "(handyman eval --hand-sessions N measures the latency without a link).",
            cls="differs",
        )
