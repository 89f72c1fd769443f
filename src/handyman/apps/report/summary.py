"""``summary.md``: the eval's main tables as Markdown, numbers formatted as on the page."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .page import _subject_phrase, format_value

__all__ = ["markdown_summary"]


def markdown_summary(results: Mapping[str, Any]) -> str:
    """The eval's main tables as Markdown (``summary.md`` in the report folder, and what
    ``docs/results.md`` shows), numbers formatted as on the page."""
    f = format_value
    cfg = results["config"]
    lines = [
        f"Measured with `{results['provenance']['command']}` "
        f"({results['provenance']['created']}, {results['elapsed_s']:.0f} s) on the "
        f"{_subject_phrase(cfg)}.",
        "",
    ]
    if cfg.get("subject_note"):
        lines += [f"**Note:** {cfg['subject_note']}.", ""]
    if results.get("targets"):
        lines += ["| # | target | measured here | verdict |", "|---|---|---|---|"]
        for i, t in enumerate(results["targets"], start=1):
            lines.append(f"| {i} | {t['target']} | {t['measured']} | {t['verdict']} |")
        lines.append("")
    lines += ["| # | thesis | measured here | verdict |", "|---|---|---|---|"]
    for i, c in enumerate(results["claims"], start=1):
        lines.append(f"| {i} | {c['thesis']} | {c['measured']} | {c['verdict']} |")
    summary = results["manipulation"]["summary"]
    cols = [
        ("trials_with_drift", 0),
        ("trials_with_performing_drift", 0),
        ("drift_total_sum", 1),
        ("drift_peak_max", 1),
        ("unintended_recognition", 4),
        ("jitter", 2),
        ("flicker_onset", 2),
        ("flicker_later", 2),
        ("onset_offset", 1),
        ("reach", 2),
        ("follow", 2),
        ("stroke_sd", 2),
    ]
    head = [
        "mode",
        "type",
        "engine",
        "trials",
        "drift trials",
        "while performing",
        "travel",
        "peak",
        "other type recognised",
        "jitter /s",
        "dropouts /s first stroke",
        "later",
        "entry offset",
        "reach",
        "follow",
        "stroke SD",
    ]
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for mode, per_type in summary.items():
        for m, per in per_type.items():
            for e, cell in per.items():
                vals = [f(cell[k], d) for k, d in cols]
                lines.append(
                    f"| {mode} | {m} | {e} | {cell['trials']} | " + " | ".join(vals) + " |"
                )
    lines += _markdown_truth(results)
    rec = results.get("recognition")
    if rec:
        lines += ["", "| engine | frames counted | accuracy |", "|---|---|---|"]
        for e, r in rec["engines"].items():
            lines.append(f"| {e} | {r['frames']} | {f(r['accuracy'], 3)} |")
    link = results["link"]
    lines += ["", "| stream | payload bit/s | wire bit/s |", "|---|---|---|"]
    for label, k in (
        ("one byte per frame", "one_byte"),
        ("22 raw sensors", "raw_sensors_8bit"),
        ("22 float32 angles", "float32_angles"),
    ):
        lines.append(f"| {label} | {f(link[k]['payload_bps'], 0)} | {f(link[k]['wire_bps'], 0)} |")
    lines += ["", "| engine | latency p50 (µs) | p99 (µs) | max (µs) |", "|---|---|---|---|"]
    for e, lat in results["latency"].items():
        lines.append(
            f"| {e} | {f(lat['p50_us'], 1)} | {f(lat['p99_us'], 1)} | {f(lat['max_us'], 1)} |"
        )
    for item in results["ninapro"]:
        lines.append("")
        lines.append(
            f"NinaPro `{Path(item['file']).name}` ({f(item['seconds'], 1)} s): "
            + "; ".join(
                f"{e}: {item[e]['total']} commands ({f(item[e]['per_minute']['total'], 2)}/min)"
                + (
                    f", {item[e]['onsets']['onsets']} false manipulation onsets "
                    f"({f(item[e]['onsets']['per_minute'], 2)}/min), longest unrecognised "
                    f"hold {f(item[e]['longest_hold']['seconds'], 1)} s"
                    if "onsets" in item[e]
                    else ""
                )
                for e in results["config"]["engines"]
            )
        )
    return "\n".join(lines) + "\n"


def _markdown_truth(results: Mapping[str, Any]) -> list[str]:
    """The sweep, following/entry, mixed-session and everyday tables as Markdown."""
    f = format_value
    engines = list(results["config"]["engines"])
    lines: list[str] = []
    sweep = results.get("sweep")
    if sweep:
        speeds = sweep["speeds"]
        lines += [
            "",
            f"Speed sweep ({sweep['preset']}; amplitudes "
            f"{', '.join(f'{a:g}' for a in sweep['amplitudes'])} counts; modes "
            f"{', '.join(sweep['modes'])}): recall on moving frames (worse direction in "
            "brackets) / on visible frames (worse direction) / the glove's ceiling, by mean "
            "stroke speed, counts/s.",
            "",
            "| type | engine | " + " | ".join(f"{v:g}" for v in speeds) + " |",
            "|---|---|" + "---|" * len(speeds),
        ]
        for m, per in sweep["by_speed"].items():
            for e in engines:
                c = per[e]
                vals = [
                    f"{f(r, 2)} ({f(w, 2)})"
                    for r, w in zip(c["recall"], c["recall_worse_direction"], strict=True)
                ]
                if "visible_recall" in c:
                    vals = [
                        f"{v} / {f(r, 2)} ({f(w, 2)}) / {f(k, 2)}"
                        for v, r, w, k in zip(
                            vals, c["visible_recall"], c["visible_worse_direction"],
                            c["ceiling"], strict=True,
                        )
                    ]  # fmt: skip
                lines.append(f"| {m} | {e} | " + " | ".join(vals) + " |")
    summary = results["manipulation"]["summary"]
    first = next(iter(next(iter(summary.values())).values()))
    if "follow_fraction" in first[engines[0]]:
        cols = [
            ("follow_fraction", 2),
            ("follow_fraction_out", 2),
            ("follow_fraction_back", 2),
            ("follow_median", 2),
            ("strokes_saturated", 0),
            ("trials_saturated_before_first", 0),
            ("entry_offset_steps_max", 1),
            ("moving_recall_out", 2),
            ("moving_recall_back", 2),
        ]
        lines += [
            "",
            "| mode | type | engine | strokes followed | out | back | median follow | "
            "saturated strokes | trials at the limit before the first stroke | "
            "entry offset (steps, largest) | recall on moving frames, out | back |",
            "|" + "---|" * 12,
        ]
        for mode, per_type in summary.items():
            for m, per in per_type.items():
                for e, cell in per.items():
                    vals = [f(cell[k], d) for k, d in cols]
                    lines.append(f"| {mode} | {m} | {e} | " + " | ".join(vals) + " |")
    sessions = results.get("sessions")
    if sessions:
        lines += [
            "",
            "| mode | engine | sessions | reaching every manipulation | pooled recall | "
            "pooled recall, visible frames |",
            "|---|---|---|---|---|---|",
        ]
        for e in engines:
            for mode, x in sessions["summary"][e].items():
                lines.append(
                    f"| {mode} | {e} | {x['sessions']} | {x['reaching_all']} | "
                    f"{f(x['recall'], 3)} | {f(x.get('recall_visible'), 3)} |"
                )
    everyday = results.get("everyday") or {}
    if "summary" in everyday:
        lines += [
            "",
            f"Everyday movement (`{everyday['scenario']}`, {f(everyday['minutes'], 1)} min):",
            "",
            "| engine | false onsets | per minute | longest unrecognised hold (s) |",
            "|---|---|---|---|",
        ]
        for e in engines:
            x = everyday["summary"][e]
            lines.append(
                f"| {e} | {x['onsets']} | {f(x['per_minute'], 2)} | {f(x['longest_hold_s'], 1)} |"
            )
    elif everyday:
        lines += ["", f"Everyday movement: not run ({everyday['skipped']})."]
    return lines
