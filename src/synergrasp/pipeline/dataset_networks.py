"""Paper 1's networks on a dataset (``synergrasp mnn train DIR``): object features -> the synergy coefficients and
the hand pose of each object's strongest held grasp.

Paper 1 trains on one grasp per object and grasp type, so that a regression from the object's size has one answer
to learn. A dataset holds many held grasps per object, all round it; their mean is no grasp. Each object therefore
gives one row: its held grasp of the largest epsilon (the widest disturbance it resists), labelled a power grasp
(the generator does not tell grasp types apart). The inputs are :func:`~synergrasp.ensemble.object_features` (a
sphere's, cylinder's or box's dimensions; a mesh's bounding box). The hand outputs are the grasp's coefficients in
the hand's synergy basis, fitted (three synergies, as paper 1's) over the held grasps of every validated object, as
the dataset's learn stage does with ``--learn-rows held``; the basis is over joint angles, so the model's "motors"
are the hand's joints (:meth:`~synergrasp.ensemble.HandCoupling.joint_space`). The "arm" outputs are the Cartesian
synergy coefficients (paper 1, eqs. 5-8) of the hand root body's pose in the object frame: no arm takes part in a
dataset's grasps, and that pose is what a reach would aim the hand at.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from synergrasp.ensemble import HAND_OUTPUT_NAMES, HandCoupling, grasp_type_bit, object_features
from synergrasp.errors import InvalidParameterError
from synergrasp.io.dataset_index import index_path, read_index
from synergrasp.io.robot_grasps import RobotGrasps
from synergrasp.objects import get_object
from synergrasp.objects.collection import ObjectEntry
from synergrasp.pipeline.dataset import training_sets
from synergrasp.spatial import matrix_to_quat

DATASET_GRASP_TYPE = "power"
"""The grasp type every dataset row is given."""
MIN_OBJECTS = 3
"""Objects with held grasps a dataset needs (the Cartesian synergies' PCA needs three poses)."""


def dataset_robot_grasps(folder: str | os.PathLike[str]) -> RobotGrasps:
    """The training table of the dataset in ``folder``: one row per object with held grasps (module docstring), in
    the index's object order, as a robot grasp database with the hand's and the poses' synergy bases in its attrs.

    Raises:
        InvalidParameterError: ``folder`` holds no dataset index, or fewer than ``MIN_OBJECTS`` objects with held
            grasps.
    """
    from synergrasp.synergy import SynergyBasis
    from synergrasp.synergy.arm import CartesianSynergies

    folder = Path(folder).absolute()
    if not index_path(folder).is_file():
        raise InvalidParameterError(f"{folder} has no dataset index (index.h5); build it with synergrasp dataset")
    index = read_index(index_path(folder))
    entries = list(dict.fromkeys(ObjectEntry(row.object) for row in index.rows))
    held, _ = training_sets(folder, index, entries, "held",
                            lambda grasps: (grasps.joints, grasps.select([int(np.argmax(grasps.epsilon))])))
    if len(held) < MIN_OBJECTS:
        raise InvalidParameterError(f"The dataset in {folder} must have at least {MIN_OBJECTS} objects with held "
                                    f"grasps to train networks on. Got {len(held)}.")
    basis = SynergyBasis(n_synergies=len(HAND_OUTPUT_NAMES)).fit(np.concatenate([j for *_, (j, _) in held]))
    best = [grasp for *_, (_, grasp) in held]
    joints = np.concatenate([grasp.joints for grasp in best])
    position = np.concatenate([grasp.position for grasp in best])
    quaternion = matrix_to_quat(np.concatenate([grasp.rotation for grasp in best]))
    poses = CartesianSynergies().fit(position, quaternion)
    families, dimensions = zip(*(object_features(get_object(entry.spec)) for entry, *_ in held))
    n = len(held)
    columns = {"object_spec": tuple(entry.spec for entry, *_ in held), "object_family": tuple(families),
               "object_dimensions": np.array(dimensions), "grasp_type": (DATASET_GRASP_TYPE,) * n,
               "grasp_type_bit": np.array([grasp_type_bit(f, DATASET_GRASP_TYPE) for f in families], dtype=np.int64),
               "hand_motors": joints,
               "hand_synergies": basis.transform(joints), "palm_position": position, "palm_quaternion": quaternion,
               "arm_synergies": poses.transform(position, quaternion),
               "epsilon": np.concatenate([grasp.epsilon for grasp in best])}
    attrs = {"hand": index.hand, "arm": "", "source_dataset": str(folder),
             **{f"hand_synergy_{k}": v for k, v in basis.to_arrays().items()},
             **{f"arm_synergy_{k}": v for k, v in poses.to_arrays().items()}}
    return RobotGrasps(columns, attrs)


def dataset_coupling(grasps: RobotGrasps) -> HandCoupling:
    """The joint-space coupling of the hand of a table from :func:`dataset_robot_grasps`."""
    from synergrasp.robots import load_robot

    return HandCoupling.joint_space(load_robot(str(grasps.attrs["hand"])))
