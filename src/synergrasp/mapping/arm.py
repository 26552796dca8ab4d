"""Human-to-robot arm mapping from MVNX recordings: (a) direct palm-pose CLIK on all 7 joints; (b) the human-like
two-chain mapping of paper 1, eqs. (1)-(4), with the elbow flexion tracked in the null space of the second chain,
aware of the joint limits: where it ends with a joint at its limit (the human posture lies outside the robot's
range, as an upper arm raised past the LWR's joint 2 does), the chains cannot copy the human and would leave the
palm far from its target, so the palm pose becomes the task of the whole arm (the direct mapping's final solve) and
the human-like posture its null-space objective: the palm reaches its target where the limits let any posture reach
it, and the arm stays as close to the human-like posture as that allows.

Frames. MVN global (z up) vectors are expressed in the robot base frame by R_bs = R_z(alpha)^T R_s^T (eq. 1: the
sternum frame T8 turned by alpha = pi about z); the human shoulder sits on the robot shoulder (the axis point of
joint 2).

Retargeting (the task both methods solve). The human arm is carried over segment by segment: the robot elbow lies
along the human upper-arm direction at the robot's upper-arm length, the robot wrist along the human forearm
direction at the robot's forearm length, and the robot palm follows the human palm's orientation (the hand mapping's
R_robotpalm_humanpalm) at the robot's own wrist-to-palm offset. The object is placed where the retargeted palm grasps
it at the end of the reach (T_base_object = T_base_palm T_object_palm^-1): the robot that copies the human posture
grasps the object, as a teleoperator with visual feedback would make it. That palm pose is the direct mapping's
final target and the reference for both methods' palm pose errors; the retargeted elbow and swivel angle are the
references of the human-likeness measures.

Eqs. (2)-(4) use rotations relative to the initial human frames, so the robot's initial configuration must
correspond to the human's initial posture: it is solved first (:func:`corresponding_posture`) from the human
upper-arm and forearm directions (chain 1: the joint-3 frame with +z along the upper arm and +x toward the
forearm, so that joint 4 bends the forearm like the human elbow), the palm orientation (chain 2) and the elbow
flexion (null space of chain 2). From a corresponding start, eq. (3) turns the robot elbow frame exactly as the
human upper arm turns.

The arm is "shoulder = joints 1-3, elbow = joint 4, wrist = joints 5-7" (KUKA LWR 4+): the elbow point is the
origin of the body of joint 4, the wrist point that of joint 6, the shoulder point that of joint 2; the elbow frame
(chain 1) is the frame of the body of joint 3 at the elbow point.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp.demonstration.human_arm import palm_in_hand
from synergrasp.demonstration.mvnx import MvnxRecording
from synergrasp.ik.clik import ClikSettings, solve_clik
from synergrasp.ik.tasks import JointMap, pose_residual
from synergrasp.robots import RobotModel, compile_model, site_poses
from synergrasp.spatial import matrix_to_quat, quat_to_matrix, rotation_about_z, rotation_angle

ALPHA = np.pi  # [rad] eq. (1): rotation about z aligning the MVN global frame with the robot base frame
SAMPLES = 24  # resampled instants of each reach that the CLIK tracks
START_FRACTION = 0.3  # the mapping starts at this fraction of the reach (the human palm near the hip is out of reach)
NULL_GAIN = 200.0  # [1/s] null-space gain of the elbow flexion and of the human-like posture (K T = 0.2 per step)
_TRACK = ClikSettings(max_iterations=15)
_FINAL = ClikSettings(max_iterations=1500, tolerance=1e-9)
_FINAL_NULL = ClikSettings(max_iterations=_FINAL.max_iterations, tolerance=0.0)
"""Chain 2's final solves go on until the steps vanish: stopping at a small orientation error would also stop the
elbow flexion's null-space motion (slower: NULL_GAIN T = 0.2 per step against the task's 0.5) short of its goal."""
_ARM_SITES = ("shoulder", "elbow", "elbow_frame", "wrist")
_CHAIN_1, _CHAIN_2 = (0, 1, 2), (3, 4, 5, 6)
_SEEDS_1 = np.array([[a1, a2, 0.0] for a1 in (0.0, np.pi / 2, -np.pi / 2, np.pi - 0.01) for a2 in (-1.0, 1.0)])
"""[rad] starts of the initial chain-1 solve (both shoulder branches), the best one is kept."""
_SEED_SEARCH = ClikSettings(max_iterations=200, tolerance=_FINAL.tolerance)
"""The seeds' first round: a free seed settles well within it (the error halves per step); one caught at a joint
limit crawls on for up to _FINAL's steps far from the target, so only the best seed of each reach goes on."""


