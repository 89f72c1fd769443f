"""The CyberGlove's sensors: names, wire order, and the thesis's twelve.

A 22-sensor CyberGlove sends its sensors in the order below (the public drivers' order,
``docs/glove.md`` cites them); an 18-sensor glove sends the same list without the four
finger DIP sensors. Every raw value is an 8-bit count in 1..254: 0 is reserved by the
protocol (it terminates frames), 255 is never sent. Flexing a finger raises its counts;
the thumb sensors run the other way.

The thesis uses twelve of the sensors (Table 2.1): ten joint angles and the two wrist
sensors, whose rates only are FIS inputs. :data:`THESIS_SENSORS` maps its names to ours.
"""

from __future__ import annotations

__all__ = [
    "RAW_MAX",
    "RAW_MIN",
    "SENSORS_18",
    "SENSORS_22",
    "SENSOR_COUNTS",
    "THESIS_SENSORS",
    "sensor_index",
    "sensor_names",
]

RAW_MIN = 1  # smallest count a glove sends (0 is the frame terminator)
RAW_MAX = 254  # largest count a glove sends

SENSORS_22: tuple[str, ...] = (
    "ThumbRotate",  # thumb CMC roll, across the palm
    "ThumbMCP",
    "ThumbIP",
    "ThumbAb",  # thumb-index abduction
    "IndexMCP",
    "IndexPIP",
    "IndexDIP",
    "MiddleMCP",
    "MiddlePIP",
    "MiddleDIP",
    "MiddleIndexAb",
    "RingMCP",
    "RingPIP",
    "RingDIP",
    "RingMiddleAb",
    "PinkieMCP",
    "PinkiePIP",
    "PinkieDIP",
    "PinkieRingAb",
    "PalmArch",
    "WristPitch",  # flexion/extension
    "WristYaw",  # abduction/adduction (radial/ulnar deviation)
)

_DIP = ("IndexDIP", "MiddleDIP", "RingDIP", "PinkieDIP")
SENSORS_18: tuple[str, ...] = tuple(s for s in SENSORS_22 if s not in _DIP)

SENSOR_COUNTS = (18, 22)

# Thesis variable → glove sensor. Table 2.1's numbers 1, 2, 5, 6, 8, 9, 12, 13, 16, 17,
# 21, 22 (1-based, 22-sensor order); its name column is shifted from 16 on, see
# docs/thesis-notes.md. P3 ("wrist arch") is the wrist abduction sensor: it drives
# Y-translation, which §2.2 ties to wrist abduction/adduction.
THESIS_SENSORS: dict[str, str] = {
    "TBase": "ThumbRotate",
    "TProx": "ThumbMCP",
    "IBase": "IndexMCP",
    "IProx": "IndexPIP",
    "MBase": "MiddleMCP",
    "MProx": "MiddlePIP",
    "RBase": "RingMCP",
    "RProx": "RingPIP",
    "PBase": "PinkieMCP",
    "PProx": "PinkiePIP",
    "P2": "WristPitch",
    "P3": "WristYaw",
}


def sensor_names(count: int) -> tuple[str, ...]:
    """The sensor names, in wire order, of a glove with ``count`` sensors (18 or 22).

    Raises:
        ValueError: for any other count.
    """
    if count == 22:
        return SENSORS_22
    if count == 18:
        return SENSORS_18
    raise ValueError(f"a CyberGlove has 18 or 22 sensors, not {count}")


def sensor_index(name: str, count: int = 22) -> int:
    """The 0-based wire position of sensor ``name`` (a glove or a thesis name).

    Raises:
        KeyError: the name is unknown, or the sensor is not fitted to an 18-sensor glove.
    """
    names = sensor_names(count)
    glove_name = THESIS_SENSORS.get(name, name)
    try:
        return names.index(glove_name)
    except ValueError:
        raise KeyError(
            f"no sensor {name!r} on a {count}-sensor glove (sensors: {', '.join(names)})"
        ) from None
