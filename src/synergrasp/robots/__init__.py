"""Robot descriptions: built-in MJCF hands and arms, the immutable model, and batched kinematics."""

from synergrasp.robots.kinematics import (SitePoses, body_poses, point_jacobians, site_jacobians, site_poses,
                                         site_poses_and_jacobians, site_positions)
from synergrasp.robots.model import (MODELS_DIR, RobotModel, builtin_robot_names, compile_model, load_robot,
                                     split_sidecar, with_sidecar)

__all__ = [
    "MODELS_DIR",
    "RobotModel",
    "SitePoses",
    "body_poses",
    "builtin_robot_names",
    "compile_model",
    "load_robot",
    "point_jacobians",
    "site_jacobians",
    "site_poses",
    "site_poses_and_jacobians",
    "site_positions",
    "split_sidecar",
    "with_sidecar",
]
