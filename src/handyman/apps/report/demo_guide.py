"""The part of the demo report that explains the system to someone who has not read the
thesis: how to read the page (the scenario in words, the one time base) and the glossary
(gestures with their postures, DoFs, the master's state diagram).
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .page import Page

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary

__all__ = ["glossary", "glossary_section", "how_to_read_section"]

#: What each kind of gesture makes the master do.
_DOES = {
    "standby": "starts and restarts everything; from a grasp or manipulation it releases "
    "the object",
    "formation": "chooses the finger mode; the matching grasp may follow",
    "grasp": "the robot hand closes on the object in this mode",
    "manipulation": "moves the held object along one DoF while its joint moves",
}
#: The task DoFs in words.
_DOFS = {
    "XR": "rotation of the held object about the hand's x axis (roll)",
    "XT": "translation along the hand's x axis",
    "YR": "rotation about the y axis (pitch)",
    "YT": "translation along the y axis",
    "ZR": "rotation about the z axis (yaw)",
    "ZT": "translation along the z axis",
    "PG": "the pistol-grip tool's trigger travel",
}


def glossary(library: GestureLibrary) -> dict[str, Any]:
    """The words of the page: per gesture its kind, what the hand does and what the
    master does with it; per DoF what it moves and its unit (JSON-ready)."""
    from ...core.vocabulary import Dof

    return {
        "gestures": {
            n: {
                "kind": library.gesture(n).kind,
                "posture": library.gesture(n).description,
                "does": _DOES[library.gesture(n).kind],
            }
            for n in library.names
        },
        "dofs": {d.value: {"moves": _DOFS[d.value], "unit": d.unit} for d in Dof},
    }


def _scenario_words(results: Mapping[str, Any]) -> list[str]:
    """The scenario as list items: ``0.0–1.8 s: standby`` (between-posture spans left
    out)."""
    items = []
    for seg in results["scenario"]:
        if seg["label"] in ("transition", ""):
            continue
        kind = results["glossary"]["gestures"].get(seg["label"], {}).get("kind", "")
        what = {
            "standby": "opens the hand (standby)",
            "formation": f"shows the {seg['label']} formation",
            "grasp": f"makes the {seg['label']} grasp",
            "manipulation": f"performs {seg['label']} strokes",
        }.get(kind, seg["label"])
        items.append(f"{seg['from']:.1f}–{seg['to']:.1f} s: the operator {what}")
    return items


def how_to_read_section(page: Page) -> None:
    """What the operator did and how to read the page."""
    results = page.results
    page.heading("How to read this page", anchor="how-to-read")
    steps = "".join(f"<li>{html.escape(x)}</li>" for x in _scenario_words(results))
    page.raw(
        '<div class="howto"><p>The operator does a fixed sequence of hand postures (the '
        "scenario); each posture is a <em>gesture</em> of the glossary below. A "
        "<em>formation</em> picks how many fingers will hold the object, a <em>grasp</em> "
        "closes the robot hand on it, a <em>manipulation</em> gesture moves the held object "
        "along one degree of freedom (DoF) while one finger joint moves, and "
        "<em>standby</em> (the open hand) releases it and starts over. The master's state "
        "machine admits only some gestures in each state (the diagram below).</p>"
        "<p>What the operator did, in glove time:</p>"
        f"<ol>{steps}</ol>"
        "<p><strong>One time base:</strong> every time on this page (tables, captions, "
        "plots, the animation) is <em>glove time</em>, seconds since the glove's first "
        "frame. The slave runs on its own clock; its events are placed on glove time by "
        "the master's send times.</p>"
        "<p>Read, in order: the outcome (did the slave end where the master did), the "
        "animation (what the robot hand did), the table of intended against recognised "
        "against commanded (where it went wrong), then the details.</p></div>"
    )


def glossary_section(page: Page, figures: Mapping[str, str]) -> None:
    """The gestures, their postures (``figures["postures"]``), the DoFs and the state
    diagram (``figures["states"]``)."""
    page.heading("Glossary: gestures, DoFs and the master's states", anchor="glossary")
    rows = []
    for n in page.results["glossary"]["gestures"]:
        k = f"glossary.gestures.{n}"
        rows.append(
            [
                n,
                page.cell(f"{k}.kind"),
                page.cell(f"{k}.posture", cls="gloss"),
                page.cell(f"{k}.does", cls="gloss"),
            ]
        )
    page.table(["gesture", "kind", "the operator's hand", "what the master does"], rows)
    page.figure(
        figures["postures"],
        "Each gesture's prototype posture, the five fingers (T thumb, I index, M middle, R "
        "ring, P pinky) seen from the side, bending as the glove's joints do: a straight "
        "line is a straight finger. Drawn from the gesture library (flexion read off each "
        "joint's 5/45/90 degree labels); a manipulation is its posture plus the motion of "
        "one joint.",
    )
    rows = [
        [
            d,
            page.cell(f"glossary.dofs.{d}.moves", cls="gloss"),
            page.cell(f"glossary.dofs.{d}.unit"),
        ]
        for d in page.results["glossary"]["dofs"]
    ]
    page.table(["DoF", "what it moves", "unit"], rows)
    page.para(
        "The task position is the held object's displacement from where it was grasped, "
        "one value per DoF; rotations are in degrees, translations and the trigger in "
        "millimetres, and the two never share a plot axis on this page."
    )
    page.figure(
        figures["states"],
        "The master's task states, drawn from its transition table "
        "(handyman.core.master.machine.TRANSITIONS). A manipulation gesture in a "
        "manipulation state switches the type without leaving the state, and the grasp "
        "gesture there pauses; those keep the state and are not drawn.",
    )
