"""The master's per-frame path in one object (MasterPipeline) and the one trace recorder."""

import numpy as np
import pytest

from handyman.apps.experiments import TraceRecorder, trace_master
from handyman.core.features import FeatureExtractor
from handyman.core.master.guard import GuardConfig
from handyman.core.master.pipeline import FrameRecognizer, MasterPipeline
from handyman.core.master.session import MasterSession
from handyman.core.recognizers import make_recognizer
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def rec(lib):
    return simulate(resolve_scenario("ZT"), subject=0, seed=7, mode=3, library=lib)


def _outputs(frames):
    return [
        (f.gesture, f.step.status, f.byte, f.task, f.engaged, f.armed, f.events, f.deferred)
        for f in frames
    ]


def test_pipeline_is_the_hand_wired_path(lib, rec):
    """for_library gives frame for frame what extractor → recogniser → session gives."""
    guard = GuardConfig(dwell=0.1)
    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("fuzzy", lib), rate=rec.rate, sensors=rec.sensors, guard=guard
    )
    recognizer = make_recognizer("fuzzy", lib)
    extractor = FeatureExtractor(rec.rate, sensors=rec.sensors)
    session = MasterSession.for_library(lib, sensors=rec.sensors, rate=rec.rate, guard=guard)
    got, want = [], []
    for frame in rec.frames():
        got.append(pipeline.process(frame))
        res = recognizer.step(extractor.push(frame.values), session.status.state.value)
        want.append(session.step(res.gesture, frame.values, frame.button))
    assert _outputs(got) == _outputs(want)
    assert {f.step.status.state.value for f in got} >= {"standby", "manipulation3"}
    assert pipeline.status == session.status


def test_frame_recognizer_keeps_the_last_frame(lib, rec):
    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("fuzzy", lib), rate=rec.rate, sensors=rec.sensors
    )
    recognized = pipeline.recognize
    assert isinstance(recognized, FrameRecognizer)
    frames = list(rec.frames())[:5]
    for frame in frames:
        before = pipeline.status.state
        out = pipeline.process(frame)
        assert recognized.state is before
        assert recognized.result.gesture == out.gesture
    x = FeatureExtractor(rec.rate, sensors=rec.sensors)
    for frame in frames:
        last = x.push(frame.values)
    np.testing.assert_array_equal(recognized.features, last)


def test_resume_applies_only_standby(lib, rec):
    """After a glove fault a manipulation gesture is recognised but not acted on."""
    pipeline = MasterPipeline(lambda f, s: "XT", MasterSession.for_library(lib, guard=None))
    frame = next(rec.frames())
    out = pipeline.resume(frame)
    assert out.gesture is None and out.step.status.state.value == "standby"
    pipeline = MasterPipeline(lambda f, s: "standby", MasterSession.for_library(lib))
    assert pipeline.resume(frame).gesture == "standby"


def test_loop_wraps_the_pipeline(lib, rec):
    class Count:
        def __init__(self):
            self.data = []

        def send(self, data):
            self.data.append(data)

    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("command", lib), rate=rec.rate, sensors=rec.sensors
    )
    sender = Count()
    loop = MasterLoop.around(pipeline, sender)
    assert loop.pipeline is pipeline and loop.session is pipeline.session
    outs = [loop.process(f) for f in list(rec.frames())[:50]]
    assert sender.data == [bytes((o.byte,)) for o in outs] and loop.sent == 50


def test_trace_master_is_the_recorder_over_the_pipeline(lib, rec):
    """trace_master records what the pipeline did, and the recorder leaves out frames past
    the recording's end (the demo's tail)."""
    trace = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("fuzzy", lib), rate=rec.rate, sensors=rec.sensors
    )
    recorder = TraceRecorder()
    for frame in rec.frames():
        recorder.add(pipeline.process(frame), pipeline.session)
    recorder.add(pipeline.hold(rec.raw[-1]), pipeline.session)  # a tail frame
    assert len(recorder) == len(rec) + 1
    again = recorder.trace(rec, lib)
    assert again.gestures == trace.gestures and again.states == trace.states
    assert again.manipulation == trace.manipulation and again.engaged == trace.engaged
    assert again.events == trace.events and len(trace.events) > 0
    for name in ("task", "sent", "bytes", "features", "measured"):
        np.testing.assert_array_equal(getattr(again, name), getattr(trace, name))
    assert again.latency is None and trace.latency is None
    assert trace.task.shape == (len(rec), 7) and "manipulation3" in trace.states
