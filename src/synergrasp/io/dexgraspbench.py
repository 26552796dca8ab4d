"""DexGraspBench's grasp records (BODex, DexGraspNet and the benchmark's own datasets), read into a
:class:`~synergrasp.grasp.record.GraspSet` and written from one.

A record is one ``.npy`` file holding a pickled dict:

* ``pregrasp_qpos``, ``grasp_qpos``, ``squeeze_qpos``: (7 + n,) each, the pose of the hand MJCF's world frame in
  the benchmark's world (position [m], quaternion w, x, y, z: the free joint the benchmark adds above the hand's
  MJCF world body) and then every joint of the hand's MJCF, in its order [rad];
* ``obj_path``: the object's folder (``mesh/simplified.obj``, ``urdf/meshes/*.obj``), relative to the benchmark's
  root; ``obj_scale``: its scale; ``obj_pose``: (7,) its pose in the world.

Our grasp is the hand's root body in the object frame, ``T_object_root = T_world_object^-1 T_world_hand
T_hand_root``, with ``T_hand_root`` the root's rest pose in its MJCF (:attr:`RobotModel.mount`), and the joints the
hand model has (a record's value of a mount joint, held in our scenes, must be 0 = its rest).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from synergrasp.atomic import atomic_path
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.grasp.record import GraspSet
from synergrasp.robots.model import RobotModel
from synergrasp.spatial import matrix_to_quat, quat_to_matrix

POSTURE_KEYS = ("pregrasp", "grasp", "squeeze")
"""The three postures of a record, keys ``<name>_qpos``."""

OBJECT_KEYS = ("obj_path", "obj_scale", "obj_pose")


def mjcf_joint_names(hand: RobotModel) -> tuple[str, ...]:
    """Every hinge and slide joint of the hand's MJCF in its order (the benchmark's qpos after the root pose): the
    hand model's joints and its mount joints."""
    import mujoco

    m = hand.mj_model
    kinds = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    return tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in range(m.njnt)
                 if int(m.jnt_type[j]) in kinds)


def _pose(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = rotation, position
    return transform


def _record_error(path: Path, reason: str) -> FileFormatError:
    return FileFormatError(f"{path}: not a DexGraspBench grasp record ({reason})")


def load_record(path: str | os.PathLike) -> dict:
    """One record's dict, its postures and object pose as float arrays (FileFormatError naming what is wrong)."""
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=True)
        record = data.item() if isinstance(data, np.ndarray) and data.dtype == object and data.shape == () else None
    except (OSError, ValueError, EOFError) as error:
        raise _record_error(path, " ".join(str(error).split()) or type(error).__name__) from None
    if not isinstance(record, dict):
        raise _record_error(path, "it does not hold a dict")
    missing = [key for key in (*(f"{name}_qpos" for name in POSTURE_KEYS), *OBJECT_KEYS) if key not in record]
    if missing:
        raise _record_error(path, f"keys {missing} are missing")
    out = dict(record)
    for key in (*(f"{name}_qpos" for name in POSTURE_KEYS), "obj_pose"):
        value = np.asarray(record[key], dtype=np.float64)
        if value.ndim != 1 or not np.all(np.isfinite(value)):
            raise _record_error(path, f"{key} is not a finite vector")
        out[key] = value
    if np.asarray(out["obj_pose"]).shape != (7,):
        raise _record_error(path, "obj_pose is not 7 numbers")
    return out


def record_object_spec(record: dict, root: str | os.PathLike) -> str:
    """The object spec of a record: its folder, resolved against ``root`` if relative, and ``?scale=S``."""
    folder = Path(str(record["obj_path"]))
    if not folder.is_absolute():
        folder = Path(root) / folder
    return f"{folder.resolve()}?scale={float(record['obj_scale'])!r}"


