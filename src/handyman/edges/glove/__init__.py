"""Glove input: the CyberGlove, its recordings, NinaPro files and a virtual operator.

One function, :func:`open_glove`, turns a URL into a :class:`GloveSource`: a context
manager and iterator of :class:`GloveFrame`, with ``sensors``, ``rate``, ``stats`` and
``close()``. The schemes (``docs/glove.md`` is the reference)::

    serial:///dev/ttyUSB0?baud=115200&sensors=22&mode=stream&rate=90&status=0&timeout=1
    replay://FILE.csv?speed=1.0
    ninapro://FILE.mat?speed=1.0&rate=90&label=restimulus
    sim://SCENARIO?seed=0&subject=0&mode=3&speed=0&fit=1&button=0
        (also stroke_speed=COUNTS/S, amplitude=COUNTS, minutes=M)

A relative path follows ``://`` directly (``replay://rec.csv``), an absolute one takes a
third slash (``replay:///tmp/rec.csv``). Optional packages (pyserial, scipy) are imported
only by the scheme that needs them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast
from urllib.parse import unquote, urlsplit

from ...core.frame import GloveFrame
from ...core.sensors import SENSORS_18, SENSORS_22, THESIS_SENSORS, sensor_names
from ...errors import SourceURLError
from .recording import Recording, read_recording, write_recording
from .source import ArraySource, Clock, GloveSource, GloveStats, SystemClock

__all__ = [
    "SCHEMES",
    "SENSORS_18",
    "SENSORS_22",
    "THESIS_SENSORS",
    "ArraySource",
    "Clock",
    "GloveFrame",
    "GloveSource",
    "GloveStats",
    "Recording",
    "SystemClock",
    "open_glove",
    "read_recording",
    "sensor_names",
    "write_recording",
]


class _Instantly:
    """A clock that never waits: sources behind it run as fast as they are read."""

    def now(self) -> float:
        return 0.0

    def sleep(self, seconds: float) -> None:
        return None


def _params(url: str, query: str, allowed: dict[str, Callable[[str], object]]) -> dict[str, object]:
    out: dict[str, object] = {}
    for item in filter(None, query.split("&")):
        key, sep, text = item.partition("=")
        key = unquote(key)
        if key not in allowed:
            names = ", ".join(allowed) or "none"
            raise SourceURLError(f"{url}: unknown parameter {key!r} (this scheme takes: {names})")
        if not sep:
            raise SourceURLError(f"{url}: parameter {key!r} has no value ({key}=...)")
        if key in out:
            raise SourceURLError(f"{url}: parameter {key!r} given twice")
        try:
            out[key] = allowed[key](unquote(text))
        except ValueError as exc:
            raise SourceURLError(f"{url}: parameter {key}={text!r}: {exc}") from None
    return out


def _number(
    kind: type, low: float | None = None, *, above: bool = False
) -> Callable[[str], object]:
    def parse(text: str) -> object:
        try:
            value = kind(text)
        except ValueError:
            raise ValueError(f"not {'an integer' if kind is int else 'a number'}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError("not a finite number")
        if low is not None and (value <= low if above else value < low):
            raise ValueError(f"must be {'>' if above else '>='} {low:g}")
        return value

    return parse


def _choice(*options: str) -> Callable[[str], object]:
    def parse(text: str) -> object:
        if text not in options:
            raise ValueError(f"must be one of {', '.join(options)}")
        return text

    return parse


def _flag(text: str) -> bool:
    if text not in ("0", "1"):
        raise ValueError("must be 0 or 1")
    return text == "1"


def _sensors(text: str) -> int:
    if text not in ("18", "22"):
        raise ValueError("must be 18 or 22")
    return int(text)


_SPEED = _number(float, 0.0)
_RATE = _number(float, 0.0, above=True)

SCHEMES = ("serial", "replay", "ninapro", "sim")


def open_glove(
    url: str, *, clock: Clock | None = None, paced: bool = True, speed: float | None = None
) -> GloveSource:
    """Open the glove source named by ``url``.

    Args:
        url: ``serial://``, ``replay://``, ``ninapro://`` or ``sim://`` (module docstring).
        clock: the pacing clock of replay/ninapro/sim sources (default: the real one).
        paced: False makes replay/ninapro/sim sources ignore ``speed`` and run as fast
            as they are read (the emulator paces frames itself).
        speed: the pace of a replay/ninapro/sim source in place of the URL's ``speed=``
            and the scheme's default (1 for replay and ninapro, 0 for sim): 1 real time,
            2 twice as fast, 0 as fast as frames are read. A serial glove is paced by the
            device and ignores it.

    Raises:
        SourceURLError: naming the part of the URL that is wrong.
        GloveDisconnected: a serial glove cannot be opened or does not answer.
        RecordingError: a replay or NinaPro file is malformed.
        ScenarioError: a scenario file is malformed.
    """
    scheme, sep, _ = url.partition("://")
    if not sep:
        raise SourceURLError(
            f"{url!r} is not a glove URL: expected SCHEME://..., "
            f"with SCHEME one of {', '.join(SCHEMES)}"
        )
    if scheme not in SCHEMES:
        raise SourceURLError(f"{url}: unknown scheme {scheme!r} (known: {', '.join(SCHEMES)})")
    parts = urlsplit(url)
    if parts.fragment:
        raise SourceURLError(f"{url}: unexpected fragment '#{parts.fragment}'")
    target = unquote(parts.netloc + parts.path)
    if not target:
        what = {"serial": "a device path", "sim": "a scenario name or file"}.get(scheme, "a file")
        raise SourceURLError(f"{url}: missing {what} after '{scheme}://'")
    pacing = clock if paced else _Instantly()

    def pace(p: dict[str, object], default: float) -> float:
        return speed if speed is not None else _float(p, "speed", default)

    if scheme == "serial":
        p = _params(
            url,
            parts.query,
            {
                "baud": _number(int, 0, above=True),
                "sensors": _sensors,
                "mode": _choice("stream", "poll"),
                "rate": _RATE,
                "status": _flag,
                "timestamp": _flag,
                "filter": _flag,
                "timeout": _RATE,
            },
        )
        from .serial import SerialGlove

        return SerialGlove(url, target, **p)  # type: ignore[arg-type]  # values typed by _params

    if scheme == "replay":
        p = _params(url, parts.query, {"speed": _SPEED})
        recording = read_recording(target)
        return ArraySource(url, recording, speed=pace(p, 1.0), clock=pacing)

    if scheme == "ninapro":
        p = _params(
            url,
            parts.query,
            {
                "speed": _SPEED,
                "rate": _RATE,
                "label": _choice("restimulus", "stimulus", "rerepetition", "repetition"),
            },
        )
        from .ninapro import load_ninapro

        label = str(p.get("label", "restimulus"))
        recording = load_ninapro(target, rate=_float(p, "rate", 90.0), label=label)
        return ArraySource(url, recording, speed=pace(p, 1.0), clock=pacing)

    p = _params(
        url,
        parts.query,
        {
            "seed": _number(int, 0),
            "subject": _number(int, 0),
            "mode": _choice("2", "3", "5"),
            "speed": _SPEED,
            "rate": _RATE,
            "fit": _number(float, 0.0),
            "stroke_speed": _RATE,
            "amplitude": _RATE,
            "button": _flag,
            "minutes": _RATE,
        },
    )
    from ...sim.operator import MAX_FIT, N_SUBJECTS, simulate
    from ...sim.scenarios import resolve_scenario

    subject = int(_float(p, "subject", 0))
    if subject >= N_SUBJECTS:
        raise SourceURLError(
            f"{url}: parameter subject={subject}: the built-in subjects are 0..{N_SUBJECTS - 1}"
        )
    fit = _float(p, "fit", 1.0)
    if fit > MAX_FIT:
        raise SourceURLError(f"{url}: parameter fit={fit:g}: must be <= {MAX_FIT:g}")
    scenario = resolve_scenario(target, url=url)
    recording = simulate(
        scenario,
        subject=subject,
        seed=int(_float(p, "seed", 0)),
        mode=int(str(p.get("mode", "3"))),
        rate=_float(p, "rate", 90.0),
        url=url,
        fit=fit,
        stroke_speed=_optional(p, "stroke_speed"),
        amplitude=_optional(p, "amplitude"),
        button=bool(p.get("button", False)),
        minutes=_optional(p, "minutes"),
    )
    return ArraySource(url, recording, speed=pace(p, 0.0), clock=pacing)


def _float(params: dict[str, object], key: str, default: float) -> float:
    return float(cast(float, params.get(key, default)))  # _params converted it


def _optional(params: dict[str, object], key: str) -> float | None:
    return None if key not in params else _float(params, key, 0.0)
