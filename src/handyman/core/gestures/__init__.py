"""The gesture library: gestures as data, the FIS generated from them, and a uniqueness proof.

A library is one TOML file (the shipped one is ``data/gestures/handyman.toml``). It defines
the 22 FIS inputs and their membership functions, the output variable, and every gesture:
name, output code, kind, the master states in which it is admissible, its posture (per
joint: the labels it accepts; a joint left out is don't care) and, for a manipulation, its
motion (the joints that move and their relative directions, the rates its rules test, the
task DoF it drives and the joint its displacement is measured on).

The package is pure: it takes the TOML text and gives frozen values and a
:class:`~handyman.core.fuzzy.FIS`, and computes overlaps from the membership functions.
Reading a file, or the shipped library, is :func:`handyman.edges.library.load_library`'s.
It does not evaluate frames (that is :mod:`handyman.core.recognizers.fuzzy`) and knows
nothing about the master state machine beyond the state names.

* :mod:`~handyman.core.gestures.model`: :class:`GestureLibrary`, :class:`Gesture`,
  :class:`Motion`, the names they use, the rules and the FIS;
* :mod:`~handyman.core.gestures.tomlfile`: :func:`loads_library` (text in, checked
  library out) and :func:`dumps_library` (library in, text out);
* :mod:`~handyman.core.gestures.uniqueness`: :func:`check_uniqueness` (``handyman
  gestures check``) and the exact set overlaps it rests on.

Invariants (checked when a library is loaded):

* the inputs are :data:`handyman.core.features.FEATURE_NAMES`, in that order, so a feature
  matrix from :func:`handyman.core.features.compute_features` is a FIS input matrix;
* every set is a ``trimf`` or ``trapmf`` (piecewise linear, so overlaps are exact);
* at most one rate set covers 0, the **still** set: it peaks at 0 and overlaps no other
  rate set, so "still" and "moving" never fire together; manipulation rules test only
  the moving sets (a still joint fires none of them, so a manipulation needs motion), and
  a gesture's ``still`` joints test the still set;
* every output code lies on the 101-point output grid and the output triangles do not
  overlap, so a lone firing set defuzzifies to exactly its code.
"""

from __future__ import annotations

from .model import (
    DOFS,
    KINDS,
    MASTER_STATES,
    MOTION_JOINTS,
    OUTPUT_POINTS,
    Gesture,
    GestureLibrary,
    Motion,
)
from .tomlfile import dumps_library, field_line, loads_library
from .uniqueness import (
    DEFAULT_THRESHOLD,
    OverlapReport,
    Witness,
    check_uniqueness,
    overlap_point,
    set_overlap,
    witness_frame,
)

__all__ = [
    "DEFAULT_THRESHOLD",
    "DOFS",
    "KINDS",
    "MASTER_STATES",
    "MOTION_JOINTS",
    "OUTPUT_POINTS",
    "Gesture",
    "GestureLibrary",
    "Motion",
    "OverlapReport",
    "Witness",
    "check_uniqueness",
    "dumps_library",
    "field_line",
    "loads_library",
    "overlap_point",
    "set_overlap",
    "witness_frame",
]
