"""Human-to-robot hand mapping: fingertip CLIK on the robot hand through its motor coupling, and in synergy space.

Frames: the human palm frame (+x radial, +y distal, +z palmar, see ``human_hand``) maps onto the robot palm site
frame by ``R_robotpalm_humanpalm`` (:func:`palm_to_palm`, from the sidecars' ``palm_axes``; for the SVH palm site:
+x distal, +y ulnar, +z palmar). Each human fingertip is taken relative to its digit's base (MCP; thumb: CMC, on the
SVH the thumb flexion joint), scaled by the robot/human ratio of that digit's length (base to tip, straight digit,
q = 0), and added to the robot digit's base. Targets are solved in the robot's root frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp.errors import ModelError
from synergrasp.ik.clik import ClikSettings, solve_clik
from synergrasp.ik.tasks import JointMap, positions_residual
from synergrasp.robots import RobotModel, body_poses, site_jacobians, site_poses
from synergrasp.synergy import SynergyBasis

REACH_TOLERANCE = 0.005
"""[m] a fingertip target is *reachable* when it lies within this of its digit's workspace (the tracker noise of a
few mm puts targets of the two-motor digits slightly off their flexion plane)."""

_GRID = {1: 200, 2: 40, 3: 16}  # grid points per motor axis by a digit's motor count (workspace search)


def palm_to_palm(robot: RobotModel, human: RobotModel) -> np.ndarray:
    """R_robotpalm_humanpalm (3, 3): the human palm site's axes in the robot palm site frame, from both sidecars'
    ``palm_axes`` (the anatomical palm axes in each palm site frame)."""
    for model in (robot, human):
        if model.palm_axes is None:
            raise ModelError(f"{model.name}: the fingertip mapping needs the anatomical palm axes; its sidecar names "
                             "no palm_axes")
    return robot.palm_axes @ human.palm_axes.T


@dataclass(frozen=True)
class HandGeometry:
    """Where a hand's digits start and how long they are, in its palm frame (q = 0).

    Attributes:
        bases: (5, 3) [m] digit base points, palm frame.
        lengths: (5,) [m] base-to-tip distances of the straight digits.
        T_root_palm: palm site pose in the root frame, position (3,) [m] and rotation (3, 3).
    """

    bases: np.ndarray
    lengths: np.ndarray
    palm_position: np.ndarray
    palm_rotation: np.ndarray


def hand_geometry(model: RobotModel) -> HandGeometry:
    """Digit bases and lengths of ``model`` (its sidecar's ``digit_bases``, in ``model.fingertip_sites`` order)."""
    if not model.digit_bases:
        raise ModelError(f"{model.name}: the fingertip mapping needs the digit base bodies; its sidecar names no "
                         "digit_bases")
    q0 = np.clip(np.zeros(model.nj), model.joint_lower, model.joint_upper)
    palm = site_poses(model, q0, [model.palm_site])
    p_palm, R_palm = palm.position[0], palm.rotation[0]
    bases = body_poses(model, q0, list(model.digit_bases)).position
    tips = site_poses(model, q0, model.fingertip_sites).position
    to_palm = lambda p: (p - p_palm) @ R_palm  # noqa: E731  (rows: R_palm^T (p - p_palm))
    return HandGeometry(to_palm(bases), np.linalg.norm(tips - bases, axis=1), p_palm, R_palm)


def scale_fingertips(
    human_tips_palm: np.ndarray, human: HandGeometry, robot: HandGeometry, R_robot_human: np.ndarray
) -> np.ndarray:
    """Robot fingertip targets (batch, 5, 3) [m] in the robot's root frame from human fingertips (batch, 5, 3) [m]
    in the human palm frame, scaled per digit by the robot/human length ratio about the digit bases."""
    ratio = (robot.lengths / human.lengths)[:, None]
    relative = (human_tips_palm - human.bases) @ R_robot_human.T  # in robot palm axes
    in_palm = robot.bases + ratio * relative
    return robot.palm_position + in_palm @ robot.palm_rotation.T


def digit_motors(model: RobotModel) -> tuple[np.ndarray, ...]:
    """Per fingertip site, the indices of the actuated coordinates that move it (coupling included)."""
    rng = np.random.default_rng(0)
    q = model.joints_from_actuated(rng.uniform(model.actuated_lower, model.actuated_upper, (3, model.na)))
    J = site_jacobians(model, q, model.fingertip_sites, actuated=True)[:, :, :3]  # (3, 5, 3, na)
    moving = np.any(np.abs(J) > 1e-9, axis=(0, 2))
    return tuple(np.flatnonzero(row) for row in moving)


def digit_reach(model: RobotModel, targets: np.ndarray, settings: ClikSettings = ClikSettings(max_iterations=200)
                ) -> tuple[np.ndarray, np.ndarray]:
    """Each fingertip target (batch, 5, 3) [m] (root frame) against its own digit alone: the distance (batch, 5)
    [m] to the digit's workspace (every motor that moves it free, within limits: a grid search refined by CLIK)
    and the actuated coordinates of that best fit (batch, 5, na) (motors not moving the digit at 0)."""
    targets = np.asarray(targets, dtype=np.float64)
    n = len(targets)
    distance = np.empty((n, len(model.fingertip_sites)))
    best = np.zeros((n, len(model.fingertip_sites), model.na))
    for d, (site, motors) in enumerate(zip(model.fingertip_sites, digit_motors(model))):
        count = _GRID[min(len(motors), 3)]
        axes = [np.linspace(model.actuated_lower[m], model.actuated_upper[m], count) for m in motors]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(motors))
        actuated = np.zeros((len(grid), model.na))
        actuated[:, motors] = grid
        tips = site_poses(model, model.joints_from_actuated(actuated), [site]).position[:, 0]
        nearest = np.argmin(np.linalg.norm(targets[:, d, None] - tips[None], axis=-1), axis=1)
        joint_map = JointMap(model.coupling[:, motors], model.coupling_offset)
        lower, upper = model.actuated_lower[motors], model.actuated_upper[motors]
        fit = solve_clik(positions_residual(model, joint_map, [site], targets[:, d:d + 1]), grid[nearest], settings,
                         project=lambda z: np.clip(z, lower, upper))
        distance[:, d] = fit.error_norm
        best[:, d, motors] = fit.q
    return distance, best