def read_records(paths: Sequence[str | os.PathLike], hand: RobotModel, hand_spec: str, root: str | os.PathLike
                 ) -> GraspSet:
    """The grasps of records of one object (same folder, scale and pose) as a :class:`GraspSet` with its pregrasp
    and squeeze postures; not yet checked (``feasible`` False, the quality columns 0).

    Args:
        paths: the ``.npy`` records, in the order of the rows.
        hand: the hand the records are of; hand_spec: its spec as the file should store it.
        root: the folder relative object paths are resolved against (the benchmark's root).

    Raises:
        FileFormatError: a record that is not one, or whose qpos does not have the hand's joint count.
        InvalidParameterError: records of several objects, or a mount joint away from its rest.
    """
    if not paths:
        raise InvalidParameterError("The 'paths' parameter must name at least one record. Got none instead.")
    names = mjcf_joint_names(hand)
    ours = np.array([names.index(name) for name in hand.joint_names], dtype=np.int64)
    mount = np.array([i for i, name in enumerate(names) if name not in hand.joint_names], dtype=np.int64)
    root_in_hand = _pose(hand.mount.root_position, hand.mount.root_rotation)
    columns: dict[str, list[np.ndarray]] = {f"{name}_{part}": [] for name in POSTURE_KEYS
                                            for part in ("position", "rotation", "joints")}
    spec, pose = None, None
    for path in paths:
        record = load_record(path)
        this_spec = record_object_spec(record, root)
        if spec is None:
            spec, pose = this_spec, record["obj_pose"]
        elif this_spec != spec or not np.allclose(record["obj_pose"], pose, atol=1e-12):
            raise InvalidParameterError(f"The records must be of one object. Got {spec} and {this_spec} "
                                        f"({path}) instead; import one object folder at a time.")
        world_object = _pose(pose[:3], quat_to_matrix(pose[3:]))
        for name in POSTURE_KEYS:
            qpos = record[f"{name}_qpos"]
            if len(qpos) != 7 + len(names):
                raise _record_error(Path(path), f"{name}_qpos has {len(qpos)} numbers; hand {hand.name!r} needs "
                                    f"7 + {len(names)}")
            if len(mount) and np.any(np.abs(qpos[7 + mount]) > 1e-9):
                raise InvalidParameterError(f"{path}: the mount joints {[names[i] for i in mount]} of hand "
                                            f"{hand.name!r} are held at their rest in our scenes; the record moves "
                                            "them")
            world_hand = _pose(qpos[:3], quat_to_matrix(qpos[3:7] / np.linalg.norm(qpos[3:7])))
            object_root = np.linalg.solve(world_object, world_hand @ root_in_hand)
            columns[f"{name}_position"].append(object_root[:3, 3])
            columns[f"{name}_rotation"].append(object_root[:3, :3])
            columns[f"{name}_joints"].append(qpos[7 + ours])
    count = len(paths)
    stacked = {key: np.array(value) for key, value in columns.items()}
    return GraspSet(
        hand=hand_spec, object=spec, joint_names=hand.joint_names,
        position=stacked["grasp_position"], rotation=stacked["grasp_rotation"], joints=stacked["grasp_joints"],
        feasible=np.zeros(count, dtype=bool), epsilon=np.zeros(count), volume=np.zeros(count),
        penetration=np.zeros(count), contacts=np.zeros(count, dtype=np.int64),
        **{key: value for key, value in stacked.items() if not key.startswith("grasp_")},
        attrs={"source": "dexgraspbench records", "object_pose": np.asarray(pose, dtype=np.float64)},
    )


def write_records(folder: str | os.PathLike, grasps: GraspSet, hand: RobotModel, obj_path: str, obj_scale: float,
                  ) -> list[Path]:
    """One record ``<folder>/<row>.npy`` per grasp, with its pregrasp and squeeze postures (the set must have them),
    the object at the world origin; returns the paths. Inverse of :func:`read_records`. Each record is written
    atomically; numbered records of an earlier, longer set in the folder are removed."""
    if grasps.pregrasp_position is None:
        raise InvalidParameterError("The grasp set must have pregrasp and squeeze postures to be written as "
                                    "DexGraspBench records. Got a set without them instead.")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = mjcf_joint_names(hand)
    ours = np.array([names.index(name) for name in hand.joint_names], dtype=np.int64)
    hand_in_root = np.linalg.inv(_pose(hand.mount.root_position, hand.mount.root_rotation))
    paths = []
    for row in range(len(grasps)):
        record = {"obj_path": obj_path, "obj_scale": float(obj_scale),
                  "obj_pose": np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])}
        for name in POSTURE_KEYS:
            prefix = "" if name == "grasp" else f"{name}_"
            position = getattr(grasps, f"{prefix}position")[row]
            rotation = getattr(grasps, f"{prefix}rotation")[row]
            joints = getattr(grasps, f"{prefix}joints")[row]
            world_hand = _pose(position, rotation) @ hand_in_root
            qpos = np.zeros(7 + len(names))
            qpos[:3], qpos[3:7] = world_hand[:3, 3], matrix_to_quat(world_hand[:3, :3])
            qpos[7 + ours] = joints
            record[f"{name}_qpos"] = qpos
        path = folder / f"{row}.npy"
        with atomic_path(path) as temporary:
            np.save(temporary, record, allow_pickle=True)
        paths.append(path)
    for stale in folder.glob("*.npy"):  # the records of an earlier, longer export
        if stale.stem.isdigit() and int(stale.stem) >= len(grasps):
            stale.unlink()
    return paths
