"""The hand15 MJCF: it agrees with the constants and the numpy kinematics, and every scene
steps under noise without a MuJoCo warning or an instability."""

import os
import sys
import zlib

import numpy as np
import pytest

from _helpers import fetch_when_ready, wait_until
from handyman.core.hand.kinematics import FingerKinematics, rpy_matrix
from handyman.core.hand.model import (
    BASE_POS,
    BASE_RPY,
    FINGERS,
    GRASPS,
    HANDLE_HALF_LENGTH,
    HANDLE_Y,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    LINKS,
    OBJECT_HOME,
    ROD_HALF_LENGTH,
    ROD_RADIUS,
    STANDBY_Q,
    TIP_RADIUS,
    hand_path,
    scene_path,
)
from handyman.edges.mujoco.render import encode_png
from handyman.errors import HandymanError

os.environ.setdefault("MUJOCO_GL", "egl")

ATOL_FK = 1e-9  # m: numpy forward kinematics against MuJoCo's
ATOL_GEOM = 1e-7  # m / rad: constants against the compiled model (MJCF prints 5-9 digits)
COUPLING_TOL = 0.02  # rad: the soft DIP = PIP equality under full-force noise
PENETRATION_MAX = 0.003  # m: deepest contact allowed while fingers push at full force
SPEED_MAX = 50.0  # rad/s or m/s: any faster is an instability, not motion
KINETIC_MAX = 2.0  # J: random full-force targets reach 0.42 J; a blow-up goes far beyond
NOISE_SECONDS = 3.0


def _mujoco():
    return pytest.importorskip("mujoco", reason="needs the sim extra (MuJoCo)")


def _set_hand(mujoco, model, data, q):
    for name, value in zip(JOINT_NAMES, np.asarray(q).ravel(), strict=True):
        data.qpos[model.joint(name).qposadr[0]] = value
    for f, finger in enumerate(FINGERS):
        data.qpos[model.joint(f"{finger}_dip").qposadr[0]] = q[f, 2]
    mujoco.mj_kinematics(model, data)


# -- without MuJoCo ------------------------------------------------------------------


def test_missing_mujoco_names_the_sim_extra(monkeypatch):
    from handyman.edges.mujoco import sim

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco → ImportError
    with pytest.raises(HandymanError, match=r"pip install 'handyman\[sim\]'"):
        sim.import_mujoco()


def test_png_encoder_round_trip():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    png = encode_png(img)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # IHDR: width, height, depth 8, colour type 2 (RGB)
    assert png[16:24] == (5).to_bytes(4, "big") + (7).to_bytes(4, "big")
    assert png[24:26] == b"\x08\x02"
    idat = png.index(b"IDAT")
    length = int.from_bytes(png[idat - 4 : idat], "big")
    raw = np.frombuffer(zlib.decompress(png[idat + 4 : idat + 4 + length]), np.uint8)
    rows = raw.reshape(7, 1 + 5 * 3)
    assert np.all(rows[:, 0] == 0)
    np.testing.assert_array_equal(rows[:, 1:].reshape(7, 5, 3), img)


def test_png_encoder_rejects_non_rgb():
    with pytest.raises(ValueError, match="RGB"):
        encode_png(np.zeros((4, 4), np.uint8))


def test_grasp_points_lie_on_the_rod():
    for mode, grasp in GRASPS.items():
        radial = np.hypot(grasp.points[:, 0], grasp.points[:, 2])
        np.testing.assert_allclose(radial, ROD_RADIUS, atol=1e-12, err_msg=mode)
        np.testing.assert_allclose(np.linalg.norm(grasp.normals, axis=1), 1.0, atol=1e-12)
        assert np.all(np.abs(grasp.points[:, 1]) <= ROD_HALF_LENGTH - TIP_RADIUS / 2), mode
        assert len(set(grasp.fingers)) == len(grasp.fingers)


# -- the MJCF against the constants --------------------------------------------------


@pytest.fixture(scope="module")
def scene():
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_path(str(scene_path()))
    return mujoco, model


def test_joints_limits_and_actuators_match_the_constants(scene):
    _, model = scene
    for finger in FINGERS:
        for j, kind in enumerate(("abd", "mcp", "pip")):
            joint = model.joint(f"{finger}_{kind}")
            np.testing.assert_allclose(joint.range, [JOINT_LOWER[j], JOINT_UPPER[j]], atol=1e-9)
            act = model.actuator(f"{finger}_{kind}")
            assert act.trnid[0] == joint.id
            np.testing.assert_allclose(act.ctrlrange, joint.range, atol=1e-9)
        dip = model.joint(f"{finger}_dip")
        np.testing.assert_allclose(dip.range, [JOINT_LOWER[2], JOINT_UPPER[2]], atol=1e-9)
    assert model.nu == 15  # the 15 independent joints, no DIP actuator
    assert model.opt.timestep == pytest.approx(0.001)


