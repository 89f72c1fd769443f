"""The coach in words: a gesture described, an advice rendered as fixed-width text."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ...core.features import ANGLE_INPUTS
from .advice import JOINT_WORDS, GestureAdvice
from .sets import _support

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary


def _labels_range(library: GestureLibrary, joint: str, labels: Sequence[str]) -> str:
    sets = {mf.name: mf for v in library.inputs if v.name == joint for mf in v.mfs}
    spans = sorted(_support(sets[lbl]) for lbl in labels)
    merged: list[list[float]] = []
    for lo, hi in spans:
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return ", ".join(f"{lo:.0f}–{hi:.0f}" for lo, hi in merged)


def describe_gesture(library: GestureLibrary, name: str) -> list[str]:
    """The gesture in words: a title line, then its posture (joint: labels and their
    range in counts) and, for a manipulation, its motion."""
    g = library.gesture(name)
    title = f"{name} ({g.kind}{', drives ' + g.motion.dof if g.motion else ''})"
    lines = [f"{title}: {g.description}" if g.description else title]
    posture = [
        f"{j} {'|'.join(g.posture[j])} ({_labels_range(library, j, g.posture[j])})"
        for j in ANGLE_INPUTS
        if j in g.posture
    ]
    if posture:
        lines.append("  posture: " + ", ".join(posture) + "; other joints free")
    if g.motion is not None:
        m = g.motion
        ref = m.rates[0]
        rate_var = library.inputs[len(ANGLE_INPUTS)]
        feet = [abs(v) for mf in rate_var.mfs for v in _support(mf)]
        parts = [f"{ref} ({JOINT_WORDS.get(ref, ref)})"] + [
            f"{j} ({JOINT_WORDS.get(j, j)}) "
            + ("the same way" if m.direction(j) == m.direction(ref) else "the opposite way")
            for j in m.rates[1:]
        ]
        lines.append(
            f"  motion: move {', '.join(parts)}, either direction, "
            f"{min(feet):g}–{max(feet):g} counts/s"
        )
        others = [j for j, _ in m.joints if j not in m.rates]
        if others:
            lines.append(f"  (also moving, not tested: {', '.join(others)})")
    return lines


def render(advice: GestureAdvice, *, t: float | None = None) -> str:
    """Fixed-width text of one advice (no colour): the header, one line per posture joint
    and tested rate, the closest rule and the confusable gestures."""
    a = advice
    head = f"target {a.target}"
    if a.state is not None:
        head += f" in {a.state}" + ("" if a.admissible else " (not admissible there!)")
    if t is not None:
        head += f"   t {t:7.2f} s"
    verdict = "YES" if a.achieved else "no"
    lines = [
        head,
        f"recognised: {a.recognised or 'none'}   target reached: {verdict}   "
        f"closeness {a.strength:.2f}   posture {a.posture:.2f}",
        f"{'input':<8}{'now':>6}  {'needs':<7}{'range':<10}{'µ':>5}  hint",
    ]
    for j in a.joints:
        rng = f"{j.support[0]:.0f}–{j.support[1]:.0f}"
        lines.append(
            f"{j.joint:<8}{j.value:>6.0f}  {j.label:<7}{rng:<10}{j.membership:>5.2f}  {j.hint()}"
        )
    for r in a.rates:
        need = "still" if r.sign == 0 else ("raise" if r.sign > 0 else "lower")
        rng = f"{r.low:g}–{r.high:g}/s"
        lines.append(
            f"{'D_' + r.joint:<8}{r.rate:>6.0f}  {need:<7}{rng:<10}{r.membership:>5.2f}  {r.hint()}"
        )
    rule = a.rule
    lines.append(
        f"rules: {a.rules_fired} of {a.rules_total} fire; closest #{rule.number} at "
        f"{rule.strength:.2f}, limited by {rule.limiting} ({rule.limiting_degree:.2f})"
    )
    if a.firing:
        others = ", ".join(f"{n} {s:.2f}" for n, s in a.firing.items())
        lines.append(f"also firing: {others}")
    else:
        lines.append("also firing: none")
    return "\n".join(lines)
