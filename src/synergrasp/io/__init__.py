"""File formats (HDF5), written atomically: the grasp file and the model file.

* :func:`write_grasps` / :func:`read_grasps` / :class:`GraspWriter`: the grasp file (:class:`GraspSet` rows).
* :func:`write_model` / :func:`read_model`: the model file (:class:`ModelData`).
* :func:`atomic_path` / :func:`atomic_open`: write any file atomically (temporary file, fsync, rename).
"""

from synergrasp.atomic import atomic_open, atomic_path
from synergrasp.grasp.record import GraspSet, concatenate_grasps, empty_grasp_set
from synergrasp.io.grasps import GRASPS_FORMAT, GRASPS_VERSION, GraspWriter, read_grasps, write_grasps
from synergrasp.io.model import MODEL_FORMAT, MODEL_VERSION, GMMArrays, ModelData, PCAArrays, read_model, write_model

__all__ = [
    "GRASPS_FORMAT",
    "GRASPS_VERSION",
    "MODEL_FORMAT",
    "MODEL_VERSION",
    "GMMArrays",
    "GraspSet",
    "GraspWriter",
    "ModelData",
    "PCAArrays",
    "atomic_open",
    "atomic_path",
    "concatenate_grasps",
    "empty_grasp_set",
    "read_grasps",
    "read_model",
    "write_grasps",
    "write_model",
]
