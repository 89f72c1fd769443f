"""The thesis's claims beside what ``handyman eval`` measured (:func:`compare_with_thesis`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .config import ENTRY_TARGET_STEPS, FOLLOW_SHARE_GATE, PISTOL, SIX_DOF

if TYPE_CHECKING:
    pass

# -- the thesis's claims, beside what we measure -----------------------------------------


def _claim(cid: str, thesis: str, measured: str, verdict: str, note: str) -> dict[str, str]:
    return {"id": cid, "thesis": thesis, "measured": measured, "verdict": verdict, "note": note}


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def compare_with_thesis(results: dict[str, Any]) -> list[dict[str, str]]:
    """The thesis's chapter 4 claims, each with our measured numbers, a verdict
    (``agrees``, ``partly`` or ``differs``, decided by the numbers) and a plain note on
    where and why we differ.

    Works on the ``results`` of :func:`run_experiments` plus ``config``; claims whose data
    were not run (no six-DoF mode, no pistol grip, one engine only) are left out.
    """
    summary = results["manipulation"]["summary"]
    claims: list[dict[str, str]] = []
    if not {"fuzzy", "command"} <= set(results["config"]["engines"]):
        return claims
    mode = "3" if "3" in summary else next((m for m in summary if m != PISTOL), None)
    if mode is not None:
        claims += _six_dof_claims(summary[mode], mode)
    if PISTOL in summary and "PG" in summary[PISTOL]:
        claims.append(_pistol_claim(summary[PISTOL]["PG"]))
    modes = [m for m in summary if m != PISTOL]
    if len(modes) > 1:
        per = {
            m: (
                sum(summary[m][t]["fuzzy"]["trials_with_performing_drift"] for t in summary[m]),
                sum(summary[m][t]["fuzzy"]["trials"] for t in summary[m]),
                float(np.mean([summary[m][t]["fuzzy"]["reach"] for t in summary[m]])),
            )
            for m in modes
        }
        same = len({d == 0 for d, _, _ in per.values()}) == 1
        reaches = [r for _, _, r in per.values()]
        claims.append(
            _claim(
                "same-gestures-all-modes",
                "The same six gestures serve two-, three- and five-finger modes with the "
                "same result.",
                "Fuzzy: "
                + "; ".join(
                    f"mode {m}: {d} of {n} trials drift while performing, reach {_pct(r)}"
                    for m, (d, n, r) in per.items()
                )
                + ".",
                "agrees" if same and max(reaches) - min(reaches) <= 0.1 else "partly",
                "Two-finger mode has no ZR (thesis 2.1), so it runs five types; the "
                "virtual operator performs the same postures in every mode.",
            )
        )
    link = results.get("link")
    if link:
        ours, raw = link["one_byte"], link["raw_sensors_8bit"]
        claims.append(
            _claim(
                "link-bandwidth",
                "The link needs about 8 kbit/s (thesis 2.1).",
                f"One byte per frame: {ours['payload_bps']:.0f} bit/s payload, "
                f"{ours['wire_bps']:.0f} bit/s with IPv4/UDP headers; streaming the "
                f"{raw['payload_bytes']} raw sensors would take {raw['wire_bps']:.0f} bit/s.",
                "partly",
                "Our payload is below 8 kbit/s and our wire rate above it: with one byte per "
                "datagram the 28 header bytes dominate (docs/thesis-notes.md, Bandwidth).",
            )
        )
    return [_gate(c, results) for c in claims]


#: Which features each claim rests on (:func:`_broken`): a claim is never "agrees" while
#: one of them does not work, whatever its own numbers say.
_CLAIM_FEATURES: dict[str, tuple[str, ...]] = {
    "fuzzy-no-drift": ("recall",),
    "jitter-at-start": ("entry",),
    "range-of-motion": ("follow",),
    "pistol-grip": ("pg",),
    "same-gestures-all-modes": ("follow", "recall"),
}


def _broken(results: dict[str, Any], feature: str) -> tuple[list[str], bool]:
    """What does not work of ``feature`` with the fuzzy engine (plain phrases), and
    whether it fails outright (nothing followed, a limit reached before the first
    stroke)."""
    summary = results["manipulation"]["summary"]
    six = [(mode, m, cells[m]["fuzzy"]) for mode, cells in summary.items() if mode != PISTOL
           for m in cells if "fuzzy" in cells[m]]  # fmt: skip
    out: list[str] = []
    severe = False
    if feature == "follow":
        for mode, m, c in six:
            f = c.get("follow_fraction")
            if f is not None and f < FOLLOW_SHARE_GATE:
                out.append(f"{m} mode {mode} follows {_pct(f)} of strokes")
                severe = severe or f == 0.0
            if c.get("trials_saturated_before_first"):
                # its reach is the limit it entered at, not strokes followed
                out.append(
                    f"{m} mode {mode} sits at its limit before the first stroke in "
                    f"{c['trials_saturated_before_first']} of {c['trials']} trials"
                )
    elif feature == "entry":
        for mode, m, c in six:
            if c.get("entry_offset_steps_max", 0.0) > ENTRY_TARGET_STEPS:
                out.append(f"{m} mode {mode} enters {c['entry_offset_steps_max']:g} steps off")
    elif feature == "recall":
        sweep = results.get("sweep")
        if sweep and sweep["verdict"]["fuzzy"]["below_target"]:
            v = sweep["verdict"]["fuzzy"]
            w = v["worst"]
            out.append(
                f"{v['below_target']} of {v['rows']} speed-sweep cells miss their recall "
                f"target (worst {w['type']} at {w['speed']:g} counts/s)"
            )
    elif feature == "pg":
        pg = summary.get(PISTOL, {}).get("PG", {}).get("fuzzy")
        if pg is not None and "follow_fraction" in pg:
            f = pg["follow_fraction"]
            if f is None or f < FOLLOW_SHARE_GATE:
                out.append(f"the trigger follows {_pct(f or 0.0)} of pulls and releases")
                severe = severe or not f
            if pg["trials_saturated_before_first"]:
                out.append(
                    f"it sits at its limit before the first pull in "
                    f"{pg['trials_saturated_before_first']} of {pg['trials']} trials"
                )
                severe = True
    return out, severe


def _gate(claim: dict[str, str], results: dict[str, Any]) -> dict[str, str]:
    """Cap ``claim``'s verdict while a feature it rests on does not work."""
    reasons: list[str] = []
    severe = False
    for feature in _CLAIM_FEATURES.get(claim["id"], ()):
        r, s = _broken(results, feature)
        reasons += r
        severe = severe or s
    if not reasons:
        return claim
    verdict = claim["verdict"]
    if severe:
        verdict = "differs"
    elif verdict == "agrees":
        verdict = "partly"
    head = f"Not '{claim['verdict']}'" if verdict != claim["verdict"] else "What does not work"
    note = f"{head}: " + "; ".join(reasons) + "."
    return {**claim, "verdict": verdict, "note": (note + " " + claim["note"]).strip()}


