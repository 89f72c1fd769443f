"""Write the shipped ``allegro16`` hand's MJCF (``hand.xml``) and the frames of its hand file.

The hand is built from primitives with the Allegro Hand v3's kinematics as the MuJoCo
Menagerie's ``wonik_allegro/right_hand.xml`` gives them (derived from Wonik's
``allegro_hand_ros`` URDF); ``src/handyman/data/hands/allegro16/README.md`` lists each
number and where it comes from. The finger base frames the hand file needs are computed
here from the same numbers (the thumb's at its fixed palm rotation) and printed as TOML.

The scene (``scene.xml``) is written from the hand file too: the rod and the pistol-grip
tool at the presenter's home, the trigger's face on the trigger finger's contact point.

Run: ``python scripts/allegro16_files.py`` (rewrites ``hand.xml`` and ``scene.xml``, prints
the frames).
"""

# ruff: noqa: E501  (the MJCF templates keep their lines as MuJoCo files do)

from __future__ import annotations

from pathlib import Path

import numpy as np

from handyman.core.hand.spec import HandSpec
from handyman.core.vocabulary import Mode
from handyman.edges.hands import load_hand, mjcf_path, scene_path

OUT = Path(__file__).resolve().parent.parent / "src/handyman/data/hands/allegro16"

# Menagerie wonik_allegro/right_hand.xml (commit 28ffb48), in the palm body's frame:
# fingers along +z, flexing towards +x, the first finger at +y.
FINGER_BODIES = {  # name: (ff_base pos, quat)
    "index": ((0.0, 0.0435, -0.001542), (0.999048, -0.0436194, 0.0, 0.0)),
    "middle": ((0.0, 0.0, 0.0007), (1.0, 0.0, 0.0, 0.0)),
    "ring": ((0.0, -0.0435, -0.001542), (0.999048, 0.0436194, 0.0, 0.0)),
}
KNUCKLE = 0.0164  # j0 → j1 along the finger (both axes meet on the finger's axis)
THUMB_BASE = ((-0.0182, 0.019333, -0.045987), (0.477714, -0.521334, -0.521334, -0.477714))
THUMB_PROXIMAL = (-0.027, 0.005, 0.0399)  # thj1's body in th_base
THUMB_KNUCKLE = 0.0177  # thj1 → thj2 along the thumb