def test_every_dip_is_coupled_one_to_one(scene):
    mujoco, model = scene
    couplings = {}
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT:
            j1 = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj1id[i])
            j2 = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj2id[i])
            couplings[j1] = (j2, model.eq_data[i, :5].copy())
    assert set(couplings) == {f"{f}_dip" for f in FINGERS}
    for finger in FINGERS:
        j2, poly = couplings[f"{finger}_dip"]
        assert j2 == f"{finger}_pip"
        np.testing.assert_array_equal(poly, [0, 1, 0, 0, 0])


def test_finger_frames_and_links_match_the_constants(scene):
    mujoco, model = scene
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = rpy_matrix(BASE_RPY)
    for f, finger in enumerate(FINGERS):
        base = model.body(f"{finger}_base").id
        np.testing.assert_allclose(data.xpos[base], BASE_POS[f], atol=ATOL_GEOM)
        np.testing.assert_allclose(data.xmat[base].reshape(3, 3), rot[f], atol=1e-6)
        np.testing.assert_allclose(model.body(f"{finger}_medial").pos, [LINKS[0], 0, 0])
        np.testing.assert_allclose(model.body(f"{finger}_distal").pos, [LINKS[1], 0, 0])
        np.testing.assert_allclose(model.site(f"{finger}_tip").pos, [0, LINKS[2], 0])
        for link in ("proximal", "medial", "distal"):
            assert model.geom(f"{finger}_{link}").size[0] == pytest.approx(TIP_RADIUS)
        # the distal capsule ends 35 mm beyond the DIP (hithand.xacro's fingertip)
        g = model.geom(f"{finger}_distal")
        assert g.pos[1] + g.size[1] + g.size[0] == pytest.approx(LINKS[2] + TIP_RADIUS)


def test_objects_match_the_constants(scene):
    mujoco, model = scene
    np.testing.assert_allclose(model.body("rod").pos, OBJECT_HOME, atol=ATOL_GEOM)
    np.testing.assert_allclose(model.body("rod_carrier").pos, OBJECT_HOME, atol=ATOL_GEOM)
    np.testing.assert_allclose(model.body("pistol_carrier").pos, OBJECT_HOME, atol=ATOL_GEOM)
    np.testing.assert_allclose(model.geom("rod").size[:2], [ROD_RADIUS, ROD_HALF_LENGTH])
    handle = model.geom("pistol_handle")
    np.testing.assert_allclose(handle.size[:2], [ROD_RADIUS, HANDLE_HALF_LENGTH])
    np.testing.assert_allclose(handle.pos, [0, HANDLE_Y, 0])
    # The trigger's face lies on the index finger's contact point, and it slides along the
    # contact's inward normal.
    pistol = GRASPS["pistol"]
    point, normal = pistol.points[pistol.trigger], pistol.normals[pistol.trigger]
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    body = model.body("trigger").id
    tool = model.body("pistol").id
    rot_tool = data.xmat[tool].reshape(3, 3)
    local = rot_tool.T @ (data.xpos[body] - data.xpos[tool])
    half = model.geom("trigger").size[2]
    np.testing.assert_allclose(local + normal * half, point, atol=1e-5)
    axis = rot_tool.T @ data.xmat[body].reshape(3, 3) @ model.joint("trigger").axis
    np.testing.assert_allclose(axis, -normal, atol=1e-5)


def test_numpy_kinematics_matches_mujoco(scene):
    mujoco, model = scene
    data = mujoco.MjData(model)
    kin = FingerKinematics()
    rng = np.random.default_rng(7)
    tips = np.array([model.site(f"{f}_tip").id for f in FINGERS])
    bodies = [
        [model.body(f"{f}_{b}").id for b in ("proximal", "medial", "distal")] for f in FINGERS
    ]
    for _ in range(50):
        q = rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(5, 3))
        _set_hand(mujoco, model, data, q)
        np.testing.assert_allclose(kin.fingertips(q), data.site_xpos[tips], atol=ATOL_FK)
        skeleton = kin.skeleton(q)
        for f in range(5):
            np.testing.assert_allclose(skeleton[f, :3], data.xpos[bodies[f]], atol=ATOL_FK)


# -- stepping every scene under noise -------------------------------------------------


