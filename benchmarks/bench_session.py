"""Session recording: per-frame cost on the master, file size, export time.

Run: ``python benchmarks/bench_session.py``.

* **Overhead per frame**: :meth:`handyman.edges.loops.runner.MasterLoop.process` (the path
  ``handyman master`` runs) with and without ``--record``'s hook
  (:class:`handyman.edges.session.RecordingLoop`: stage stamps, the features copied, one
  queue put; the JSON/CDR encoding and the MCAP writing happen on the recorder's thread).
  Paced at 90 Hz as from a live glove (the first ``PACED_FRAMES`` frames of
  ``sim://session?mode=3``), passes alternating off/on; and unpaced over the whole session
  (the recorder's thread then competes for the interpreter with the loop). The sender is
  a null sender: the link's own cost is in ``bench_link.py``.
* **File size** per minute of glove time, master side (the ``unpaced`` recording).
* **Export time** of that file to HDF5 and (when pyarrow imports) LeRobot, extrapolated
  linearly to one hour of session.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from handyman.apps.session.export import export_sessions
from handyman.core.master.pipeline import MasterPipeline
from handyman.core.recognizers import make_recognizer
from handyman.edges.glove import open_glove
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop
from handyman.edges.session import MasterRecording, read_session

SESSION = "sim://session?mode=3"
PACED_FRAMES = 900  # 10 s at 90 Hz
PASSES = 2  # per variant, paced


class _Null:
    def send(self, data: bytes) -> None:
        """Drop the datagram."""


def _loop(lib, rate, sensors, path: Path | None):
    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("fuzzy", lib), rate=rate, sensors=sensors
    )
    if path is None:
        return MasterLoop.around(pipeline, _Null()), None
    rec = MasterRecording(
        path,
        library=lib,
        info={
            "engine": "fuzzy",
            "debounce": 0,
            "rate": rate,
            "sensors": sensors,
            "speed": 1.0,
            "glove": SESSION,
        },
    )
    return rec.wrap(MasterLoop.around(pipeline, rec.tap(_Null()))), rec


def _run(frames, loop, paced: bool) -> np.ndarray:
    lat = np.empty(len(frames))
    start = time.perf_counter()
    for i, f in enumerate(frames):
        if paced:
            wait = start + i / 90.0 - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        t0 = time.perf_counter()
        loop.process(f)
        lat[i] = time.perf_counter() - t0
    return lat * 1e6  # µs


def _stats(lat: np.ndarray) -> str:
    return (
        f"p50 {np.percentile(lat, 50):7.1f}  p99 {np.percentile(lat, 99):7.1f}  "
        f"max {lat.max():8.1f}"
    )


def main() -> None:
    lib = load_library()
    with open_glove(SESSION, paced=False) as src:
        frames = list(src)
        rate, sensors = src.rate, src.sensors
    tmp = Path(tempfile.mkdtemp())
    print(f"{SESSION}: {len(frames)} frames, {frames[-1].t:.1f} s at {rate:g} Hz")
    print("paced at 90 Hz, µs per frame (MasterLoop.process):")
    for k in range(PASSES):
        for on in (False, True):
            loop, rec = _loop(lib, rate, sensors, tmp / f"paced{k}.mcap" if on else None)
            lat = _run(frames[:PACED_FRAMES], loop, paced=True)
            drain = time.perf_counter()
            if rec is not None:
                rec.close()
            drain = time.perf_counter() - drain
            extra = f"  (recorder drained in {drain * 1e3:.1f} ms)" if on else ""
            print(f"  pass {k} {'record' if on else 'plain '}: {_stats(lat)}{extra}")
    print("unpaced, whole session, µs per frame:")
    for on in (False, True):
        path = tmp / "unpaced.mcap" if on else None
        loop, rec = _loop(lib, rate, sensors, path)
        t0 = time.perf_counter()
        lat = _run(frames, loop, paced=False)
        loop_s = time.perf_counter() - t0
        if rec is not None:
            rec.close()
        total = time.perf_counter() - t0
        behind = "" if rec is None else f", max backlog {rec.recorder.max_backlog}"
        print(
            f"  {'record' if on else 'plain '}: {_stats(lat)}; loop {loop_s:.2f} s, "
            f"with the recorder drained {total:.2f} s{behind}"
        )
    path = tmp / "unpaced.mcap"
    minutes = frames[-1].t / 60.0
    size = path.stat().st_size
    print(
        f"file size: {size / 1e6:.2f} MB for {minutes:.2f} min: {size / 1e6 / minutes:.2f} MB/min"
    )
    t0 = time.perf_counter()
    session = read_session(path)
    read_s = time.perf_counter() - t0
    print(f"read: {read_s:.2f} s")
    for fmt in ("hdf5", "lerobot"):
        t0 = time.perf_counter()
        try:
            export_sessions([read_session(path)], fmt, tmp / f"export-{fmt}")
        except Exception as exc:  # pyarrow may not import with this NumPy
            print(f"export {fmt}: not run ({exc})")
            continue
        s = time.perf_counter() - t0
        per_hour = s / (frames[-1].t / 3600.0)
        print(
            f"export {fmt} (read included): {s:.2f} s for {frames[-1].t:.1f} s of session: "
            f"{per_hour / 60:.1f} min per session-hour (linear extrapolation)"
        )
    del session


if __name__ == "__main__":
    main()
