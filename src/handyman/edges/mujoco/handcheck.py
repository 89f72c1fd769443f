"""Check a hand's MJCF against its hand file: every name it gives exists in the scene and
means what the hand file says.

:func:`check_scene` loads the hand's scene in MuJoCo and raises one
:class:`~handyman.errors.HandFileError` line for the first disagreement: a missing site,
joint, actuator, body or weld; a joint without a limit or with other limits; a coupled
joint without its 1:1 equality; finger base frames or links that put the fingertips
elsewhere than MuJoCo's forward kinematics does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...core.hand.kinematics import FingerKinematics
from ...core.hand.spec import HandSpec
from ...errors import HandFileError
from ..hands import scene_path
from .sim import import_mujoco

__all__ = ["FK_TOLERANCE", "check_scene"]

#: Largest fingertip disagreement (m) between the hand file's kinematics and MuJoCo's.
FK_TOLERANCE = 1e-6
LIMIT_TOLERANCE = 1e-6  # rad or m


def check_scene(hand: HandSpec, *, poses: int = 20) -> Any:
    """Load the hand's scene and check it against ``hand``; returns the compiled model.

    Args:
        hand: a hand loaded from a file (its scene is found next to it).
        poses: random joint configurations the forward kinematics are compared at.

    Raises:
        HandFileError: the first disagreement, naming the hand file, the field and the
            MJCF element.
        HandymanError: MuJoCo is missing.
    """
    mj = import_mujoco()
    path = scene_path(hand)

    def fail(field: str, problem: str) -> None:
        raise HandFileError(f"{field}: {problem} in {path.name}", source=hand.source)

    try:
        model = mj.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        msg = str(exc).strip().replace("\n", " ")
        problem = f"hand.scene: MuJoCo cannot load {path}: {msg}"
        raise HandFileError(problem, source=hand.source) from None

    def find(kind: str, name: str, field: str) -> Any:
        try:
            return getattr(model, kind)(name)
        except KeyError:
            fail(field, f"no {kind} {name!r}")

    find("body", hand.palm, "hand.palm")
    for i, f in enumerate(hand.fingers):
        field = f"finger[{i}]"
        find("site", f.tip, f"{field}.tip")
        for j, name in enumerate(f.joints):
            joint = find("joint", name, f"{field}.joints")
            if not model.jnt_limited[joint.id]:
                fail(f"{field}.joints", f"joint {name!r} has no range (limit)")
            want = np.array([f.lower[j], f.upper[j]])
            if not np.allclose(joint.range, want, atol=LIMIT_TOLERANCE):
                fail(
                    f"{field}.lower/upper",
                    f"joint {name!r} has range {list(np.round(joint.range, 6))}, the hand file "
                    f"{list(want)}",
                )
            act = find("actuator", name, f"{field}.joints")
            if model.actuator_trnid[act.id, 0] != joint.id:
                fail(f"{field}.joints", f"actuator {name!r} does not drive joint {name!r}")
        pip = model.joint(f.joints[2]).id
        for name in f.coupled:
            joint = find("joint", name, f"{field}.coupled")
            ok = any(
                model.eq_type[e] == mj.mjtEq.mjEQ_JOINT
                and model.eq_obj1id[e] == joint.id
                and model.eq_obj2id[e] == pip
                and np.allclose(model.eq_data[e, :5], [0, 1, 0, 0, 0])
                for e in range(model.neq)
            )
            if not ok:
                fail(f"{field}.coupled", f"joint {name!r} has no 1:1 equality to {f.joints[2]!r}")
    for name in hand.fixed:
        joint = find("joint", name, "hand.fixed")
        act = find("actuator", name, "hand.fixed")
        if model.actuator_trnid[act.id, 0] != joint.id:
            fail("hand.fixed", f"actuator {name!r} does not drive joint {name!r}")
    for name, obj in hand.objects.items():
        field = f"object.{name}"
        find("body", name, field)
        find("joint", name, field)
        find("body", f"{name}_carrier", field)
        find("equality", f"{name}_hold", field)
        if obj.trigger_joint is not None:
            find("joint", obj.trigger_joint, f"{field}.trigger_joint")
    for camera in ("front", "side", "top"):
        find("camera", camera, "hand.scene")
    _check_kinematics(mj, model, hand, poses, fail)
    return model


def _check_kinematics(mj: Any, model: Any, hand: HandSpec, poses: int, fail: Any) -> None:
    data = mj.MjData(model)
    kin = FingerKinematics(hand)
    rng = np.random.default_rng(0)
    tips = np.array([model.site(s).id for s in hand.tip_sites])
    for k in range(poses):
        q = hand.standby if k == 0 else rng.uniform(hand.lower, hand.upper)
        for f, finger in enumerate(hand.fingers):
            for j, name in enumerate(finger.joints):
                data.qpos[model.joint(name).qposadr[0]] = q[f, j]
            for name in finger.coupled:
                data.qpos[model.joint(name).qposadr[0]] = q[f, 2]
        for name, value in hand.fixed.items():
            data.qpos[model.joint(name).qposadr[0]] = value
        mj.mj_kinematics(model, data)
        error = np.linalg.norm(data.site_xpos[tips] - kin.fingertips(q), axis=-1)  # (n,)
        worst = int(np.argmax(error))
        if error[worst] > FK_TOLERANCE:
            fail(
                f"finger[{worst}].base_pos/base_rpy/links",
                f"the fingertip lies {error[worst] * 1e3:.3f} mm from MuJoCo's at "
                f"q = {np.round(q[worst], 3).tolist()}",
            )
