"""``handyman session export``: sessions as a learning dataset (LeRobot v2 or HDF5), or
their ROS 2 channels as ROS 2 bags (:mod:`.rosbag`).

One session is one episode. Rows are on the glove's time: at the glove's own rate one row
per glove frame (the recorded values exactly); at another ``rate`` (``resample``) the
latest frame at or before each row's time (zero-order hold, never interpolated). The
slave's channels (joint targets, object pose) are taken on the session time base: the
latest message at or before the row's glove-read time, NaN before the first one.

Columns (LeRobot names; HDF5 uses the part after the dot under ``obs/``):

* ``observation.glove`` (22,) raw counts; ``observation.state``: the same (the operator's
  hand is the state a retargeting policy sees); ``observation.features`` (22,);
  ``observation.object_pose`` (7,) x, y, z (m), qx, qy, qz, qw, when recorded.
* ``action`` (7,) the task command sent, XR..PG in deg and mm; ``action.task_state``:
  the master state's index in ``meta/info.json``'s ``task_states``;
  ``action.joint_targets`` (15,) rad, when recorded.
* ``timestamp`` (s from the episode's first row), ``frame_index``, ``episode_index``,
  ``index``, ``task_index``, ``next.done``.

Rates are never mixed silently: a session whose glove rate is not the dataset's is
refused unless ``resample`` is asked for.

With ``video`` (LeRobot only) every episode also gets the hand's camera as an MP4,
rendered again from its scene poses (:mod:`.video`): ``observation.images.front``.
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.master.machine import MasterState
from ...core.vocabulary import Dof
from ...errors import HandymanError

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ...edges.session import Session

__all__ = ["FORMATS", "TASK_STATES", "Episode", "episode", "export_sessions"]

FORMATS = ("lerobot", "hdf5", "rosbag2")
#: ``action.task_state`` indexes this list.
TASK_STATES: tuple[str, ...] = tuple(s.value for s in MasterState)
_DOFS = tuple(d.value for d in Dof)
CHUNKS_SIZE = 1000  # LeRobot v2: episodes per data chunk folder


@dataclass(frozen=True)
class Episode:
    """One session's rows.

    Attributes:
        source: the session file.
        rate: rows per second.
        columns: name → array, batch first (``(n,)`` or ``(n, k)``).
        channels: the optional channels present (``object_pose``, ``joint_targets``).
        joint_names: names of the joint-target columns (empty without them).
        at: ``(n,)`` each row's glove-read time, ns on the session base (where the slave's
            channels are taken).
    """

    source: str
    rate: float
    columns: dict[str, NDArray[Any]]
    channels: tuple[str, ...]
    joint_names: tuple[str, ...]
    at: NDArray[np.int64]

    @property
    def length(self) -> int:
        """Rows."""
        return len(self.columns["timestamp"])


def _hold(times: NDArray[np.int64], at: NDArray[np.int64], values: NDArray[Any]) -> NDArray[Any]:
    """Values (m, k) stamped ``times`` (m,) held at ``at`` (n,): the latest at or before,
    NaN before the first."""
    i = np.searchsorted(times, at, side="right") - 1  # (n,)
    out = values[np.clip(i, 0, None)].astype(np.float64)
    out[i < 0] = np.nan
    return out


def episode(session: Session, rate: float | None = None, *, resample: bool = False) -> Episode:
    """The rows of ``session`` at ``rate`` (default: its glove rate).

    Raises:
        HandymanError: no master side or no glove frames; ``rate`` differs from the
            session's glove rate without ``resample``.
    """
    master = session.info.get("master")
    glove = session.messages("/glove/raw")
    if master is None or not glove:
        raise HandymanError(f"{session.path}: no glove frames to export (no master side)")
    own = float(master["rate"])
    rate = own if rate is None else float(rate)
    if abs(rate - own) > 1e-9 and not resample:
        raise HandymanError(
            f"{session.path}: recorded at {own:g} Hz, the dataset is at {rate:g} Hz: "
            "pass --resample to resample it (rates are never mixed)"
        )
    t = np.array([m.data["t"] for m in glove])  # (f,) glove time, s
    read = np.array([m.log_time for m in glove], dtype=np.int64)  # (f,) session ns
    if abs(rate - own) <= 1e-9:
        rows = np.arange(len(t))
        stamps = t - t[0]
    else:
        stamps = np.arange(0.0, t[-1] - t[0] + 1e-9, 1.0 / rate)  # (n,)
        rows = np.searchsorted(t - t[0], stamps + 1e-9, side="right") - 1
    frames = [glove[i].data["frame"] for i in rows]
    raw = np.array([m.data["values"] for m in glove], dtype=np.float32)[rows]
    feats = {m.data["frame"]: m.data["values"] for m in session.messages("/master/features")}
    states = {m.data["frame"]: m.data for m in session.messages("/master/state")}
    cols: dict[str, NDArray[Any]] = {
        "observation.glove": raw,
        "observation.state": raw.copy(),
        "observation.features": np.array([feats[f] for f in frames], dtype=np.float64),
        "action": np.array(
            [[states[f]["task"][d] for d in _DOFS] for f in frames], dtype=np.float64
        ),
        "action.task_state": np.array(
            [TASK_STATES.index(states[f]["state"]) for f in frames], dtype=np.int64
        ),
    }
    at = read[rows]
    channels: list[str] = []
    names: tuple[str, ...] = ()
    joints = session.messages("/slave/joint_targets")
    if joints:
        channels.append("joint_targets")
        names = tuple(joints[0].data["name"])
        jt = np.array([m.log_time for m in joints], dtype=np.int64)
        order = np.argsort(jt, kind="stable")
        q = np.array([m.data["position"] for m in joints])[order]
        cols["action.joint_targets"] = _hold(jt[order], at, q)
    poses = session.messages("/slave/object_pose")
    if poses:
        channels.append("object_pose")
        pt = np.array([m.log_time for m in poses], dtype=np.int64)
        order = np.argsort(pt, kind="stable")
        p = np.array(
            [
                [
                    m.data["pose"]["position"]["x"],
                    m.data["pose"]["position"]["y"],
                    m.data["pose"]["position"]["z"],
                    m.data["pose"]["orientation"]["x"],
                    m.data["pose"]["orientation"]["y"],
                    m.data["pose"]["orientation"]["z"],
                    m.data["pose"]["orientation"]["w"],
                ]
                for m in poses
            ]
        )[order]
        cols["observation.object_pose"] = _hold(pt[order], at, p)
    n = len(rows)
    cols["timestamp"] = stamps.astype(np.float32)
    cols["frame_index"] = np.arange(n, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    done[-1] = True
    cols["next.done"] = done
    return Episode(str(session.path), rate, cols, tuple(channels), names, at)


def _consistent(episodes: list[Episode]) -> None:
    names = {e.joint_names for e in episodes if e.joint_names}
    if len(names) > 1:
        raise HandymanError(
            "the sessions' joint targets name different joints (different hands): "
            "export them as separate datasets"
        )


def _feature(arr: NDArray[Any], names: list[str] | None = None) -> dict[str, Any]:
    shape = [1] if arr.ndim == 1 else list(arr.shape[1:])
    return {"dtype": str(arr.dtype), "shape": shape, "names": names}


def _names(key: str, e: Episode) -> list[str] | None:
    from ...core.sensors import sensor_names

    if key in ("observation.glove", "observation.state"):
        return list(sensor_names(e.columns[key].shape[1]))
    if key == "action":
        return list(_DOFS)
    if key == "action.joint_targets":
        return list(e.joint_names)
    if key == "observation.object_pose":
        return ["x", "y", "z", "qx", "qy", "qz", "qw"]
    return None


def _union(episodes: list[Episode]) -> dict[str, tuple[int, ...]]:
    """Every column any episode has, with its per-row shape."""
    keys: dict[str, tuple[int, ...]] = {}
    for e in episodes:
        for k, v in e.columns.items():
            keys.setdefault(k, tuple(v.shape[1:]))
    return keys


def _filled(e: Episode, keys: dict[str, tuple[int, ...]]) -> dict[str, NDArray[Any]]:
    """``e``'s columns, NaN for an optional channel it does not have."""
    out = dict(e.columns)
    for k, shape in keys.items():
        if k not in out:
            out[k] = np.full((e.length, *shape), np.nan)
    return out


