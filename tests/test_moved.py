"""The old module paths work for one release: same objects, and a DeprecationWarning."""

from __future__ import annotations

import importlib
import sys
import warnings

import pytest

#: Old path → the module it moved to.
MOVED = [
    ("handyman.taskspace", "handyman.core.vocabulary"),
    ("handyman.features", "handyman.core.features"),
    ("handyman.glove.sensors", "handyman.core.sensors"),
    ("handyman.glove.frame", "handyman.core.frame"),
    ("handyman.fuzzy.engine", "handyman.core.fuzzy.engine"),
    ("handyman.fuzzy.fisfile", "handyman.core.fuzzy.fisfile"),
    ("handyman.fuzzy.membership", "handyman.core.fuzzy.membership"),
    ("handyman.fuzzy.system", "handyman.core.fuzzy.system"),
    ("handyman.gestures", "handyman.core.gestures"),
    ("handyman.posture", "handyman.core.posture"),
    ("handyman.recognizer", "handyman.core.recognizers.fuzzy"),
    ("handyman.command_algorithm", "handyman.core.recognizers.command"),
    ("handyman.master", "handyman.core.master.machine"),
    ("handyman.guard", "handyman.core.master.guard"),
    ("handyman.displacement", "handyman.core.master.displacement"),
    ("handyman.link.session", "handyman.core.master.session"),
    ("handyman.link.codec", "handyman.core.link.codec"),
    ("handyman.link.faults", "handyman.core.link.faults"),
    ("handyman.link.transport", "handyman.core.link.transport"),
    ("handyman.slave", "handyman.core.slave"),
    ("handyman.hand.model", "handyman.core.hand.model"),
    ("handyman.hand.pose", "handyman.core.hand.pose"),
    ("handyman.hand.kinematics", "handyman.core.hand.kinematics"),
    ("handyman.hand.controller", "handyman.core.hand.controller"),
    ("handyman.glove.source", "handyman.edges.glove.source"),
    ("handyman.glove.serial", "handyman.edges.glove.serial"),
    ("handyman.glove.protocol", "handyman.edges.glove.protocol"),
    ("handyman.glove.emulator", "handyman.edges.glove.emulator"),
    ("handyman.glove.recording", "handyman.edges.glove.recording"),
    ("handyman.glove.ninapro", "handyman.edges.glove.ninapro"),
    ("handyman.glove.health", "handyman.edges.glove.health"),
    ("handyman.link.auth", "handyman.edges.net.auth"),
    ("handyman.link.udp", "handyman.edges.net.udp"),
    ("handyman.link.relay", "handyman.edges.net.relay"),
    ("handyman.link.runner", "handyman.edges.loops.runner"),
    ("handyman.hand.sim", "handyman.edges.mujoco.sim"),
    ("handyman.hand.render", "handyman.edges.mujoco.render"),
    ("handyman.hand.viewer", "handyman.edges.mujoco.viewer"),
    ("handyman.glove.operator", "handyman.sim.operator"),
    ("handyman.glove.scenarios", "handyman.sim.scenarios"),
    ("handyman.calibration", "handyman.apps.calibration"),
    ("handyman.coach", "handyman.apps.coach"),
    ("handyman.evaluation", "handyman.apps.evaluation"),
    ("handyman.experiments", "handyman.apps.experiments"),
    ("handyman.demo", "handyman.apps.demo"),
    ("handyman.report", "handyman.apps.report"),
]
PACKAGES = [
    ("handyman.fuzzy", "handyman.core.fuzzy"),
    ("handyman.link", "handyman.core.link"),
    ("handyman.hand", "handyman.core.hand"),
    ("handyman.glove", "handyman.edges.glove"),
]


@pytest.mark.parametrize(("old", "new"), MOVED)
def test_old_path_warns_and_gives_the_same_objects(old, new):
    module = importlib.import_module(new)
    sys.modules.pop(old, None)  # import the shim afresh, so it warns again
    with pytest.warns(DeprecationWarning, match=rf"^{old} moved to {new}; the old path goes"):
        shim = importlib.import_module(old)
    names = getattr(module, "__all__", None) or [n for n in vars(module) if not n.startswith("_")]
    assert names
    for name in names:
        assert getattr(shim, name) is getattr(module, name), f"{old}.{name}"
    assert set(names) <= set(shim.__all__)


@pytest.mark.parametrize(("old", "new"), PACKAGES)
def test_old_package_re_exports_its_names_without_a_warning(old, new):
    module = importlib.import_module(new)
    sys.modules.pop(old, None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        package = importlib.import_module(old)
    assert package.__all__ == module.__all__
    for name in module.__all__:
        assert getattr(package, name) is getattr(module, name), f"{old}.{name}"


def test_the_documented_old_names_still_work():
    import handyman
    import handyman.glove
    from handyman.core.fuzzy import load_fis
    from handyman.core.recognizers import make_recognizer
    from handyman.edges.glove import open_glove

    assert handyman.load_fis is load_fis
    assert handyman.glove.open_glove is open_glove
    sys.modules.pop("handyman.recognizer", None)
    with pytest.warns(DeprecationWarning, match="handyman.recognizer moved"):
        recognizer = importlib.import_module("handyman.recognizer")
    assert recognizer.make_recognizer is make_recognizer


def test_the_library_readers_moved_to_the_edge_and_keep_their_old_names():
    """``load_library`` and ``default_library_path`` read files, so they live in
    :mod:`handyman.edges.library`, not in the pure core; the old path
    (``handyman.gestures``) and the top level give the same functions."""
    import handyman
    import handyman.core.gestures as core
    from handyman.edges import library

    assert not hasattr(core, "load_library") and not hasattr(core, "default_library_path")
    assert handyman.load_library is library.load_library
    sys.modules.pop("handyman.gestures", None)
    with pytest.warns(DeprecationWarning, match="handyman.gestures moved"):
        shim = importlib.import_module("handyman.gestures")
    for name in library.__all__:
        assert getattr(shim, name) is getattr(library, name), name
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        core.nothing  # noqa: B018


def test_the_fault_study_left_the_link_and_keeps_its_old_name():
    """``run_link`` runs slaves, so it is an application of the channel, not part of the
    link; the old path still gives it."""
    import handyman.core.link.faults as channel
    from handyman.apps import reliability

    assert not hasattr(channel, "run_link")
    sys.modules.pop("handyman.link.faults", None)
    with pytest.warns(DeprecationWarning, match="handyman.link.faults moved"):
        shim = importlib.import_module("handyman.link.faults")
    assert shim.run_link is reliability.run_link and shim.LinkRun is reliability.LinkRun
    assert shim.FaultyChannel is channel.FaultyChannel