def instrumented_arm(arm: RobotModel) -> RobotModel:
    """``arm`` with sites ``shoulder``, ``elbow``, ``elbow_frame`` (elbow point, joint-3 body axes) and ``wrist``."""
    spec = mujoco.MjSpec.from_file(str(arm.mjcf_path))
    names = arm.joint_names
    holder = {name: spec.joint(name).parent for name in names}
    shoulder = holder[names[1]]
    shoulder.add_site(name="shoulder")
    elbow_body = holder[names[3]]
    elbow_body.parent.add_site(name="elbow_frame", pos=elbow_body.pos)
    elbow_body.add_site(name="elbow")
    wrist = holder[names[5]]
    wrist.add_site(name="wrist")
    sidecar = {"kind": "arm", "flange_site": arm.flange_site}
    if arm.max_velocity is not None:
        sidecar["max_velocity"] = list(arm.max_velocity)
    return compile_model(spec.compile(), name=arm.name, mjcf_path=arm.mjcf_path, sidecar=sidecar)


@dataclass(frozen=True)
class ArmGeometry:
    """What the retargeting needs of an instrumented arm carrying a hand (root frame of the arm, q = 0).

    Attributes:
        shoulder: (3,) [m] the shoulder point (constant: joints 1-2 turn about it).
        upper_arm: [m] shoulder-to-elbow length. forearm: [m] elbow-to-wrist length.
        wrist_in_flange: (3,) [m] the wrist point in the flange frame (constant: joints 6-7 turn about it).
        palm_in_flange: ((3,) [m], (3, 3)) the mounted hand's palm site in the flange frame.
    """

    shoulder: np.ndarray
    upper_arm: float
    forearm: float
    wrist_in_flange: np.ndarray
    palm_in_flange: tuple[np.ndarray, np.ndarray]


def arm_geometry(arm: RobotModel, palm_in_flange: tuple[np.ndarray, np.ndarray]) -> ArmGeometry:
    """The :class:`ArmGeometry` of an arm instrumented by :func:`instrumented_arm`."""
    poses = site_poses(arm, np.zeros(arm.nj), ["shoulder", "elbow", "wrist", arm.flange_site])
    p = poses.position
    return ArmGeometry(p[0], float(np.linalg.norm(p[1] - p[0])), float(np.linalg.norm(p[2] - p[1])),
                       poses.rotation[3].T @ (p[2] - p[3]), palm_in_flange)


@dataclass(frozen=True)
class ArmMapping:
    """Arm joints and quality measures of one mapping method, per demonstration.

    Attributes:
        joints: (N, 7) [rad] robot arm configuration at the grasp.
        palm_position_error: (N,) [m] robot palm against the grasp's palm pose.
        palm_orientation_error: (N,) [rad].
        elbow_error: (N,) [m] robot elbow against the retargeted human elbow, base frame.
        swivel_error: (N,) [rad] |robot swivel - human swivel| (elbow angle about the shoulder-wrist line).
        elbow_flexion_error: (N,) [rad] |robot elbow joint - human elbow flexion|.
    """

    joints: np.ndarray
    palm_position_error: np.ndarray
    palm_orientation_error: np.ndarray
    elbow_error: np.ndarray
    swivel_error: np.ndarray
    elbow_flexion_error: np.ndarray