def _noisy_run(mujoco, model, seconds, seed):
    """Step ``model`` with random joint targets (changing every 50 ms) and return the
    warnings, the worst penetration, the fastest joint, the largest kinetic energy and the
    largest DIP-PIP mismatch seen."""
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    pip = np.array([model.joint(f"{f}_pip").qposadr[0] for f in FINGERS])
    dip = np.array([model.joint(f"{f}_dip").qposadr[0] for f in FINGERS])
    worst_depth = fastest = energy = mismatch = 0.0
    steps = round(seconds / model.opt.timestep)
    for i in range(steps):
        if i % 50 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        data.qfrc_applied[:] = rng.normal(0.0, 0.002, model.nv)  # small force noise
        mujoco.mj_step(model, data)
        if data.ncon:
            worst_depth = max(worst_depth, -float(data.contact.dist[: data.ncon].min()))
        fastest = max(fastest, float(np.abs(data.qvel).max()))
        energy = max(energy, float(data.energy[1]))
        mismatch = max(mismatch, float(np.abs(data.qpos[dip] - data.qpos[pip]).max()))
        assert np.all(np.isfinite(data.qpos)), f"NaN at t = {data.time:.3f}"
    warnings = {
        w.name: int(data.warning[int(w)].number)
        for w in mujoco.mjtWarning.__members__.values()
        if w.name != "mjNWARNING" and data.warning[int(w)].number
    }
    return warnings, worst_depth, fastest, energy, mismatch


@pytest.mark.parametrize("path", [hand_path(), scene_path()], ids=["hand.xml", "scene.xml"])
def test_every_scene_steps_under_noise(path):
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_path(str(path))
    warnings, depth, fastest, energy, mismatch = _noisy_run(mujoco, model, NOISE_SECONDS, seed=1)
    assert warnings == {}
    assert depth < PENETRATION_MAX
    assert fastest < SPEED_MAX
    assert energy < KINETIC_MAX
    assert mismatch < COUPLING_TOL


def test_standby_pose_is_at_rest_and_touches_nothing(scene):
    mujoco, model = scene
    data = mujoco.MjData(model)
    _set_hand(mujoco, model, data, STANDBY_Q)
    data.ctrl[:] = STANDBY_Q.ravel()
    for _ in range(500):
        mujoco.mj_step(model, data)
    hand = [model.joint(n).qposadr[0] for n in JOINT_NAMES]
    np.testing.assert_allclose(data.qpos[hand], STANDBY_Q.ravel(), atol=1e-3)
    palm = model.body("palm").id
    for c in data.contact[: data.ncon]:
        roots = model.body_rootid[model.geom_bodyid[[c.geom1, c.geom2]]]
        assert palm not in roots, "the open hand touches something"


def test_snapshot_writes_a_png(tmp_path):
    _mujoco()
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot() as robot:
        try:
            path = robot.snapshot(tmp_path / "hand.png", camera="side")
        except HandymanError as exc:
            pytest.skip(f"no offscreen OpenGL here: {exc}")
        data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(data[16:20], "big") == 480
    assert int.from_bytes(data[20:24], "big") == 360


def test_a_quick_picture_shows_the_same_scene_and_leaves_the_model_as_it_was(scene):
    from handyman.edges.mujoco.render import Snapshotter

    mujoco, model = scene
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    quality = model.vis.quality
    before = (quality.offsamples, quality.numslices, quality.numstacks)
    try:
        with Snapshotter(model, 160, 120) as full:
            a = full.render(data).astype(int)
        with Snapshotter(model, 160, 120, quick=True) as quick:
            b = quick.render(data).astype(int)
    except HandymanError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    assert (quality.offsamples, quality.numslices, quality.numstacks) == before
    assert a.shape == b.shape == (120, 160, 3)
    # The same scene from the same camera: most pixels agree; only edges (no
    # antialiasing) and shadows differ.
    differ = np.abs(a - b).max(axis=2) > 24
    assert 0.0 < differ.mean() < 0.25


def test_browser_view_serves_frames_on_loopback():
    import json
    import urllib.request

    _mujoco()
    from handyman.edges.mujoco.sim import SimRobot
    from handyman.edges.mujoco.viewer import BrowserView

    with SimRobot(snapshot_size=(160, 120)) as robot:
        with pytest.raises(HandymanError, match="loopback"):
            BrowserView(robot, host="0.0.0.0")
        try:
            view = BrowserView(robot, port=0, fps=20.0)
        except HandymanError as exc:
            pytest.skip(f"no offscreen OpenGL here: {exc}")
        try:
            assert view.url.startswith("http://127.0.0.1:")
            robot.run_until(0.2)  # the observer hands frames to the render thread
            page = urllib.request.urlopen(view.url, timeout=5).read()
            assert b"frame.png" in page
            # 503 until the render thread has drawn the first frame
            png = fetch_when_ready(view.url + "frame.png", 10.0)
            assert png[:8] == b"\x89PNG\r\n\x1a\n"

            def state():
                return json.loads(urllib.request.urlopen(view.url + "state.json", timeout=5).read())

            # The page's sampler reads the hand 20 times a second: its time moves on.
            assert wait_until(lambda: state()["uptime_s"] >= 0.2)
            s = state()
            assert s["slave"]["hand"] == "standby" and s["slave"]["state"] == "standby"
            assert s["master"] is None and s["link"]["datagrams"] == 0  # no link here
        finally:
            view.close()
