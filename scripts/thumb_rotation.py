"""allegro16: what commanding the thumb's palm rotation would buy, measured kinematically.

Run: ``python scripts/thumb_rotation.py [--values 0.9 1.0 1.1 1.2 1.3 1.396]`` (no MuJoCo).

The hand file holds ``thumb_rotation`` (Allegro joint 12, range 0.263-1.396 rad) at 1.2
rad; the controller's fingers are three-joint chains, so the rotation only moves the
thumb's base frame. For each value this rebuilds the thumb's base frame from the published
numbers (``scripts/allegro16_files.py``, ``frames``), puts it into the shipped hand file's
text and measures the controller's range of motion per mode and DoF without physics
(:func:`handyman.core.hand.reach.range_of_motion`, as ``handyman hand check``), with the
shipped grasps. A value at which a mode's grasp cannot close is reported as such.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
from pathlib import Path

import numpy as np

from handyman.core.hand.reach import range_of_motion
from handyman.core.hand.spec import loads_hand
from handyman.core.vocabulary import Dof
from handyman.edges.hands import load_hand
from handyman.errors import HandFileError

HERE = Path(__file__).resolve().parent
TOP = (30.0, 15.0)  # the link's range: deg, mm


def _files_module():
    spec = importlib.util.spec_from_file_location("allegro16_files", HERE / "allegro16_files.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def hand_text(text: str, value: float, files) -> str:
    """The shipped hand file's text with the thumb's rotation at ``value`` (rad)."""
    origin, rot = files.frames(value)["thumb"]
    pos = ", ".join(f"{x:.9g}" for x in origin)
    rpy = ", ".join(f"{x:.9g}" for x in files.rpy(rot))
    head, sep, tail = text.partition('name = "thumb"')
    tail = re.sub(r"base_pos = \[[^\]]*\]", f"base_pos = [{pos}]", tail, count=1)
    tail = re.sub(r"base_rpy = \[[^\]]*\]", f"base_rpy = [{rpy}]", tail, count=1)
    head = re.sub(r"thumb_rotation = [0-9.]+", f"thumb_rotation = {value:g}", head, count=1)
    return head + sep + tail


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", type=float, nargs="+", default=[0.9, 1.0, 1.1, 1.2, 1.3, 1.396])
    args = parser.parse_args()
    files = _files_module()
    shipped = load_hand("allegro16")
    text = Path(shipped.source).read_text(encoding="utf-8")
    same = loads_hand(hand_text(text, 1.2, files), source=shipped.source)
    # The rebuilt frame at the shipped value is the shipped one: the substitution is right.
    np.testing.assert_allclose(same.base_pos, shipped.base_pos, atol=1e-8)
    np.testing.assert_allclose(same.base_rpy, shipped.base_rpy, atol=1e-8)
    for value in args.values:
        hand = loads_hand(hand_text(text, value, files), source=shipped.source)
        print(f"thumb_rotation = {value:g} rad")
        for mode in shipped.grasps:
            try:
                rows = range_of_motion(hand, top=TOP, modes=(mode,))[mode]
            except HandFileError:
                print(f"  mode {mode.value:<6} the grasp cannot close")
                continue
            cells, shares = [], []
            for dof, reach in rows.items():
                span = TOP[0] if dof.rotational else TOP[1]
                full = span if dof is Dof.PG else 2 * span
                if dof is Dof.PG:
                    full = hand.objects[hand.grasps[mode].object].trigger_travel * 1e3
                shares.append((reach.high - reach.low) / full)
                cells.append(f"{dof.value} {reach.low:+.1f}..{reach.high:+.1f}")
            print(f"  mode {mode.value:<6} mean share {np.mean(shares):4.0%}  " + "  ".join(cells))


if __name__ == "__main__":
    main()