def quat_matrix(q: tuple[float, ...]) -> np.ndarray:
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_angle(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def rpy(r: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw of ``r = Rz(yaw) Ry(pitch) Rx(roll)``."""
    pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    if abs(r[2, 0]) > 1.0 - 1e-12:  # the gimbal lock: the yaw is taken as 0
        roll = np.arctan2(-r[0, 1], r[1, 1]) if r[2, 0] > 0 else np.arctan2(r[0, 1], r[1, 1])
        return np.array([roll, pitch, 0.0])
    return np.array([np.arctan2(r[2, 1], r[2, 2]), pitch, np.arctan2(r[1, 0], r[0, 0])])


def base_frame(pos: np.ndarray, rot: np.ndarray, knuckle: float) -> tuple[np.ndarray, np.ndarray]:
    """Our finger base frame (x along the finger, z the flexion side) of a Menagerie finger
    body (z along the finger, flexing about y towards x), at the flexion joint."""
    origin = pos + rot @ np.array([0.0, 0.0, knuckle])
    return origin, np.stack([rot[:, 2], -rot[:, 1], rot[:, 0]], axis=1)


def frames(thumb_rotation: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for name, (pos, quat) in FINGER_BODIES.items():
        out[name] = base_frame(np.array(pos), quat_matrix(quat), KNUCKLE)
    rot = quat_matrix(THUMB_BASE[1]) @ axis_angle((-1.0, 0.0, 0.0), thumb_rotation)
    prox = np.array(THUMB_BASE[0]) + rot @ np.array(THUMB_PROXIMAL)
    out["thumb"] = base_frame(prox, rot, THUMB_KNUCKLE)
    return out


def fmt(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def finger_xml(f, indent: str) -> str:
    l1, l2, l3 = f.links
    name = f.name
    k = "t" if name == "thumb" else "f"  # the joint classes of the thumb and of a finger
    dip = ""
    if f.coupled:
        dip = f"""
{indent}        <body name="{name}_distal" pos="{l2:.9g} 0 0">
{indent}          <inertial pos="{l3 / 2:.9g} 0 0" mass="0.0096" diaginertia="1.3e-6 1.3e-6 5e-7"/>
{indent}          <joint class="dip" name="{f.coupled[0]}"/>
{indent}          <geom class="link" name="{name}_distal" fromto="0 0 0 {l3:.9g} 0 0"/>
{indent}          <geom class="tip" name="{name}_tipgeom" pos="{l3:.9g} 0 0"/>
{indent}          <site class="tip" name="{f.tip}" pos="{l3:.9g} 0 0"/>
{indent}        </body>"""
        medial_tail = ""
    else:
        medial_tail = f"""
{indent}        <geom class="tip" name="{name}_tipgeom" pos="{l2:.9g} 0 0"/>
{indent}        <site class="tip" name="{f.tip}" pos="{l2:.9g} 0 0"/>"""
    return f"""{indent}<body name="{name}_base" pos="{fmt(f.base_pos)}" euler="{fmt(f.base_rpy)}">
{indent}  <body name="{name}_knuckle">
{indent}    <inertial pos="0 0 0" mass="0.0119" diaginertia="1e-6 1e-6 6.5e-7"/>
{indent}    <joint class="abd_{k}" name="{f.joints[0]}"/>
{indent}    <geom class="knuckle" name="{name}_knuckle"/>
{indent}    <body name="{name}_proximal">
{indent}      <inertial pos="{l1 / 2:.9g} 0 0" mass="0.065" diaginertia="8e-6 2.2e-5 2.2e-5"/>
{indent}      <joint class="mcp_{k}" name="{f.joints[1]}"/>
{indent}      <geom class="link" name="{name}_proximal" fromto="0 0 0 {l1:.9g} 0 0"/>
{indent}      <body name="{name}_medial" pos="{l1:.9g} 0 0">
{indent}        <inertial pos="{l2 / 2:.9g} 0 0" mass="0.0355" diaginertia="4e-6 9e-6 9e-6"/>
{indent}        <joint class="pip_{k}" name="{f.joints[2]}"/>
{indent}        <geom class="link" name="{name}_medial" fromto="0 0 0 {l2:.9g} 0 0"/>{medial_tail}{dip}
{indent}      </body>
{indent}    </body>
{indent}  </body>
{indent}</body>"""


def limits(f, j: int) -> str:
    return f"{f.lower[j]:.9g} {f.upper[j]:.9g}"


def hand_xml(hand: HandSpec) -> str:
    fingers = [f for f in hand.fingers if f.name != "thumb"]
    thumb = next(f for f in hand.fingers if f.name == "thumb")
    # The thumb's base frame relative to its proximal (thj1) body: axes [z, -y, x] at thj2
    # (given as axes: its roll-pitch-yaw is at the gimbal lock).
    thumb_local = finger_xml(thumb, "          ").replace(
        f'pos="{fmt(thumb.base_pos)}" euler="{fmt(thumb.base_rpy)}"',
        f'pos="0 0 {THUMB_KNUCKLE:.9g}" xyaxes="0 0 1 0 -1 0"',
    )
    classes = []
    for kind, j in (("abd", 0), ("mcp", 1), ("pip", 2)):
        axis = "1 0 0" if kind == "abd" else "0 -1 0"
        classes.append(
            f'      <default class="{kind}_f">\n'
            f'        <joint axis="{axis}" range="{limits(fingers[0], j)}"/>\n'
            f'        <position ctrlrange="{limits(fingers[0], j)}" forcerange="-0.7 0.7"/>\n'
            f"      </default>\n"
            f'      <default class="{kind}_t">\n'
            f'        <joint axis="{axis}" range="{limits(thumb, j)}"/>\n'
            f'        <position ctrlrange="{limits(thumb, j)}" forcerange="-0.7 0.7"/>\n'
            f"      </default>"
        )
    body = "\n".join(finger_xml(f, "      ") for f in fingers)
    equalities = "\n".join(
        f'    <joint name="{f.name}_coupling" joint1="{f.coupled[0]}" joint2="{f.joints[2]}" '
        f'polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>'
        for f in fingers
    )
    actuators = "\n".join(
        f'    <position class="{k}_{"t" if f.name == "thumb" else "f"}" name="{j}" joint="{j}"/>'
        for f in hand.fingers
        for k, j in zip(("abd", "mcp", "pip"), f.joints, strict=True)
    )
    text = f"""<!-- A 16-DoF four-fingered hand after the Allegro Hand v3. Written by
     scripts/allegro16_files.py; sources of every number: README.md. -->
<mujoco model="allegro16">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="hand">
      <!-- The hand collides with objects only: no self-collision, no table (as hand15). -->
      <geom contype="1" conaffinity="0" friction="1 0.005 0.0001" solref="0.002 1" rgba="0.2 0.2 0.2 1"/>
      <joint damping="0.05" armature="0.0001"/>
      <position kp="30" dampratio="1"/>
{chr(10).join(classes)}
      <default class="dip">
        <joint axis="0 -1 0" range="{limits(fingers[0], 2)}"/>
      </default>
      <default class="knuckle">
        <geom type="sphere" size="0.0098"/>
      </default>
      <default class="link">
        <geom type="capsule" size="{hand.tip_radius:.9g}"/>
      </default>
      <default class="tip">
        <geom type="sphere" size="{hand.tip_radius:.9g}" rgba="0.9 0.9 0.9 1"/>
        <site size="0.003" rgba="0.9 0.3 0.2 1" group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="hand">
      <inertial pos="-0.0093 0 -0.0475" mass="0.4154" diaginertia="0.0004 0.00033 0.00012"/>
      <geom name="palm" type="box" size="0.0204 0.0565 0.0475" pos="-0.0093 0 -0.0475"/>
      <geom name="wrist" type="cylinder" size="0.03 0.02" pos="-0.0093 0 -0.115" contype="0"/>
      <site name="palm" pos="0.0111 0 -0.0475" size="0.004" group="3"/>
{body}
      <body name="thumb_mount" pos="{fmt(THUMB_BASE[0])}" quat="{fmt(THUMB_BASE[1])}">
        <inertial pos="0 0 0" mass="0.0176" diaginertia="5e-6 5e-6 5e-6"/>
        <joint name="thumb_rotation" axis="-1 0 0" range="0.263 1.396"/>
        <geom name="thumb_mount" type="box" size="0.0179 0.017 0.02275" pos="-0.0179 0.009 0.0145"/>
        <body name="thumb_roll" pos="{fmt(THUMB_PROXIMAL)}">
{thumb_local}
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="palm" body2="thumb_mount"/>
  </contact>

  <equality>
    <!-- DIP = PIP: the controller commands the DIP as the PIP (hand.toml, coupled). -->
{equalities}
  </equality>

  <actuator>
{actuators}
    <!-- Holds the thumb's palm rotation at the hand file's fixed value. -->
    <position name="thumb_rotation" joint="thumb_rotation" ctrlrange="0.263 1.396" forcerange="-0.7 0.7"/>
  </actuator>
</mujoco>
"""
    return text


TABLE_TOP = -0.10  # m, below the thumb's base and the object home (ours)


def scene_xml(hand: HandSpec) -> str:
    home = hand.object_home
    rod, tool = hand.objects["rod"], hand.objects["pistol"]
    grasp = hand.grasps[Mode.PISTOL]
    assert grasp.trigger is not None
    point, normal = grasp.points[grasp.trigger], grasp.normals[grasp.trigger]
    half = 0.004  # the trigger box's half-thickness along its slide
    trigger_pos = point - normal * half
    park = {n: o.parking for n, o in hand.objects.items()}
    tip_y = tool.centre + tool.half_length
    return f"""<!-- The hand with a table, a rod for 2-, 3- and 5-finger grasps and a pistol-grip tool.
     Written by scripts/allegro16_files.py; sources of every number: README.md. -->
<mujoco model="allegro16 scene">
  <include file="hand.xml"/>

  <statistic center="0.05 0 0.0" extent="0.3"/>

  <visual>
    <global offwidth="640" offheight="480" azimuth="-35" elevation="-20"/>
    <quality shadowsize="1024"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.62 0.7 0.78" rgb2="0.16 0.18 0.22"
             width="16" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.37" rgb2="0.26 0.28 0.31"
             width="64" height="64"/>
    <material name="floor" texture="grid" texrepeat="6 6"/>
  </asset>

  <default>
    <default class="object">
      <geom contype="3" conaffinity="3" condim="6" friction="1 0.005 0.001" solref="0.002 1"/>
    </default>
    <default class="look">
      <geom contype="0" conaffinity="0" rgba="0.3 0.3 0.33 1"/>
    </default>
    <default class="carrier">
      <equality solref="0.002 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.4 -0.3 0.5" dir="-0.5 0.4 -0.8" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 {TABLE_TOP - 0.12:.9g}" material="floor"
          contype="2" conaffinity="2" solref="0.004 1"/>
    <geom name="table" type="box" size="0.14 0.16 0.01" pos="0.2 0 {TABLE_TOP - 0.01:.9g}"
          rgba="0.55 0.45 0.35 1" contype="2" conaffinity="2" solref="0.004 1"/>

    <body name="view" pos="0.05 0 0.0"/>
    <camera name="front" pos="0.3 -0.2 0.12" mode="targetbody" target="view"/>
    <camera name="side" pos="0.06 -0.36 0.04" mode="targetbody" target="view"/>
    <camera name="top" pos="0.22 0.02 0.3" mode="targetbody" target="view"/>

    <body name="rod" pos="{fmt(home)}">
      <freejoint name="rod"/>
      <geom class="object" name="rod" type="cylinder" size="{rod.radius:.9g} {rod.half_length:.9g}"
            pos="0 {rod.centre:.9g} 0" zaxis="0 1 0" mass="0.05" rgba="0.85 0.55 0.15 1"/>
    </body>
    <body name="rod_carrier" mocap="true" pos="{fmt(home)}"/>

    <body name="pistol" pos="{fmt(park["pistol"])}">
      <freejoint name="pistol"/>
      <geom class="object" name="pistol_handle" type="cylinder"
            size="{tool.radius:.9g} {tool.half_length:.9g}" pos="0 {tool.centre:.9g} 0"
            zaxis="0 1 0" mass="0.12" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_bridge" type="box" size="0.008 0.014 0.005"
            pos="0 {tip_y + 0.012:.9g} {-tool.radius - 0.003:.9g}" mass="0.01"/>
      <geom class="look" name="pistol_head" type="box" size="0.016 0.012 0.018"
            pos="0.004 {tip_y + 0.034:.9g} 0.002" mass="0.04" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_barrel" type="cylinder" size="0.008 0.035"
            pos="0.055 {tip_y + 0.034:.9g} 0.006" zaxis="1 0 0" mass="0.02"/>
      <body name="trigger" pos="{fmt(trigger_pos)}" zaxis="{fmt(normal)}">
        <joint name="trigger" type="slide" axis="0 0 -1" range="0 {tool.trigger_travel + 0.001:.9g}"
               stiffness="60" springref="-0.005" damping="2" armature="0.02"/>
        <geom class="object" name="trigger" type="box" size="0.006 0.005 {half:.9g}" mass="0.005"
              rgba="0.8 0.15 0.15 1"/>
      </body>
    </body>
    <body name="pistol_carrier" mocap="true" pos="{fmt(home)}"/>
  </worldbody>

  <equality>
    <weld class="carrier" name="rod_hold" body1="rod" body2="rod_carrier" relpose="0 0 0 1 0 0 0"/>
    <weld class="carrier" name="pistol_hold" body1="pistol" body2="pistol_carrier"
          relpose="0 0 0 1 0 0 0" active="false"/>
  </equality>
</mujoco>
"""


def main() -> None:
    hand = load_hand(OUT)
    for name, (origin, rot) in frames(hand.fixed["thumb_rotation"]).items():
        print(f"{name}: base_pos = [{', '.join(f'{x:.9g}' for x in origin)}]")
        print(f"{name}: base_rpy = [{', '.join(f'{x:.9g}' for x in rpy(rot))}]")
    mjcf_path(hand).write_text(hand_xml(hand), encoding="utf-8")
    scene_path(hand).write_text(scene_xml(hand), encoding="utf-8")
    print(f"wrote {mjcf_path(hand)} and {scene_path(hand)}")


if __name__ == "__main__":
    main()
