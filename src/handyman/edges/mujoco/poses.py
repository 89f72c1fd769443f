"""The simulated scene's poses over time, kept for pictures drawn afterwards: ``handyman
slave --robot sim --poses FILE.npz`` (what the demo's animation is rendered from).

:class:`PoseRecorder` is a :meth:`SimRobot.add_observer` hook: every ``1/rate`` s of
simulated time it copies ``qpos`` (the hand's joints and the objects' free joints; the
carriers that hold objects have no geometry, so ``qpos`` is the whole picture) with the
slave's clock. :meth:`PoseRecorder.save` writes them as ``.npz``:

* ``t``: ``(k,)`` seconds on the slave's clock (as the ``t`` of its log) when the
  simulation reached the pose;
* ``sim_t``: ``(k,)`` the simulation's own time;
* ``qpos``: ``(k, nq)`` the model's ``qpos``.

:func:`load_poses` reads such a file back.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ...errors import HandymanError

if TYPE_CHECKING:
    from .sim import SimRobot

__all__ = ["PoseRecorder", "Poses", "load_poses"]


@dataclass(frozen=True)
class Poses:
    """Poses of a run (see the module docstring for the fields)."""

    t: NDArray[np.float64]  # (k,)
    sim_t: NDArray[np.float64]  # (k,)
    qpos: NDArray[np.float64]  # (k, nq)


class PoseRecorder:
    """Copies the scene's ``qpos`` ``rate`` times per simulated second.

    Args:
        robot: the simulation to watch.
        rate: poses per second of simulated time.
        start: the slave clock's zero (``time.monotonic()`` at the slave's start).
    """

    def __init__(self, robot: SimRobot, rate: float, start: float) -> None:
        if rate <= 0:
            raise ValueError(f"rate must be > 0, got {rate}")
        self._start = start
        self._t: list[float] = []
        self._sim_t: list[float] = []
        self._qpos: list[NDArray[np.float64]] = []
        robot.add_observer(self._take, 1.0 / rate)

    def _take(self, robot: SimRobot) -> None:
        self._t.append(time.monotonic() - self._start)
        self._sim_t.append(robot.time)
        self._qpos.append(robot.data.qpos.copy())

    def __len__(self) -> int:
        return len(self._t)

    def save(self, path: str | Path) -> Path:
        """Write the poses so far as ``.npz``; returns the path.

        Raises:
            HandymanError: the file cannot be written.
        """
        out = Path(path)
        qpos = np.array(self._qpos, dtype=np.float64)
        try:
            with out.open("wb") as f:
                np.savez(
                    f,
                    t=np.array(self._t, dtype=np.float64),
                    sim_t=np.array(self._sim_t, dtype=np.float64),
                    qpos=qpos.reshape(len(self._qpos), -1),
                )
        except OSError as exc:
            raise HandymanError(f"cannot write {out}: {exc.strerror}") from None
        return out


def load_poses(path: str | Path) -> Poses:
    """The poses in a file of :meth:`PoseRecorder.save`.

    Raises:
        HandymanError: not such a file (names the file and what is wrong).
    """
    p = Path(path)
    try:
        with np.load(p) as z:
            poses = Poses(
                t=np.asarray(z["t"], dtype=np.float64),
                sim_t=np.asarray(z["sim_t"], dtype=np.float64),
                qpos=np.asarray(z["qpos"], dtype=np.float64),
            )
    except (OSError, ValueError, KeyError) as exc:
        raise HandymanError(f"{p}: not a poses file ({exc})") from None
    if poses.qpos.ndim != 2 or not (len(poses.t) == len(poses.sim_t) == len(poses.qpos)):
        raise HandymanError(f"{p}: t, sim_t and qpos differ in length")
    return poses