@dataclass(frozen=True)
class HumanArmMotion:
    """Resampled human arm motion retargeted into the robot base frame, arrays (N, K, ...) over N reaches and K
    instants.

    Attributes:
        shoulder, elbow, wrist: (N, K, 3) [m] retargeted joint centres (robot segment lengths).
        R_upper_arm: (N, K, 3, 3) human upper-arm segment frames in base axes (eq. 1).
        R_palm: (N, K, 3, 3) robot palm axes following the human palm (eq. 4's R_h^s with the hand mapping).
        palm: (N, K, 3) [m] retargeted robot palm position.
        elbow_flexion: (N, K) [rad] human elbow flexion (angle between upper arm and forearm).
    """

    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    R_upper_arm: np.ndarray
    R_palm: np.ndarray
    palm: np.ndarray
    elbow_flexion: np.ndarray


def _resample(recording: MvnxRecording, fractions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, S, 3) and orientations (K, S, 3, 3) at ``fractions`` of the recording (nearest frame)."""
    frame = np.rint(fractions * (recording.frames - 1)).astype(int)
    return recording.position[frame], quat_to_matrix(recording.orientation[frame])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def human_motion(recordings: list[MvnxRecording], hand_lengths: np.ndarray, R_robotpalm_humanpalm: np.ndarray,
                 geometry: ArmGeometry) -> HumanArmMotion:
    """Retarget N recordings (segments T8, RightUpperArm, RightForeArm, RightHand) into the robot base frame.

    Args:
        recordings: the MVNX reaches. hand_lengths: (N,) [m] subjects' hand lengths (the human palm site).
        R_robotpalm_humanpalm: (3, 3) human palm axes in the robot palm frame (the hand mapping's).
        geometry: the robot arm's :class:`ArmGeometry`.
    """
    fractions = np.linspace(START_FRACTION, 1.0, SAMPLES)
    R_z = rotation_about_z(ALPHA)
    p_fp, R_fp = geometry.palm_in_flange
    columns: dict[str, list] = {k: [] for k in ("elbow", "wrist", "R_upper_arm", "R_palm", "palm", "flexion")}
    for rec, hand_length in zip(recordings, hand_lengths):
        P, R = _resample(rec, fractions)
        s8, su, sf, sh = (rec.segment(n) for n in ("T8", "RightUpperArm", "RightForeArm", "RightHand"))
        R_bs = R_z.T @ np.swapaxes(R[:, s8], 1, 2)  # (K, 3, 3), eq. (1)
        upper = _unit(np.einsum("kij,kj->ki", R_bs, P[:, sf] - P[:, su]))
        fore = _unit(np.einsum("kij,kj->ki", R_bs, P[:, sh] - P[:, sf]))
        elbow = geometry.shoulder + geometry.upper_arm * upper
        wrist = elbow + geometry.forearm * fore
        _, palm_R = palm_in_hand(float(hand_length))
        R_palm = R_bs @ R[:, sh] @ palm_R @ R_robotpalm_humanpalm.T
        R_flange = R_palm @ R_fp.T
        columns["elbow"].append(elbow)
        columns["wrist"].append(wrist)
        columns["palm"].append(wrist + np.einsum("kij,j->ki", R_flange, p_fp - geometry.wrist_in_flange))
        columns["R_upper_arm"].append(R_bs @ R[:, su])
        columns["R_palm"].append(R_palm)
        columns["flexion"].append(np.arccos(np.clip(np.sum(upper * fore, axis=1), -1.0, 1.0)))
    st = {k: np.array(v) for k, v in columns.items()}
    shoulder = np.broadcast_to(geometry.shoulder, st["elbow"].shape).copy()
    return HumanArmMotion(shoulder, st["elbow"], st["wrist"], st["R_upper_arm"], st["R_palm"], st["palm"],
                          st["flexion"])


def swivel_angle(shoulder: np.ndarray, elbow: np.ndarray, wrist: np.ndarray) -> np.ndarray:
    """(...,) [rad] swivel angle of the elbow (..., 3) about the shoulder-wrist axis, zero when the elbow is lowest
    (base z up)."""
    axis = _unit(wrist - shoulder)
    down = _unit(np.array([0.0, 0.0, -1.0]) + axis * axis[..., 2:3])
    side = np.cross(axis, down)
    offset = elbow - shoulder
    return np.arctan2(np.sum(offset * side, -1), np.sum(offset * down, -1))


def _palm_pose(arm: RobotModel, q: np.ndarray, geometry: ArmGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The mounted hand's palm position (N, 3) [m] and axes (N, 3, 3), base frame, at arm joints ``q`` (N, 7)."""
    flange = site_poses(arm, q, [arm.flange_site])
    flange_p, flange_R = flange.position[:, 0], flange.rotation[:, 0]
    p_fp, R_fp = geometry.palm_in_flange
    return flange_p + np.einsum("bij,j->bi", flange_R, p_fp), flange_R @ R_fp


def _measures(arm: RobotModel, q: np.ndarray, motion: HumanArmMotion, palm_target: tuple[np.ndarray, np.ndarray],
              geometry: ArmGeometry) -> ArmMapping:
    poses = site_poses(arm, q, list(_ARM_SITES))
    palm_p, palm_R = _palm_pose(arm, q, geometry)
    shoulder, elbow, wrist = poses.position[:, 0], poses.position[:, 1], poses.position[:, 3]
    human = swivel_angle(motion.shoulder[:, -1], motion.elbow[:, -1], motion.wrist[:, -1])
    wrap = lambda a: np.abs((a + np.pi) % (2 * np.pi) - np.pi)  # noqa: E731
    return ArmMapping(
        joints=q,
        palm_position_error=np.linalg.norm(palm_p - palm_target[0], axis=1),
        palm_orientation_error=rotation_angle(palm_R, palm_target[1]),
        elbow_error=np.linalg.norm(elbow - motion.elbow[:, -1], axis=1),
        swivel_error=wrap(swivel_angle(shoulder, elbow, wrist) - human),
        elbow_flexion_error=np.abs(q[:, 3] - motion.elbow_flexion[:, -1]),
    )


class _Chains:
    """The two orientation chains of eqs. (1)-(4) on an instrumented arm, batched over reaches."""

    def __init__(self, arm: RobotModel) -> None:
        self.arm = arm
        self.lower, self.upper = arm.joint_lower, arm.joint_upper

    def _clip(self, chain: tuple[int, ...]):
        lo, hi = self.lower[list(chain)], self.upper[list(chain)]
        return lambda z: np.clip(z, lo, hi)

    def elbow(self, q: np.ndarray, R_desired: np.ndarray, settings: ClikSettings) -> np.ndarray:
        """Chain 1: joints 1-3 turn the elbow frame to ``R_desired`` (N, 3, 3); returns q (N, 7)."""
        joint_map = JointMap.subset(self.arm, _CHAIN_1, q)
        task = pose_residual(self.arm, joint_map, "elbow_frame", target_quaternion=matrix_to_quat(R_desired))
        out = q.copy()
        out[:, :3] = solve_clik(task, q[:, :3], settings, project=self._clip(_CHAIN_1)).q
        return out

    def hand(self, q: np.ndarray, R_flange: np.ndarray, flexion: np.ndarray, settings: ClikSettings) -> np.ndarray:
        """Chain 2: joints 4-7 turn the flange to ``R_flange`` (N, 3, 3), joint 4 toward ``flexion`` (N,) [rad] in
        the null space; returns q (N, 7)."""
        joint_map = JointMap.subset(self.arm, _CHAIN_2, q)
        task = pose_residual(self.arm, joint_map, self.arm.flange_site, target_quaternion=matrix_to_quat(R_flange))
        null = lambda z: np.eye(4)[0] * NULL_GAIN * (flexion[:, None] - z[:, :1])  # noqa: E731
        out = q.copy()
        out[:, 3:] = solve_clik(task, q[:, 3:], settings, null_velocity=null, project=self._clip(_CHAIN_2)).q
        return out


def corresponding_posture(arm: RobotModel, motion: HumanArmMotion, geometry: ArmGeometry,
                          index: int | np.ndarray = 0) -> np.ndarray:
    """(N, 7) [rad] the robot posture corresponding to the human posture at instant ``index`` (an int or (N,)
    ints, one per reach) of ``motion``.

    Chain 1 turns the joint-3 frame to +z along the upper arm, +x toward the forearm (the elbow bends about +y);
    the best of several shoulder starts is kept. Chain 2 then turns the flange to the palm target with joint 4 at
    the human elbow flexion (null space). Joint limits clip; where the human posture is out of the robot's range
    the result is the nearest the CLIK finds.
    """
    chains = _Chains(arm)
    n = len(motion.palm)
    index = (np.arange(n), np.broadcast_to(np.asarray(index), (n,)))
    R_flange0 = motion.R_palm[index] @ geometry.palm_in_flange[1].T
    u = _unit(motion.elbow[index] - motion.shoulder[index])
    f = _unit(motion.wrist[index] - motion.elbow[index])
    across = f - u * np.sum(f * u, axis=1, keepdims=True)
    small = np.linalg.norm(across, axis=1) < 1e-6
    across = np.where(small[:, None], motion.R_upper_arm[index][:, :, 0], across)
    x = _unit(across - u * np.sum(across * u, axis=1, keepdims=True))
    R_elbow = np.stack([x, np.cross(u, x), u], axis=-1)
    seeds = len(_SEEDS_1)
    q = np.zeros((n * seeds, arm.nj))
    q[:, :3] = np.tile(_SEEDS_1, (n, 1))
    q = chains.elbow(q, np.repeat(R_elbow, seeds, axis=0), _SEED_SEARCH)
    reached = site_poses(arm, q, ["elbow_frame"]).rotation[:, 0]
    cost = rotation_angle(reached, np.repeat(R_elbow, seeds, axis=0)).reshape(n, seeds)
    cost = cost + 1e-3 * np.linalg.norm(q[:, :3], axis=1).reshape(n, seeds)
    q = chains.elbow(q.reshape(n, seeds, arm.nj)[np.arange(n), np.argmin(cost, axis=1)], R_elbow, _FINAL)
    q[:, 3] = np.clip(motion.elbow_flexion[index], arm.joint_lower[3], arm.joint_upper[3])
    return chains.hand(q, R_flange0, motion.elbow_flexion[index], _FINAL_NULL)


def map_arm(arm: RobotModel, motion: HumanArmMotion, geometry: ArmGeometry
            ) -> tuple[ArmMapping, ArmMapping, np.ndarray]:
    """Both mappings of N reaches; returns (direct, human_like, reachable (N,) bool).

    Args:
        arm: an arm instrumented by :func:`instrumented_arm`.
        motion: the retargeted human motion (:func:`human_motion`).
        geometry: the arm's :class:`ArmGeometry` (hand mounted on the flange).

    ``reachable`` is False where the final wrist target lies beyond the arm's reach (upper arm + forearm). The
    human-like joints of a reach that eqs. (2)-(4) leave with a joint at its limit are those of the final palm-pose
    solve on all joints from the direct mapping's, moved in its null space toward the eqs.' posture (the direct
    mapping's own where that leaves the palm farther from its target).
    """
    p_fp, R_fp = geometry.palm_in_flange
    limits = lambda q: np.clip(q, arm.joint_lower, arm.joint_upper)  # noqa: E731
    all_joints = JointMap(np.eye(arm.nj), np.zeros(arm.nj))
    chains = _Chains(arm)
    target = (motion.palm[:, -1], motion.R_palm[:, -1])
    flange_R = motion.R_palm @ R_fp.T  # (N, K, 3, 3)
    flange_p = motion.palm - np.einsum("nkij,j->nki", flange_R, p_fp)
    wrist_target = flange_p[:, -1] + np.einsum("nij,j->ni", flange_R[:, -1], geometry.wrist_in_flange)
    reach = np.linalg.norm(wrist_target - geometry.shoulder, axis=1)
    reachable = reach <= geometry.upper_arm + geometry.forearm

    def palm_task(k, rows=slice(None)):
        return pose_residual(arm, all_joints, arm.flange_site, target_position=flange_p[rows, k],
                             target_quaternion=matrix_to_quat(flange_R[rows, k]))

    def direct_solve(q, k, settings):
        return solve_clik(palm_task(k), q, settings, project=limits).q

    # the robot starts from the posture corresponding to the human's at the first instant the robot can copy
    # (upper arm within joint 2's range); eqs. (2)-(4) need corresponding initial postures
    upper = _unit(motion.elbow - motion.shoulder)
    within = np.degrees(np.arccos(np.clip(upper[..., 2], -1, 1))) <= np.degrees(arm.joint_upper[1])
    first = np.where(within.any(axis=1), np.argmax(within, axis=1), SAMPLES - 1)
    rows = np.arange(len(first))
    q_start = corresponding_posture(arm, motion, geometry, first)
    q = q_start.copy()
    for k in range(1, SAMPLES):  # (a) direct
        q = direct_solve(q, k, _FINAL if k == SAMPLES - 1 else _TRACK)
    q_direct = q
    # (b) human-like, eqs. (2)-(4) from the corresponding start
    start = site_poses(arm, q_start, ["elbow_frame", arm.flange_site])
    R_k_e, R_k_h = start.rotation[:, 0], start.rotation[:, 1]
    R_i_e = np.swapaxes(motion.R_upper_arm[rows, first], 1, 2)
    R_i_h = np.swapaxes(motion.R_palm[rows, first], 1, 2)
    q = q_start.copy()
    for k in range(1, SAMPLES):
        last = k == SAMPLES - 1
        moving = (k > first)[:, None]
        q_new = chains.elbow(q, motion.R_upper_arm[:, k] @ R_i_e @ R_k_e, _FINAL if last else _TRACK)  # eqs. (2)-(3)
        q_new = chains.hand(q_new, motion.R_palm[:, k] @ R_i_h @ R_k_h, motion.elbow_flexion[:, k],
                            _FINAL_NULL if last else _TRACK)  # eq. (4)
        q = np.where(moving, q_new, q)
    # (b') where the chains end at a joint limit, the palm pose on all joints, toward their posture in the null space
    # (the direct mapping's joints where that lands the palm farther off: a palm target the limits keep out of
    # reach pulls the null-space motion off it)
    limited = np.flatnonzero(((q <= arm.joint_lower) | (q >= arm.joint_upper)).any(axis=1))
    if limited.size:
        human_like = q[limited]
        solved = solve_clik(palm_task(SAMPLES - 1, limited), q_direct[limited], _FINAL_NULL,
                            null_velocity=lambda z: NULL_GAIN * (human_like - z),
                            bounds=(arm.joint_lower, arm.joint_upper)).q
        off = [np.linalg.norm(_palm_pose(arm, z, geometry)[0] - target[0][limited], axis=1)
               for z in (solved, q_direct[limited])]
        q[limited] = np.where((off[0] > off[1])[:, None], q_direct[limited], solved)
    return (_measures(arm, q_direct, motion, target, geometry), _measures(arm, q, motion, target, geometry), reachable)