def _pyarrow() -> Any:
    """``pyarrow`` and ``pyarrow.parquet``, or a one-line error saying why not."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # missing, or built for another NumPy
        raise HandymanError(
            f"--format lerobot needs pyarrow (pip install 'handyman[session]'): {exc}"
        ) from None
    return pa, pq


#: The video's column in LeRobot's features (``observation.images.<camera>``).
VIDEO_KEY = "observation.images.front"
VIDEO_PATH = "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"


def _write_videos(sessions: list[Session], episodes: list[Episode], out: Path) -> None:
    from .video import write_video

    for i, (s, e) in enumerate(zip(sessions, episodes, strict=True)):
        rel = VIDEO_PATH.format(
            episode_chunk=i // CHUNKS_SIZE, video_key=VIDEO_KEY, episode_index=i
        )
        video = write_video(s, e.at, out / rel, e.rate)
        if video.frames != e.length:  # one frame per row, or the dataset is wrong
            raise HandymanError(f"{video.path}: {video.frames} frames for {e.length} rows")


def _write_lerobot(
    episodes: list[Episode], out: Path, rate: float, tasks: list[str], *, video: bool
) -> None:
    pa, pq = _pyarrow()

    keys = _union(episodes)
    index = 0
    meta_eps = []
    for i, e in enumerate(episodes):
        cols = _filled(e, keys)
        n = e.length
        cols["episode_index"] = np.full(n, i, dtype=np.int64)
        cols["index"] = np.arange(index, index + n, dtype=np.int64)
        cols["task_index"] = np.full(n, tasks.index(_task(e)), dtype=np.int64)
        index += n
        arrays = {}
        for k, v in cols.items():
            arrays[k] = pa.array(list(v)) if v.ndim > 1 else pa.array(v)
        path = out / "data" / f"chunk-{i // CHUNKS_SIZE:03d}" / f"episode_{i:06d}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table(arrays), path)
        meta_eps.append(
            {
                "episode_index": i,
                "tasks": [_task(e)],
                "length": n,
                "source": e.source,
                "channels": list(e.channels),
            }
        )
    first = _filled(episodes[0], keys)
    features = {k: _feature(first[k], _names(k, episodes[0])) for k in first}
    for k, dtype in (("episode_index", "int64"), ("index", "int64"), ("task_index", "int64")):
        features[k] = {"dtype": dtype, "shape": [1], "names": None}
    if video:
        from .video import video_feature

        features[VIDEO_KEY] = video_feature(rate)
    info = {
        "codebase_version": "v2.0",
        "robot_type": "handyman-hand15",
        "total_episodes": len(episodes),
        "total_frames": index,
        "total_tasks": len(tasks),
        "total_videos": len(episodes) if video else 0,
        "total_chunks": (len(episodes) - 1) // CHUNKS_SIZE + 1,
        "chunks_size": CHUNKS_SIZE,
        "fps": rate,
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
        "video_path": VIDEO_PATH if video else None,
        "features": features,
        "task_states": list(TASK_STATES),
        "units": {"action": "deg (XR, YR, ZR), mm (XT, YT, ZT, PG)", "joint_targets": "rad"},
    }
    meta = out / "meta"
    meta.mkdir(parents=True, exist_ok=True)
    (meta / "info.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    (meta / "episodes.jsonl").write_text(
        "".join(json.dumps(m) + "\n" for m in meta_eps), encoding="utf-8"
    )
    (meta / "tasks.jsonl").write_text(
        "".join(json.dumps({"task_index": i, "task": t}) + "\n" for i, t in enumerate(tasks)),
        encoding="utf-8",
    )
    stats = {}
    all_cols = [_filled(e, keys) for e in episodes]
    for k in keys:
        v = np.concatenate([c[k] for c in all_cols]).astype(np.float64)
        with warnings.catch_warnings():  # a column with no value at all: null
            warnings.simplefilter("ignore", RuntimeWarning)
            stats[k] = {
                name: _nulls(fn(v, axis=0))
                for name, fn in (
                    ("mean", np.nanmean),
                    ("std", np.nanstd),
                    ("min", np.nanmin),
                    ("max", np.nanmax),
                )
            }
    (meta / "stats.json").write_text(json.dumps(stats) + "\n", encoding="utf-8")


def _nulls(x: NDArray[np.float64]) -> Any:
    """``x`` as JSON values, NaN as null (JSON has no NaN)."""
    if x.ndim == 0:
        return None if np.isnan(x) else float(x)
    return [_nulls(v) for v in x]


def _task(e: Episode) -> str:
    return f"teleoperation session {Path(e.source).stem}"


def _write_hdf5(episodes: list[Episode], out: Path, rate: float) -> Path:
    import h5py

    keys = _union(episodes)
    path = out / "dataset.hdf5"
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        total = 0
        for i, e in enumerate(episodes):
            cols = _filled(e, keys)
            g = data.create_group(f"demo_{i}")
            obs = g.create_group("obs")
            for k, v in cols.items():
                if k.startswith("observation."):
                    obs.create_dataset(k.removeprefix("observation."), data=v)
            g.create_dataset("actions", data=cols["action"])
            g.create_dataset("task_state", data=cols["action.task_state"])
            if "action.joint_targets" in cols:
                g.create_dataset("joint_targets", data=cols["action.joint_targets"])
            g.create_dataset("timestamps", data=cols["timestamp"])
            g.create_dataset("dones", data=cols["next.done"].astype(np.uint8))
            g.attrs["num_samples"] = e.length
            g.attrs["source"] = e.source
            g.attrs["channels"] = json.dumps(list(e.channels))
            total += e.length
        data.attrs["total"] = total
        data.attrs["rate"] = rate
        data.attrs["env_args"] = json.dumps(
            {
                "env_name": "handyman-hand15",
                "type": "handyman",
                "actions": list(_DOFS),
                "units": "deg (XR, YR, ZR), mm (XT, YT, ZT, PG); joint targets rad",
                "task_states": list(TASK_STATES),
                "joint_names": list(episodes[0].joint_names),
            }
        )
    return path


def export_sessions(
    sessions: list[Session],
    fmt: str,
    out: str | os.PathLike[str],
    *,
    rate: float | None = None,
    resample: bool = False,
    video: bool = False,
) -> Path:
    """Write ``sessions`` as one dataset in ``out``; returns the dataset's path.
    ``video``: also the hand's camera per episode (LeRobot only).

    Raises:
        HandymanError: an unknown format, mixed rates without ``resample``, a session
            without glove frames, sessions of different hands, or ``video`` with HDF5 or
            with a session that has no scene poses.
    """
    if fmt not in FORMATS:
        raise HandymanError(f"--format {fmt}: one of {', '.join(FORMATS)}")
    if video and fmt != "lerobot":
        raise HandymanError("--video goes with --format lerobot")
    if fmt == "rosbag2":  # the recorded messages as they are: no rows, no rate
        if rate is not None or resample:
            raise HandymanError("--rate and --resample do not go with --format rosbag2")
        from .rosbag import write_rosbag2

        dest = Path(out)
        if len(sessions) == 1:
            return write_rosbag2(sessions[0], dest)
        stems = [s.path.stem for s in sessions]
        if len(set(stems)) < len(stems):
            raise HandymanError(
                "--format rosbag2 names each bag after its session file: "
                "give sessions with different file names"
            )
        for s in sessions:
            write_rosbag2(s, dest / s.path.stem)
        return dest
    if video:
        from .video import scene_hand

        for s in sessions:  # every episode has its video, or none does: refuse first
            scene_hand(s)
    if rate is None:
        rate = float(sessions[0].info.get("master", {}).get("rate", 0) or 0) or None
    episodes = [episode(s, rate, resample=resample) for s in sessions]
    _consistent(episodes)
    dest = Path(out)
    dest.mkdir(parents=True, exist_ok=True)
    if fmt == "lerobot":
        _pyarrow()  # before anything is written
    if fmt == "hdf5":
        return _write_hdf5(episodes, dest, episodes[0].rate)
    tasks = sorted({_task(e) for e in episodes})
    _write_lerobot(episodes, dest, episodes[0].rate, tasks, video=video)
    if video:
        _write_videos(sessions, episodes, dest)
    return dest