@dataclass(frozen=True)
class FingertipMapping:
    """Fingertip CLIK result for a batch of grasps.

    Attributes:
        actuated: (batch, na) [rad] actuated coordinates (MJCF joint order of ``model.actuated_names``).
        joints: (batch, nj) [rad] all joints.
        fingertips: (batch, 5, 3) [m] reached fingertips, root frame.
        error: (batch,) [m] mean fingertip distance to its target.
        max_error: (batch,) [m] largest fingertip distance.
        distance: (batch, 5) [m] each fingertip's distance to its target.
    """

    actuated: np.ndarray
    joints: np.ndarray
    fingertips: np.ndarray
    error: np.ndarray
    max_error: np.ndarray
    distance: np.ndarray


def _mapping(model: RobotModel, joints: np.ndarray, targets: np.ndarray) -> FingertipMapping:
    tips = site_poses(model, joints, model.fingertip_sites).position
    distance = np.linalg.norm(tips - targets, axis=-1)
    return FingertipMapping(model.actuated_from_joints(joints), joints, tips, distance.mean(axis=1), distance.max(axis=1),
                            distance)


def fingertip_clik(model: RobotModel, targets: np.ndarray, settings: ClikSettings = ClikSettings(max_iterations=300),
                   start: np.ndarray | None = None) -> FingertipMapping:
    """Least-squares fingertip fit (batch, 5, 3) [m] (root frame) over the actuated coordinates, within limits.

    ``start`` (batch, na): initial actuated coordinates; default: each motor the mean of its digits' own best fits
    (:func:`digit_reach`), which avoids the local minima of a fixed start.
    """
    targets = np.asarray(targets, dtype=np.float64)
    joint_map = JointMap.actuated(model)
    if start is None:
        _, per_digit = digit_reach(model, targets)
        users = np.zeros(model.na)
        for motors in digit_motors(model):
            users[motors] += 1
        start = per_digit.sum(axis=1) / np.maximum(users, 1)
    result = solve_clik(positions_residual(model, joint_map, model.fingertip_sites, targets), start, settings,
                        project=model.clip_actuated)
    return _mapping(model, joint_map.joints(result.q), targets)


def synergy_clik(model: RobotModel, basis: SynergyBasis, targets: np.ndarray,
                 settings: ClikSettings = ClikSettings(max_iterations=300)) -> tuple[np.ndarray, FingertipMapping]:
    """The same fit in synergy space: variables the coefficients (batch, ns) of ``basis`` (fitted on motor values in
    actuator channel order); Jacobian J S. After each step the motors are clipped to their limits and re-projected
    onto the synergies. Returns (coefficients (batch, ns), mapping)."""
    targets = np.asarray(targets, dtype=np.float64)
    order = model.actuator_coordinates
    S = np.zeros((model.na, basis.components_.shape[0]))
    S[order] = basis.components_.T  # synergy directions in actuated order
    mean = np.zeros(model.na)
    mean[order] = basis.mean_
    joint_map = JointMap(model.coupling @ S, model.coupling @ mean + model.coupling_offset)

    def project(s: np.ndarray) -> np.ndarray:
        motors = model.clip_actuated(mean + s @ S.T)
        return (motors - mean) @ S

    start = np.zeros((len(targets), S.shape[1]))
    result = solve_clik(positions_residual(model, joint_map, model.fingertip_sites, targets), start, settings,
                        project=project)
    return result.q, _mapping(model, joint_map.joints(result.q), targets)
