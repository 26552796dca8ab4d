"""A synthetic robot grasp database for the MNN tests: paper 1's 50 demonstration objects, smooth targets.

Motors and palm poses are smooth functions of the object size and grasp type (no MuJoCo mapping run), so the
database takes milliseconds to build; the synergy bases are fitted on them as ``synergrasp map`` does.
"""

from __future__ import annotations

import numpy as np

from synergrasp.demonstration.synthetic import demonstration_plan
from synergrasp.io.robot_grasps import RobotGrasps
from synergrasp.robots import load_robot
from synergrasp.spatial import quat_normalize
from synergrasp.synergy import SynergyBasis
from synergrasp.synergy.arm import CartesianSynergies


def synthetic_robot_grasps(hand: str = "schunk_svh") -> RobotGrasps:
    """The robot grasp database of the 50 planned demonstrations with smooth synthetic motors and palm poses."""
    plan = demonstration_plan()
    model = load_robot(hand)
    dims = np.array([task.dimensions for task in plan])
    bit = np.array([task.grasp_type != "power" for task in plan], dtype=np.int64)
    size = dims[:, 0] / 0.1
    shape = np.column_stack([size, np.sin(3 * size), bit, dims[:, 2] / 0.1])
    m = model.mj_model
    low, high = (np.array([m.actuator_ctrlrange[a, k] for a in range(m.nu)]) for k in (0, 1))
    mixing = np.random.default_rng(0).uniform(0.2, 0.8, (4, m.nu))
    motors = low + (high - low) * (0.1 + 0.8 * (shape @ mixing) / mixing.sum(axis=0))
    position = np.column_stack([0.05 + 0.3 * dims[:, 0], 0.02 * bit, 0.5 * dims[:, 1]])
    angle = 0.3 + 2.0 * dims[:, 0] + 0.4 * bit
    quaternion = quat_normalize(np.column_stack([np.cos(angle / 2), np.sin(angle / 2), 0.1 * bit, 0.1 * size]))
    hand_basis = SynergyBasis(3).fit(motors)
    arm_basis = CartesianSynergies().fit(position, quaternion)
    columns = {
        "object_spec": tuple(task.object_spec for task in plan),
        "object_family": tuple(task.family for task in plan),
        "object_dimensions": dims,
        "grasp_type": tuple(task.grasp_type for task in plan),
        "grasp_type_bit": bit,
        "hand_motors": motors,
        "hand_synergies": hand_basis.transform(motors),
        "palm_position": position,
        "palm_quaternion": quaternion,
        "arm_synergies": arm_basis.transform(position, quaternion),
    }
    attrs = {"hand": hand, "arm": "kuka_lwr4", "object_dimension_names": ["diameter", "height", "length"],
             **{f"hand_synergy_{k}": v for k, v in hand_basis.to_arrays().items()},
             **{f"arm_synergy_{k}": v for k, v in arm_basis.to_arrays().items()}}
    return RobotGrasps(columns, attrs)
