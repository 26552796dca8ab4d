"""The robot grasp file (HDF5, one mapped grasp per row): :func:`write_robot_grasps`, :func:`read_robot_grasps`.

Schema: ``docs/demonstrations.md``. Attrs ``format = "synergrasp.robot_grasps"``, ``version = 1``, the robot
names, joint / motor / fingertip names and the synergy bases (``hand_synergy_*``, ``arm_synergy_*``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.errors import InvalidParameterError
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
REQUIRED_COLUMNS = ("object_spec", "object_family", "object_dimensions", "grasp_type", "grasp_type_bit",
                    "hand_motors", "hand_synergies", "palm_position", "palm_quaternion", "arm_synergies")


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


ROW_SHAPES = {"object_dimensions": (3,), "grasp_type_bit": (), "palm_position": (3,), "palm_quaternion": (4,),
              "arm_synergies": (2,)}
"""The shape of a row of the columns whose shape the format fixes (``arm_synergies``: alpha_p, alpha_eps); a row
of ``hand_synergies`` and of ``hand_motors`` has the shape of the hand basis's components (synergies, motors)."""


BASIS_ATTRS = {"hand_synergy_mean": ("motors",), "hand_synergy_components": ("synergies", "motors"),
               "hand_synergy_explained_variance": ("synergies",),
               "hand_synergy_explained_variance_ratio": ("synergies",),
               **{f"arm_synergy_{part}_{name}": shape for part in ("position", "orientation")
                  for name, shape in (("mean", (3,)), ("components", (3, 3)), ("variance_ratio", (3,)))}}
"""The synergy bases every robot grasp file holds, as attributes, and their shapes."""
OPTIONAL_BASIS_ATTRS = {"arm_synergy_orientation_reference": (4,)}
"""Basis attributes a file may lack (files written before it existed: the identity)."""


def _check_columns(columns: dict, attrs: dict) -> None:
    """InvalidParameterError unless the bases are all there, every column has one row per grasp, of its shape, and
    the attrs' numbers are finite."""
    n = len(columns["grasp_type"])
    components = np.shape(attrs.get("hand_synergy_components"))
    sizes = dict(zip(("synergies", "motors"), components)) if len(components) == 2 else {}
    for name, shape in {**BASIS_ATTRS, **OPTIONAL_BASIS_ATTRS}.items():
        if name in OPTIONAL_BASIS_ATTRS and name not in attrs:
            continue
        expected = tuple(sizes.get(size, -1) if isinstance(size, str) else size for size in shape)
        found = np.shape(attrs[name]) if name in attrs else "none"
        if found != expected:
            raise InvalidParameterError(f"The {name!r} attribute must have shape {expected}. Got {found} instead.")
    shapes = {**ROW_SHAPES, "hand_synergies": components[:1], "hand_motors": components[1:]}
    for name, value in columns.items():
        shape = (len(value),) if isinstance(value, tuple) else np.shape(value)
        expected = (n, *shapes[name]) if name in shapes else (n, *shape[1:])
        if shape != expected:
            raise InvalidParameterError(f"The {name!r} column must have shape {expected}. Got {shape} instead.")
    for name, value in attrs.items():
        number = np.asarray(value)
        if number.dtype.kind == "f" and not np.all(np.isfinite(number)):
            raise InvalidParameterError(f"The {name!r} attribute must be finite. Got {value!r} instead.")


def read_robot_grasps(path: str | os.PathLike[str]) -> RobotGrasps:
    """Read a robot grasp file; FileFormatError (one line) when a required column is missing, a column has another
    shape or row count, or a number is not finite."""
    with open_for_reading(path, ROBOT_GRASPS_FORMAT, ROBOT_GRASPS_VERSION) as handle:
        missing = [c for c in REQUIRED_COLUMNS if c not in handle]
        if missing:
            raise file_error(path, f"missing dataset {missing[0]!r}")
        try:
            columns = {name: read_strings(d) if d.dtype.kind in "OS" else read_array(d) for name, d in handle.items()}
            attrs = read_attrs(handle, skip=("format", "version"))
            _check_columns(columns, attrs)
        except InvalidParameterError as error:
            raise file_error(path, str(error)) from None
    for name in _PATH_ATTRS:
        if isinstance(attrs.get(name), str):
            attrs[name] = resolved_spec(attrs[name], Path(path).parent)
    return RobotGrasps(columns, attrs)
