"""The targets a user needs (issue 13) beside what ``handyman eval`` measured
(:func:`check_targets`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import evaluation as ev
from .claims import _pct
from .config import (
    ENTRY_TARGET_STEPS,
    HOLD_TARGET_S,
    ONSETS_TARGET_PER_MINUTE,
    PISTOL,
    SESSION_RECALL_TARGET,
    SPEED_TARGET_FRAMES,
    SPEED_TARGETS,
    speed_target_frames,
)

if TYPE_CHECKING:
    pass

# -- the targets a user needs (issue 13), beside what we measure --------------------------


def _target(
    tid: str, target: str, measured: str, met: bool | None, note: str = ""
) -> dict[str, Any]:
    verdict = "not run" if met is None else "met" if met else "not met"
    return {"id": tid, "target": target, "measured": measured, "verdict": verdict, "note": note}


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def check_targets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """What a user needs (issue 13's table), each with the fuzzy engine's measured value
    (the command algorithm's beside it) and ``met``, ``not met`` or ``not run``.

    Works on the ``results`` of :func:`run_experiments` plus ``config``. The note says
    when the subjects were not the held-out ones.
    """
    cfg = results["config"]
    engines = cfg["engines"]
    held = cfg.get("subject_set") == "held-out"
    where = (
        ""
        if held
        else (
            f"Scored on the {cfg.get('subject_set', 'given')} subjects, not held-out ones"
            + (f" ({cfg['subject_note']})" if cfg.get("subject_note") else "")
            + ": not evidence for operators nothing was tuned to."
        )
    )
    out: list[dict[str, Any]] = []
    if "fuzzy" not in engines:
        return out
    summary = results["manipulation"]["summary"]
    bands = ", ".join(
        f">= {r:.2f} at {lo:g}-{hi:g} counts/s on {f} frames"
        for (lo, hi, r), f in zip(SPEED_TARGETS, SPEED_TARGET_FRAMES, strict=True)
    )
    stated = ", ".join(f">= {r:.2f} at {lo:g}-{hi:g} counts/s" for lo, hi, r in SPEED_TARGETS)

    sweep = results.get("sweep")
    if sweep:

        def sweep_text(e: str, key: str) -> str:
            v = sweep[key][e]
            w = v["worst"]
            worst = (
                ""
                if w is None
                else f"; worst {w['type']} mode {w['mode']}, {w['amplitude']:g} counts at "
                f"{w['speed']:g} counts/s ({w['frames']} frames): out {_fmt(w['recall_out'])}, "
                f"back {_fmt(w['recall_back'])} (target {w['target']:.2f})"
            )
            return f"{e}: {v['below_target']} of {v['rows']} cells below target{worst}"

        ceilings = [
            c
            for row in sweep["by_speed"].values()
            for c, v in zip(row["fuzzy"]["ceiling"], sweep["speeds"], strict=True)
            if c is not None and speed_target_frames(v) == "visible"
        ]
        ceiling = (
            f" The glove shows {min(ceilings):.2f}-{max(ceilings):.2f} of the moving frames in "
            "the visible band's cells (its ceiling)."
            if ceilings
            else ""
        )
        out.append(
            _target(
                "speed-sweep",
                "Recall, each direction, every type and amplitude: "
                f"{bands} (visible: the glove's reading has left the stroke's start).",
                "; ".join(sweep_text(e, "verdict") for e in engines)
                + f" (sweep {sweep['preset']}).",
                sweep["verdict"]["fuzzy"]["below_target"] == 0,
                where,
            )
        )
        if "verdict_moving" in sweep:
            out.append(
                _target(
                    "speed-sweep-moving",
                    f"As issue 13 states it, on every moving frame: {stated}.",
                    "; ".join(sweep_text(e, "verdict_moving") for e in engines) + "." + ceiling,
                    sweep["verdict_moving"]["fuzzy"]["below_target"] == 0,
                    where,
                )
            )
    else:
        out.append(_target("speed-sweep", f"Recall: {bands}.", "not run", None))

    six = [(mode, m, cells[m]) for mode, cells in summary.items() if mode != PISTOL
           for m in cells]  # fmt: skip
    if six:
        perf = {e: sum(c[e]["trials_with_performing_drift"] for _, _, c in six) for e in engines}
        n = sum(c["fuzzy"]["trials"] for _, _, c in six)
        out.append(
            _target(
                "no-drift-while-performing",
                "No unintended DoF moves while a manipulation is performed, in every trial.",
                "; ".join(f"{e}: {perf[e]} of {n} trials" for e in engines) + ".",
                perf["fuzzy"] == 0,
                where,
            )
        )
    cells = [(mode, m, c) for mode, per in summary.items() for m, c in per.items()]
    if cells and "entry_offset_steps_max" in cells[0][2]["fuzzy"]:
        worst = {e: max(cells, key=lambda x: x[2][e]["entry_offset_steps_max"]) for e in engines}
        bad = [f"{m} mode {mode}" for mode, m, c in cells
               if c["fuzzy"]["entry_offset_steps_max"] > ENTRY_TARGET_STEPS]  # fmt: skip
        out.append(
            _target(
                "entry-offset",
                f"The move into the manipulation posture commands at most "
                f"{ENTRY_TARGET_STEPS:g} link quantizer step, every type.",
                "; ".join(
                    f"{e}: largest {worst[e][2][e]['entry_offset_steps_max']:g} steps "
                    f"({worst[e][1]} mode {worst[e][0]})"
                    for e in engines
                )
                + (f"; fuzzy over the limit: {', '.join(bad)}." if bad else "."),
                not bad,
                where,
            )
        )
        follow_bad = [
            f"{m} mode {mode} ({_pct(c['fuzzy']['follow_fraction'] or 0.0)})"
            for mode, m, c in cells
            if m != "PG" and (c["fuzzy"]["follow_fraction"] or 0.0) < 1.0
        ]
        six_cells = [x for x in cells if x[1] != "PG"]
        if six_cells:
            out.append(
                _target(
                    "follow",
                    f"Every stroke, both directions, followed: commanded change >= "
                    f"{_pct(ev.FOLLOW_TARGET)} of gain × the measured joint's change "
                    "(six-DoF types).",
                    "; ".join(
                        f"{e}: strokes followed "
                        + _pct(
                            float(
                                np.mean([c[e]["follow_fraction"] or 0.0 for _, _, c in six_cells])
                            )
                        )
                        + " on average over the cells"
                        for e in engines
                    )
                    + (
                        f"; fuzzy short of every stroke: {', '.join(follow_bad)}."
                        if follow_bad
                        else "."
                    ),
                    not follow_bad,
                    where,
                )
            )
    pg = summary.get(PISTOL, {}).get("PG")
    if pg and "follow_fraction" in pg["fuzzy"]:

        def pg_text(e: str) -> str:
            c = pg[e]
            return (
                f"{e}: {_pct(c['follow_fraction'] or 0.0)} of strokes followed (pulls "
                f"{_pct(c['follow_fraction_out'] or 0.0)}, releases "
                f"{_pct(c['follow_fraction_back'] or 0.0)}), median follow "
                f"{_fmt(c['follow_median'])}, at the limit before the first pull in "
                f"{c['trials_saturated_before_first']} of {c['trials']} trials"
            )

        f = pg["fuzzy"]
        out.append(
            _target(
                "pg-follow",
                f"The trigger follows each pull and release (>= {_pct(ev.FOLLOW_TARGET)} of "
                "gain × the index finger's change) and is not at its limit before the first "
                "pull.",
                "; ".join(pg_text(e) for e in engines) + ".",
                f["follow_fraction"] == 1.0 and f["trials_saturated_before_first"] == 0,
                where,
            )
        )
    sessions = results.get("sessions")
    if sessions:

        def session_text(e: str) -> str:
            a = sessions["summary"][e]["all"]
            return (
                f"{e}: {a['reaching_all']} of {a['sessions']} sessions reach every "
                f"manipulation, pooled recall {_fmt(a.get('recall_visible'), 3)} on static "
                f"and visible frames ({_fmt(a['recall'], 3)} on static and every moving frame)"
            )

        a = sessions["summary"]["fuzzy"]["all"]
        judged = a.get("recall_visible")
        out.append(
            _target(
                "sessions",
                f"Mixed sessions in modes {', '.join(map(str, cfg['modes']))}: every session "
                f"reaches every manipulation of its mode; recall over static frames and the "
                f"moving frames the glove shows >= {SESSION_RECALL_TARGET:.2f} (issue 13 asks "
                "it over every moving frame: see the speed sweep's ceiling).",
                "; ".join(session_text(e) for e in engines) + ".",
                a["reaching_all"] == a["sessions"]
                and judged is not None
                and judged >= SESSION_RECALL_TARGET,
                where,
            )
        )
    everyday = results.get("everyday") or {}
    target_text = (
        f"Everyday movement: <= {ONSETS_TARGET_PER_MINUTE:g} false manipulation onsets per "
        f"minute over >= 20 minutes, no state held > {HOLD_TARGET_S:g} s with nothing "
        "recognised."
    )
    if "summary" in everyday:

        def everyday_text(e: str) -> str:
            x = everyday["summary"][e]
            return (
                f"{e}: {x['onsets']} onsets ({x['per_minute']:.2f}/min), longest hold "
                f"{x['longest_hold_s']:.1f} s"
            )

        x = everyday["summary"]["fuzzy"]
        out.append(
            _target(
                "everyday",
                target_text,
                f"{everyday['minutes']:.1f} min of {everyday['scenario']!r}: "
                + "; ".join(everyday_text(e) for e in engines)
                + ".",
                x["per_minute"] <= ONSETS_TARGET_PER_MINUTE
                and x["longest_hold_s"] <= HOLD_TARGET_S
                and everyday["minutes"] >= 20.0,
                " ".join(
                    p
                    for p in (
                        where,
                        ""
                        if everyday["minutes"] >= 20.0
                        else f"Only {everyday['minutes']:.1f} min were run: not met by rule.",
                    )
                    if p
                ),
            )
        )
    else:
        out.append(_target("everyday", target_text, everyday.get("skipped", "not run"), None))
    for item in results.get("ninapro", []):
        f = item["fuzzy"]
        out.append(
            _target(
                "ninapro",
                f"A real CyberGlove recording of everyday movement: <= "
                f"{ONSETS_TARGET_PER_MINUTE:g} false manipulation onsets per minute, no state "
                f"held > {HOLD_TARGET_S:g} s with nothing recognised.",
                f"{Path(item['file']).name} ({item['seconds'] / 60:.1f} min): "
                + "; ".join(
                    f"{e}: {item[e]['onsets']['onsets']} onsets "
                    f"({item[e]['onsets']['per_minute']:.2f}/min), longest hold "
                    f"{item[e]['longest_hold']['seconds']:.1f} s"
                    for e in engines
                )
                + ".",
                f["onsets"]["per_minute"] <= ONSETS_TARGET_PER_MINUTE
                and f["longest_hold"]["seconds"] <= HOLD_TARGET_S,
            )
        )
    return out
