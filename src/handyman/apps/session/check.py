"""``handyman session check``: timestamps, rates, channel consistency and the library.

Each problem is a :class:`Finding`; ``error`` findings make the check fail, ``warning``
ones (a recorder that fell behind but dropped nothing) are reported.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...edges.session import FORMAT, FORMAT_VERSION, Session

__all__ = ["DRIFT_TOLERANCE", "Finding", "check_session"]

#: Largest relative difference allowed between the recorded glove rate and the file's
#: own timing (frame times against the declared rate; read times against frame times
#: at the recorded speed), overall and over any window of :data:`DRIFT_WINDOW` frames.
DRIFT_TOLERANCE = 0.02
DRIFT_WINDOW = 450  # frames: 5 s at 90 Hz
PACE_BLOCK = 45  # frames: the median read lag of a block is a window's end
#: A frame read this much later than its block's median lag is reported (a stall).
STALL_WARNING = 0.050  # s


@dataclass(frozen=True)
class Finding:
    """One problem: ``level`` (``error`` or ``warning``), where, and what."""

    level: str
    where: str
    message: str

    def __str__(self) -> str:
        return f"{self.level}: {self.where}: {self.message}"


def _monotonic(session: Session, out: list[Finding]) -> None:
    for topic, msgs in session.channels.items():
        t = np.array([m.log_time for m in msgs], dtype=np.int64)
        back = np.flatnonzero(np.diff(t) < 0)
        if back.size:
            i = int(back[0]) + 1
            out.append(
                Finding(
                    "error",
                    topic,
                    f"log time goes back at message {i} ({(t[i - 1] - t[i]) / 1e6:.3f} ms); "
                    f"{back.size} times in all",
                )
            )
        frames = [m.data.get("frame") for m in msgs if isinstance(m.data, dict)]
        if frames and frames[0] is not None:
            f = np.array(frames)
            if np.any(np.diff(f) != 1):
                i = int(np.flatnonzero(np.diff(f) != 1)[0]) + 1
                out.append(Finding("error", topic, f"frame numbers jump from {f[i - 1]} to {f[i]}"))


def _drift(session: Session, out: list[Finding]) -> None:
    master = session.info.get("master", {})
    rate = float(master.get("rate", 0) or 0)
    speed = float(master.get("speed", 0) or 0)
    glove = session.messages("/glove/raw")
    if len(glove) < 3 or rate <= 0:
        return
    t = np.array([m.data["t"] for m in glove])  # (n,) glove time, s
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        out.append(Finding("error", "/glove/raw", f"frame time not increasing at frame {i}"))
        return
    period = float(np.median(np.diff(t)))
    if abs(period * rate - 1.0) > DRIFT_TOLERANCE:
        out.append(
            Finding(
                "error",
                "/glove/raw",
                f"frames come every {period * 1e3:.3f} ms; the declared rate {rate:g} Hz "
                f"means {1e3 / rate:.3f} ms",
            )
        )
    if speed <= 0:
        return  # played as fast as possible: read times follow the machine, not the glove
    read = np.array([m.log_time for m in glove], dtype=np.int64) / 1e9  # (n,) s
    _pace(read - read[0] - (t - t[0]) / speed, t, speed, out)


def _pace(lag: np.ndarray, t: np.ndarray, speed: float, out: list[Finding]) -> None:
    """Read times against glove times: a sustained lag is an error, a caught-up stall a
    warning.

    ``lag`` (n,) is how late each frame was read, s, against the first. The source paces
    frames on absolute due times, so a moment the machine stalls makes a few frames late
    and the next ones catch up; only a lag that grows from block to block means the loop
    or recorder did not keep the rate. Each end of a window is the median lag of a
    :data:`PACE_BLOCK`-frame block, which a stall shorter than half a block cannot move.
    """
    n = len(lag)
    block = min(PACE_BLOCK, max(1, n // 4))
    starts = np.arange(0, n - block + 1, block)  # (k,) block starts
    level = np.array([np.median(lag[i : i + block]) for i in starts])  # (k,) s
    mid = t[starts + block // 2]  # (k,) glove time of each block
    span = max(1, DRIFT_WINDOW // block)
    pairs = [(0, len(starts) - 1)] + [(k, k + span) for k in range(len(starts) - span)]
    worst = (0.0, 0, 0)
    for a, b in pairs:
        expected = (mid[b] - mid[a]) / speed
        ratio = (level[b] - level[a]) / expected if expected > 0 else 0.0
        if abs(ratio) > abs(worst[0]):
            worst = (ratio, a, b)
    ratio, a, b = worst
    if abs(ratio) > DRIFT_TOLERANCE:
        slow = "slower" if ratio > 0 else "faster"
        first, last = int(starts[a]), int(starts[b]) + block - 1
        out.append(
            Finding(
                "error",
                "/glove/raw",
                f"frames {first}..{last} were read {abs(ratio) * 100:.1f}% {slow} than their "
                f"glove times at speed {speed:g}: the loop or recorder did not keep the "
                "glove's rate",
            )
        )
        return
    late = lag - level[np.minimum(np.arange(n) // block, len(level) - 1)]  # (n,) s
    i = int(np.argmax(late))
    if late[i] > STALL_WARNING:
        out.append(
            Finding(
                "warning",
                "/glove/raw",
                f"frame {i} was read {late[i] * 1e3:.0f} ms late and the next frames caught "
                "up (the machine stalled; the rate was kept)",
            )
        )


def _consistency(session: Session, out: list[Finding]) -> None:
    counts = {t: len(m) for t, m in session.channels.items()}
    if "master" in session.info.get("sides", []):
        per_glove = ("/glove/raw", "/master/features", "/master/recognition")
        per_frame = ("/master/state", "/link/sent", "/master/timing", "/master/task_command")
        for group in (per_glove, per_frame):
            have = {t: counts.get(t, 0) for t in group}
            if len(set(have.values())) > 1:
                text = ", ".join(f"{t} {n}" for t, n in have.items())
                out.append(Finding("error", "channels", f"counts differ: {text}"))
        if counts.get("/master/state", 0) < counts.get("/glove/raw", 0):
            out.append(Finding("error", "channels", "fewer master states than glove frames"))
    if "slave" in session.info.get("sides", []) and "master" in session.info.get("sides", []):
        sent = sum(1 for m in session.messages("/link/sent") if m.data["ok"])
        received = counts.get("/link/received", 0)
        if received > sent:
            out.append(
                Finding(
                    "error", "/link/received", f"{received} datagrams received, only {sent} sent"
                )
            )


def _library(session: Session, out: list[Finding]) -> None:
    master = session.info.get("master")
    if master is None:
        return
    blob = session.attachments.get("library.toml")
    if blob is None:
        out.append(Finding("error", "library.toml", "the gesture library is not in the file"))
        return
    digest = hashlib.sha256(blob).hexdigest()
    if digest != master.get("library_sha256"):
        out.append(
            Finding(
                "error",
                "library.toml",
                f"content hash {digest[:12]}… differs from the recorded "
                f"{str(master.get('library_sha256'))[:12]}…",
            )
        )


def _recorders(session: Session, out: list[Finding]) -> None:
    for name, meta in session.metadata.items():
        if name.startswith("handyman.recorder.") and meta.get("behind_events", 0):
            out.append(
                Finding(
                    "warning",
                    name,
                    f"fell behind {meta['behind_events']} times (at most {meta['max_backlog']} "
                    "records queued); nothing was dropped",
                )
            )
        if name.startswith("handyman.recorder.") and meta.get("dropped", 0):
            out.append(Finding("error", name, f"{meta['dropped']} records dropped"))


def check_session(session: Session) -> list[Finding]:
    """Every problem found in ``session`` (empty: it passes)."""
    out: list[Finding] = []
    info: dict[str, Any] = session.info
    if info.get("format") != FORMAT or str(info.get("version")) != FORMAT_VERSION:
        out.append(
            Finding(
                "error",
                "metadata",
                f"format {info.get('format')}/{info.get('version')}, this version reads "
                f"{FORMAT}/{FORMAT_VERSION}",
            )
        )
    _monotonic(session, out)
    _drift(session, out)
    _consistency(session, out)
    _library(session, out)
    _recorders(session, out)
    return out