def _six_dof_claims(cells: dict[str, Any], mode: str) -> list[dict[str, str]]:
    types = [m for m in SIX_DOF if m in cells]
    fz = {m: cells[m]["fuzzy"] for m in types}
    cm = {m: cells[m]["command"] for m in types}

    def total(side: dict[str, Any], key: str) -> int:
        return int(sum(c[key] for c in side.values()))

    def avg(side: dict[str, Any], key: str) -> float:
        return float(np.mean([c[key] for c in side.values()]))

    n = total(fz, "trials")
    out = []
    any_f, perf_f = total(fz, "trials_with_drift"), total(fz, "trials_with_performing_drift")
    enter_f, leave_f = (
        total(fz, "trials_with_entering_drift"),
        total(fz, "trials_with_leaving_drift"),
    )
    peak_f = max(c["drift_peak_max"] for c in fz.values())
    out.append(
        _claim(
            "fuzzy-no-drift",
            "Fuzzy recognition: manipulating one DoF moves no other DoF (Figs. 4.1, 4.3; the "
            "other types 'show similar patterns').",
            f"Mode {mode}, {', '.join(types)}: an unintended DoF moved in {any_f} of {n} "
            f"trials: {perf_f} while the manipulation was performed, {enter_f} while the hand "
            f"moved into its posture, {leave_f} while it moved out; peak {peak_f:g} deg/mm.",
            "agrees" if any_f == 0 else "partly" if perf_f == 0 else "differs",
            ""
            if any_f == 0
            else "Between postures the fingers pass through another manipulation's posture, "
            "and the master, already holding the object, accepts that manipulation for a "
            "few frames; the offset then holds (Appendix C). The thesis's figures show the "
            "manipulation itself, where we measure none.",
        )
    )
    any_c, perf_c = total(cm, "trials_with_drift"), total(cm, "trials_with_performing_drift")
    enter_c, leave_c = (
        total(cm, "trials_with_entering_drift"),
        total(cm, "trials_with_leaving_drift"),
    )
    urec_c, urec_f = avg(cm, "unintended_recognition"), avg(fz, "unintended_recognition")
    out.append(
        _claim(
            "command-drift",
            "Command algorithm: manipulating one DoF drifts the other DoFs' commands "
            "(Figs. 4.2, 4.4).",
            f"Mode {mode}: an unintended DoF moved in {any_c} of {n} trials ({perf_c} while "
            f"performing, {enter_c} entering, {leave_c} leaving the posture), mean travel "
            f"{avg(cm, 'drift_total_sum'):.1f} deg/mm per trial, peak "
            f"{max(c['drift_peak_max'] for c in cm.values()):g}. While performing it "
            f"recognised another type on {100 * urec_c:.2f} % of frames (fuzzy "
            f"{100 * urec_f:.2f} %).",
            "agrees" if any_c >= n / 2 else "partly" if any_c else "differs",
            "The rate-only patterns read the fingers moving between postures as a "
            "manipulation, so most drift arises there. While a manipulation is performed "
            "they still switch type now and then, but the displacement processor measures "
            "each type from the frame its run starts (docs/thesis-notes.md), so a false type "
            "lasting a frame or two commands almost nothing: the thesis's drift shows here "
            "mostly as recognition, less as motion.",
        )
    )
    onset, later = avg(fz, "flicker_onset"), avg(fz, "flicker_later")
    offset = avg(fz, "onset_offset")
    with_offset = [m for m in types if fz[m]["onset_offset_max"] > 0]
    verdict = (
        "agrees" if onset > 1.5 * later else "partly" if onset > later or with_offset else "differs"
    )
    out.append(
        _claim(
            "jitter-at-start",
            "Fuzzy recognition jitters while the manipulation starts, then manipulates "
            "finely (Fig. 4.3); jitter was 'very low' overall.",
            f"Mode {mode}, fuzzy: the intended gesture drops out {onset:.2f}/s in the first "
            f"stroke and {later:.2f}/s in later ones; the command reverses "
            f"{avg(fz, 'jitter'):.2f}/s during steady motion "
            f"({avg(fz, 'jitter_unquantized'):.2f}/s before the link's quantizer). Before the "
            f"first stroke the intended DoF is already commanded by {offset:.1f} deg/mm on "
            f"average ({', '.join(with_offset) if with_offset else 'no type'}).",
            verdict,
            (
                "What starts badly here is not shaking but the entry: the move from the grasp "
                "into the manipulation posture moves the measuring joint and is recognised as "
                "the manipulation, so the command starts from an offset. "
                if with_offset
                else ""
            )
            + "Dropouts only pause the command (offsets hold), and the dead band and the "
            "quantizer's hysteresis remove reversals.",
        )
    )
    sd_f = [fz[m]["stroke_sd"] for m in types if fz[m]["stroke_sd"] is not None]
    sd_c = [cm[m]["stroke_sd"] for m in types if cm[m]["stroke_sd"] is not None]
    if sd_f and sd_c:
        f_sd, c_sd = float(np.mean(sd_f)), float(np.mean(sd_c))
        out.append(
            _claim(
                "command-repeatability",
                "The command algorithm had very good repeatability.",
                f"Mode {mode}: stroke-to-stroke SD of the peak command {c_sd:.2f} (command) "
                f"vs {f_sd:.2f} (fuzzy) deg/mm.",
                "agrees" if c_sd <= f_sd else "partly",
                ""
                if c_sd <= f_sd
                else (
                    "Both repeat within about one quantization step (2 deg, 1 mm). "
                    if max(c_sd, f_sd) <= 2.0
                    else ""
                )
                + "The command algorithm's false type switches restart the measuring "
                "baseline mid-stroke, which spreads its peaks.",
            )
        )
    reach_f, reach_c = avg(fz, "reach"), avg(cm, "reach")
    better = [m for m in types if fz[m]["reach"] > cm[m]["reach"] + 0.02]
    worse = [m for m in types if fz[m]["reach"] < cm[m]["reach"] - 0.02]
    offset_worse = [m for m in worse if fz[m]["onset_offset_max"] > 0]
    out.append(
        _claim(
            "range-of-motion",
            "The range of motion reached was better than with the original work; full range "
            "is not always achieved.",
            f"Mode {mode}: mean stroke peak {_pct(reach_f)} of the DoF's limit (fuzzy) vs "
            f"{_pct(reach_c)} (command); fuzzy better on {', '.join(better) or 'none'}, "
            f"worse on {', '.join(worse) or 'none'}.",
            "agrees"
            if reach_f > reach_c + 0.02
            else "differs"
            if reach_f < reach_c - 0.02
            else "partly",
            (
                f"Of the types where fuzzy falls short, {', '.join(offset_worse)} "
                f"{'starts' if len(offset_worse) == 1 else 'start'} from the entry offset "
                "(previous row), on the wrong side of zero. "
                if offset_worse
                else ""
            )
            + "Where the command algorithm falls short, its false type switches restart a "
            "stroke's measurement. The scenarios' 30-count strokes are sized to the link's "
            "range; the subject's glove gain and the 2-count dead band decide how close a "
            "clean stroke comes to the limit.",
        )
    )
    return out


