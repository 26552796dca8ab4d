"""The robot grasp file (HDF5, one mapped grasp per row): :func:`write_robot_grasps`, :func:`read_robot_grasps`.

Schema: ``docs/demonstrations.md``. Attrs ``format = "synergrasp.robot_grasps"``, ``version = 1``, the robot
names, joint / motor / fingertip names and the synergy bases (``hand_synergy_*``, ``arm_synergy_*``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.io._hdf5 import (file_error, open_for_reading, open_for_writing, read_array, read_attrs, read_strings,
                                 write_strings)
from synergrasp.io.paths import resolved_spec, stored_spec


@dataclass(frozen=True)
class RobotGrasps:
    """The robot grasp database: ``columns`` (name -> (N, ...) array or tuple of str) and ``attrs``."""

    columns: dict
    attrs: dict

    def __len__(self) -> int:
        return len(self.columns["grasp_type"])

    def select(self, rows: np.ndarray) -> RobotGrasps:
        """The database of the rows ``rows`` (bool mask (N,) or indices), attrs kept."""
        index = np.arange(len(self))[rows]
        return RobotGrasps({name: tuple(value[i] for i in index) if isinstance(value, tuple)
                            else np.asarray(value)[index] for name, value in self.columns.items()}, self.attrs)

    def held(self) -> RobotGrasps:
        """The rows whose placed grasp held in physics (all rows of a file without the ``physics_hold`` column)."""
        if "physics_hold" not in self.columns:
            return self
        return self.select(np.asarray(self.columns["physics_hold"]).astype(bool))


ROBOT_GRASPS_FORMAT = "synergrasp.robot_grasps"
ROBOT_GRASPS_VERSION = 1
REQUIRED_COLUMNS = ("object_family", "object_dimensions", "grasp_type", "grasp_type_bit", "hand_motors",
                    "hand_synergies", "palm_position", "palm_quaternion", "arm_synergies")


_PATH_ATTRS = ("hand", "arm")
"""Attributes that may name an MJCF file: stored relative to the file, read back whole."""


def write_robot_grasps(path: str | os.PathLike[str], grasps: RobotGrasps) -> None:
    """Write ``grasps`` atomically (string columns as UTF-8, attrs arrays as attributes)."""
    with open_for_writing(path, ROBOT_GRASPS_FORMAT, ROBOT_GRASPS_VERSION) as handle:
        for name, value in grasps.columns.items():
            if isinstance(value, tuple):
                write_strings(handle, name, value)
            else:
                handle.create_dataset(name, data=np.asarray(value))
        for name, value in grasps.attrs.items():
            if name in _PATH_ATTRS and isinstance(value, str):  # paths relative to the file (synergrasp.io.paths)
                value = stored_spec(value, Path(path).parent)
            if isinstance(value, list) and value and isinstance(value[0], str):
                handle.attrs[name] = np.array(value, dtype=object).astype("S")
            else:
                handle.attrs[name] = value


def read_robot_grasps(path: str | os.PathLike[str]) -> RobotGrasps:
    """Read a robot grasp file; FileFormatError (one line) when a required column is missing."""
    with open_for_reading(path, ROBOT_GRASPS_FORMAT, ROBOT_GRASPS_VERSION) as handle:
        missing = [c for c in REQUIRED_COLUMNS if c not in handle]
        if missing:
            raise file_error(path, f"missing dataset {missing[0]!r}")
        columns = {name: read_strings(d) if d.dtype.kind in "OS" else read_array(d) for name, d in handle.items()}
        attrs = read_attrs(handle, skip=("format", "version"))
    for name in _PATH_ATTRS:
        if isinstance(attrs.get(name), str):
            attrs[name] = resolved_spec(attrs[name], Path(path).parent)
    return RobotGrasps(columns, attrs)