def _pistol_claim(pg: dict[str, Any]) -> dict[str, str]:
    f, c = pg["fuzzy"], pg["command"]
    drift_free = f["trials_with_drift"] == 0 and c["trials_with_drift"] == 0
    command_better = c["follow"] > f["follow"] + 0.02 or (
        f["jitter"] + f["flicker"] > c["jitter"] + c["flicker"]
    )
    return _claim(
        "pistol-grip",
        "Pistol grip: no drift with either recogniser; the fuzzy one jitters and needs "
        "proper joint angles on entry; the command algorithm neither drifts nor jitters and "
        "is superior (Figs. 4.5, 4.6).",
        f"Drift in {f['trials_with_drift']} (fuzzy) and {c['trials_with_drift']} (command) "
        f"of {f['trials']} trials. Reversals {f['jitter']:.2f}/s vs {c['jitter']:.2f}/s, "
        f"dropouts {f['flicker']:.2f}/s vs {c['flicker']:.2f}/s. Trigger commanded before "
        f"the first pull: {f['onset_offset']:.1f} vs {c['onset_offset']:.1f} mm; the trigger "
        f"followed each pull by {_pct(f['follow'])} vs {_pct(c['follow'])} of its travel.",
        "agrees" if drift_free and command_better else "partly" if drift_free else "differs",
        "The master admits only PG in the pistol-grip states, so no other DoF can move "
        "there: no drift by construction. "
        + (
            "Our fuzzy PG does not shake; its problem is the entry the thesis warns about: "
            "the index finger flexing from the pistol grasp into the PG posture is recognised "
            "as a pull, so the trigger is already commanded before the first stroke and the "
            "pulls, which start from there, hardly move it."
            if f["onset_offset"] > 0 and f["follow"] < c["follow"]
            else ""
        ),
    )
