"""The synthetic human demonstrator: hand grasps of paper 1's object families and the arm reaching them.

For each demonstration (a plan of 50 by default: 11 spheres and 11 cylinders each grasped with a power and a
precision grasp, 6 boxes with a lateral grasp, rotating over the subjects):

- Hand: the ``human_hand`` model at the subject's hand length is placed by the grasp type's rule (power: palm on
  the object, spheres from above, cylinders from the side with the thumb up; precision: from above, palm away,
  thumb-index-middle tips on the sphere or around the cylinder's top; lateral: the box between the thumb pad and
  the radial side of the curled index finger), and each digit closes along its own joint path until one of its contact
  sites touches the object surface (or the path ends). Fingertips and palm pose are recorded in the object frame with
  the noise of an RGB-D fingertip tracker (FINGERTIP_NOISE, PALM_NOISE).
- Arm: a right human arm (:mod:`synergrasp.demonstration.human_arm`) stands at the subject's sternum (T8, with a
  small trunk yaw); its palm follows a minimum-jerk path (position and angle-axis orientation, 10 t^3 - 15 t^4 +
  6 t^5) from a relaxed posture to the grasp, tracked by CLIK with a comfortable posture in the null space; the
  segments T8, RightShoulder, RightUpperArm, RightForeArm, RightHand are written as MVNX at FRAME_RATE.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp._validation import check_fits_in_memory, check_int
from synergrasp.demonstration.folder import HAND_FILE
from synergrasp.demonstration.human_arm import ELBOW_JOINT, human_arm_model, human_hand_model, palm_in_hand
from synergrasp.demonstration.mvnx import MvnxRecording, write_mvnx
from synergrasp.ik.clik import ClikSettings, solve_clik
from synergrasp.ik.tasks import JointMap, pose_residual
from synergrasp.io.demonstration import write_hand_recording
from synergrasp.io.recording import FINGERTIP_NAMES, HandRecording
from synergrasp.objects import FAMILIES, PAPER1_FAMILIES, parse_spec
from synergrasp.robots import body_poses, site_poses
from synergrasp.robots.human_hand import DEFAULT_HAND_LENGTH
from synergrasp.spatial import axis_angle_matrix, matrix_log, matrix_to_quat, rotation_about_z

HAND_LENGTH_MEAN, HAND_LENGTH_SPREAD = DEFAULT_HAND_LENGTH, 0.012  # [m] subjects' hand lengths (proxy)
FINGERTIP_NOISE = 0.003  # [m] standard deviation per axis of the RGB-D fingertip tracker (a few mm)
PALM_NOISE = (0.002, np.deg2rad(1.5))  # [m], [rad] palm position and orientation noise
FRAME_RATE = 60.0  # [Hz] MVN's usual rate
SUBJECT_BYTES = 2**20  # [bytes] held per subject while the demonstrations are made (over-estimated)
REACH_DURATION = (1.0, 1.6)  # [s] range of reach durations
T8_GLOBAL = (0.0, 0.0, 1.35)  # [m] sternum position in the global frame (a standing subject)
T8_YAW = np.deg2rad(8.0)  # [rad] largest trunk yaw
OBJECT_FROM_SHOULDER = ((0.40, -0.06, -0.08), (0.48, 0.04, 0.02))  # [m] box of object centres, T8 axes (in front, below the shoulder: a reach the LWR can copy)
BOX_WIDTH, BOX_HEIGHT = (0.02, 0.035), (0.05, 0.08)  # [m] box sides the paper leaves open (proxies)
REST_POSTURE = np.array([0.1, 0.15, 0.0, 0.3, 0.0, 0.0, 0.0])  # [rad] relaxed arm, human arm joint order
COMFORT_POSTURE = np.array([1.3, 0.25, 0.3, 1.3, 0.0, 0.0, 0.0])  # [rad] null-space attractor while reaching
SEGMENTS = ("T8", "RightShoulder", "RightUpperArm", "RightForeArm", "RightHand")

_DIGIT_JOINTS = {
    "thumb": ("thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp", "thumb_ip"),
    **{f: (f"{f}_mcp_abd", f"{f}_mcp", f"{f}_pip", f"{f}_dip") for f in FINGERTIP_NAMES[1:]},
}
# digit paths (open, closed) [rad] in _DIGIT_JOINTS order; a digit whose path is None keeps its "closed" posture
_PATHS = {
    "power": {
        "thumb": ((-0.2, 0.5, 0.0, 0.0), (0.6, 1.0, 1.3, 1.3)),
        "index": ((0.1, 0.0, 0.0, 0.0), (0.1, 1.5, 1.7, 1.3)),
        "middle": ((0.0, 0.0, 0.0, 0.0), (0.0, 1.5, 1.7, 1.3)),
        "ring": ((-0.1, 0.0, 0.0, 0.0), (-0.1, 1.5, 1.7, 1.3)),
        "little": ((-0.25, 0.0, 0.0, 0.0), (-0.25, 1.5, 1.7, 1.3)),
    },
    "precision": {
        "thumb": ((-0.2, 0.6, 0.0, 0.0), (0.5, 1.0, 0.9, 0.9)),
        "index": ((0.05, 0.0, 0.0, 0.0), (0.05, 1.3, 1.3, 0.8)),
        "middle": ((0.0, 0.0, 0.0, 0.0), (0.0, 1.3, 1.3, 0.8)),
        "ring": ((-0.1, 0.3, 0.3, 0.2), (-0.1, 1.2, 1.5, 1.0)),
        "little": ((-0.2, 0.3, 0.3, 0.2), (-0.2, 1.2, 1.5, 1.0)),
    },
    "lateral": {
        "thumb": ((-0.4, 0.2, 0.1, 0.1), (0.6, 0.2, 0.6, 0.5)),
        "index": (None, (0.0, 1.2, 1.4, 0.9)),
        "middle": (None, (0.0, 1.4, 1.5, 1.0)),
        "ring": (None, (0.0, 1.4, 1.5, 1.0)),
        "little": (None, (0.0, 1.4, 1.5, 1.0)),
    },
}
_CLOSURE_STEPS = 80


@dataclass(frozen=True)
class DemonstrationTask:
    """One planned demonstration: object spec, its family and paper-1 dimensions (diameter, height, length) [m],
    grasp type and subject id."""

    object_spec: str
    family: str
    dimensions: tuple[float, float, float]
    grasp_type: str
    subject: int


def demonstration_plan(n_subjects: int = 5, seed: int = 0) -> list[DemonstrationTask]:
    """The 50 demonstrations: 11 spheres and 11 cylinders (power and precision), 6 boxes (lateral), over subjects."""
    n_subjects = check_fits_in_memory("subjects", check_int("subjects", n_subjects, minimum=1), SUBJECT_BYTES)
    rng = np.random.default_rng(seed)
    sphere, cylinder, box = (PAPER1_FAMILIES[name] for name in ("sphere", "cylinder", "box"))
    objects = []
    for d in np.linspace(sphere["diameter"].low, sphere["diameter"].high, 11):
        objects += [(FAMILIES["sphere"].spec(diameter=d), "sphere", (d, d, 0.0), t) for t in ("power", "precision")]
    heights = rng.uniform(cylinder["height"].low, cylinder["height"].high, 11)
    for d, h in zip(np.linspace(cylinder["diameter"].low, cylinder["diameter"].high, 11), heights):
        objects += [(FAMILIES["cylinder"].spec(diameter=d, height=h), "cylinder", (d, h, 0.0), t)
                    for t in ("power", "precision")]
    for length in np.linspace(box["length"].low, box["length"].high, 6):
        width, height = rng.uniform(*BOX_WIDTH), rng.uniform(*BOX_HEIGHT)
        objects.append((FAMILIES["box"].spec(length=length, width=width, height=height), "box",
                        (width, height, length), "lateral"))
    order = rng.permutation(len(objects))
    return [DemonstrationTask(*objects[i][:2], tuple(float(v) for v in objects[i][2]), objects[i][3], k % n_subjects)
            for k, i in enumerate(order)]


def _frame(z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) with +z along ``z`` and +x as close to ``x`` as possible (columns x, y, z)."""
    z = z / np.linalg.norm(z)
    x = x - z * (x @ z)
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _palm_pose(task: DemonstrationTask, hand_length: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Palm pose (position (3,) [m], rotation (3, 3)) in the object frame by the grasp type's placement rule.

    Object frames share the global frame's axes (z up); the subject stands at -x of the object.
    """
    hl = hand_length
    d, h, _ = task.dimensions
    r = d / 2
    top = task.family == "sphere" or task.grasp_type == "precision"
    if top:  # from above, palm down: spheres, and the tripod precision grasp of a cylinder's top
        yaw = rng.uniform(-0.35, 0.35)
        distal = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        R = _frame(np.array([0.0, 0.0, -1.0]), np.cross(distal, [0.0, 0.0, -1.0]))
        gap, back = (0.004, 0.12 * hl) if task.grasp_type == "power" else (0.22 * hl, 0.22 * hl)
        top_height = r if task.family == "sphere" else h / 2
        position = np.array([0.0, 0.0, top_height + gap]) - back * R[:, 1]
        return position, R
    if task.family == "cylinder":  # power grasp from the side, thumb up
        phi = rng.uniform(np.deg2rad(60), np.deg2rad(90))
        approach = np.array([np.cos(phi), np.sin(phi), 0.0])
        R = _frame(approach, np.array([0.0, 0.0, 1.0]))
        position = -approach * (r + 0.004) - 0.15 * hl * R[:, 1] + np.array([0.0, 0.0, rng.uniform(-0.2, 0.2) * h])
        return position, R
    # box, lateral: radial (+x of the hand) along +y of the box; fingers forward and down
    tilt = rng.uniform(0.35, 0.7)
    distal = np.array([np.cos(tilt), 0.0, -np.sin(tilt)])
    R = np.column_stack([[0.0, 1.0, 0.0], distal, np.cross([0.0, 1.0, 0.0], distal)])
    return np.zeros(3), R


def _tracker_orientation(R: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Palm orientations (N, 3, 3) as the tracker reports them: turned about random axes by PALM_NOISE[1] rms."""
    turn = rng.normal(0.0, PALM_NOISE[1] / np.sqrt(3), (len(R), 3))
    angle = np.linalg.norm(turn, axis=1)
    return axis_angle_matrix(turn / np.maximum(angle, 1e-12)[:, None], angle) @ R


def _index_radial_point(hand, q: np.ndarray) -> np.ndarray:
    """Point (3,) [m] on the radial side of the index middle phalanx, hand frame."""
    poses = body_poses(hand, q, ["index_middle", "index_distal"])
    radius = float(hand.mj_model.geom_size[hand.mj_model.geom("index_middle").id][0])
    return poses.position.mean(axis=0) + radius * np.array([1.0, 0.0, 0.0])


def _hand_posture(task: DemonstrationTask, hand_length: float, rng: np.random.Generator):
    """Joint angles (20,) [rad] and palm pose in the object frame of one synthetic grasp."""
    hand = human_hand_model(hand_length)
    obj = parse_spec(task.object_spec)
    palm_position, R_object_palm = _palm_pose(task, hand_length, rng)
    palm_in_root, palm_rot_in_root = palm_in_hand(hand_length)
    paths = _PATHS[task.grasp_type]
    q = np.zeros(hand.nj)
    for digit, (_, closed) in paths.items():
        q[[hand.joint_index(j) for j in _DIGIT_JOINTS[digit]]] = closed
    R_object_root = R_object_palm @ palm_rot_in_root.T
    if task.grasp_type == "lateral":  # the index's radial side on the box's -y face, near its top edge
        _, height, length = task.dimensions
        width = task.dimensions[0]
        contact = np.array([rng.uniform(-0.2, 0.2) * length, -width / 2, height / 2 - rng.uniform(0.012, 0.02)])
        root_position = contact - R_object_root @ _index_radial_point(hand, q)
        palm_position = root_position + R_object_root @ palm_in_root
    else:
        root_position = palm_position - R_object_root @ palm_in_root
    t = np.linspace(0.0, 1.0, _CLOSURE_STEPS)
    grid = np.repeat(q[None], _CLOSURE_STEPS, axis=0)
    moving = {}
    for digit, (open_, closed) in paths.items():
        if open_ is None:
            continue
        columns = [hand.joint_index(j) for j in _DIGIT_JOINTS[digit]]
        grid[:, columns] = np.array(open_) + t[:, None] * (np.array(closed) - np.array(open_))
        moving[digit] = columns
    contact_sites = hand.contact_sites
    points = site_poses(hand, grid, contact_sites, base_position=root_position, base_rotation=R_object_root).position
    distance = obj.signed_distance(points.reshape(-1, 3)).reshape(_CLOSURE_STEPS, len(contact_sites))
    for digit, columns in moving.items():
        own = [k for k, s in enumerate(contact_sites) if s.startswith(digit + "_")]
        touching = np.any(distance[:, own] <= 0.0, axis=1)
        stop = int(np.argmax(touching)) if touching.any() else _CLOSURE_STEPS - 1
        q[columns] = grid[stop, columns]
    q = np.clip(q, hand.joint_lower, hand.joint_upper)
    tips = site_poses(hand, q, hand.fingertip_sites, base_position=root_position, base_rotation=R_object_root).position
    return q, palm_position, R_object_palm, tips


def _minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """The minimum-jerk time law s = 10 tau^3 - 15 tau^4 + 6 tau^5 on tau in [0, 1]."""
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def _reach(hand_lengths: np.ndarray, T_global_palm: tuple[np.ndarray, np.ndarray], T8: tuple[np.ndarray, np.ndarray],
           durations: np.ndarray) -> list[np.ndarray]:
    """Human arm joint trajectories (one (F_i, 7) array per reach) ending at the palm poses, batched over reaches."""
    palm_position, palm_rotation = T_global_palm
    t8_position, t8_rotation = T8
    n = len(durations)
    goal_p = np.einsum("bji,bj->bi", t8_rotation, palm_position - t8_position)  # in the T8 frame
    goal_R = np.swapaxes(t8_rotation, 1, 2) @ palm_rotation
    lengths = np.unique(hand_lengths)
    trajectories: list[np.ndarray] = [np.empty(0)] * n
    for hl in lengths:  # one arm model per subject
        rows = np.flatnonzero(hand_lengths == hl)
        arm = human_arm_model(float(hl))
        start = site_poses(arm, np.repeat(REST_POSTURE[None], len(rows), axis=0), ["palm"])
        p0, R0 = start.position[:, 0], start.rotation[:, 0]
        rotvec = matrix_log(np.swapaxes(R0, 1, 2) @ goal_R[rows])
        angle = np.linalg.norm(rotvec, axis=1)
        axis = rotvec / np.maximum(angle, 1e-12)[:, None]
        frames = np.ceil(durations[rows] * FRAME_RATE).astype(int) + 1
        q = np.repeat(REST_POSTURE[None], len(rows), axis=0)
        history = []
        settings = ClikSettings(max_iterations=8)
        comfort = lambda q_: 2.0 * (COMFORT_POSTURE - q_)  # noqa: E731
        limits = lambda q_: np.clip(q_, arm.joint_lower, arm.joint_upper)  # noqa: E731
        for k in range(int(frames.max())):
            tau = np.minimum(k / (frames - 1), 1.0)
            s = _minimum_jerk(tau)
            p_d = p0 + s[:, None] * (goal_p[rows] - p0)
            R_d = R0 @ axis_angle_matrix(axis, s * angle)
            last = k == frames.max() - 1
            residual = pose_residual(arm, JointMap.subset(arm, range(arm.nj), q), "palm",
                                     target_position=p_d, target_quaternion=matrix_to_quat(R_d))
            step = ClikSettings(max_iterations=200) if last else settings
            result = solve_clik(residual, np.zeros_like(q) + q, step, null_velocity=comfort, project=limits)
            q = result.q
            history.append(q)
        history = np.stack(history, axis=1)
        for i, row in enumerate(rows):
            trajectories[row] = history[i, : frames[i]]
            trajectories[row][-1] = history[i, -1]
    return trajectories


def _mvnx(arm_q: np.ndarray, hand_length: float, t8_position: np.ndarray, t8_rotation: np.ndarray,
          subject: int, comment: str) -> MvnxRecording:
    arm = human_arm_model(hand_length)
    poses = body_poses(arm, arm_q, SEGMENTS)
    position = t8_position + np.einsum("ij,fsj->fsi", t8_rotation, poses.position)
    rotation = t8_rotation @ poses.rotation
    frames = len(arm_q)
    return MvnxRecording(
        segments=SEGMENTS, frame_rate=FRAME_RATE, time=np.arange(frames) * 1000.0 / FRAME_RATE,
        index=np.arange(frames), orientation=matrix_to_quat(rotation), position=position,
        subject=f"subject{subject}", comment=comment,
    )


def synthesize_demonstrations(
    out_dir: str | Path, n_subjects: int = 5, seed: int = 0, n_demonstrations: int | None = None,
    rgbd: bool = False,
) -> tuple[Path, HandRecording]:
    """Write ``hand_demonstrations.h5`` and one MVNX file per demonstration into ``out_dir``; return the hand file's
    path and its content. ``n_demonstrations`` keeps only the first ones of the plan (default: all 50). With
    ``rgbd``, also one frames folder per demonstration, ``rgbd/NNN`` (:func:`synergrasp.demonstration.rgbd.
    write_rgbd_grasp`: the marked hand at its true posture, the truth kept; its own random numbers, so the rest of
    the output is the same with or without it)."""
    plan = demonstration_plan(n_subjects, seed)  # the counts are checked before anything is written
    if n_demonstrations is not None:
        plan = plan[: check_int("n_demonstrations", n_demonstrations, minimum=1, maximum=len(plan))]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    n = len(plan)
    subject_lengths = np.clip(rng.normal(HAND_LENGTH_MEAN, HAND_LENGTH_SPREAD, n_subjects), 0.16, 0.22)
    hand_lengths = subject_lengths[[task.subject for task in plan]]
    joints, palm_p, palm_R, tips = [], [], [], []
    for task, hl in zip(plan, hand_lengths):
        q, p, R, tip = _hand_posture(task, float(hl), rng)
        joints.append(q), palm_p.append(p), palm_R.append(R), tips.append(tip)
    palm_p, palm_R, tips = np.array(palm_p), np.array(palm_R), np.array(tips)
    # where the objects stand: in front of the subject's right shoulder, trunk slightly turned
    yaw = rng.uniform(-T8_YAW, T8_YAW, n)
    t8_rotation = np.array([rotation_about_z(a) for a in yaw])
    t8_position = np.broadcast_to(np.array(T8_GLOBAL), (n, 3))
    shoulders = np.array([site_poses(human_arm_model(float(hl)), np.zeros(7), ["shoulder"]).position[0]
                          for hl in hand_lengths])
    low, high = (np.array(v) for v in OBJECT_FROM_SHOULDER)
    offset = shoulders + rng.uniform(low, high, (n, 3))
    object_position = t8_position + np.einsum("bij,bj->bi", t8_rotation, offset)
    object_rotation = np.repeat(np.eye(3)[None], n, axis=0)
    T_global_palm = (object_position + np.einsum("bij,bj->bi", object_rotation, palm_p), object_rotation @ palm_R)
    durations = rng.uniform(*REACH_DURATION, n)
    trajectories = _reach(hand_lengths, T_global_palm, (t8_position, t8_rotation), durations)
    names = []
    for k, (task, q_arm) in enumerate(zip(plan, trajectories)):
        name = f"arm_{k:03d}.mvnx"
        write_mvnx(out / name, _mvnx(q_arm, float(hand_lengths[k]), t8_position[k], t8_rotation[k], task.subject,
                                     f"demonstration {k}: {task.grasp_type} grasp of {task.object_spec}"))
        names.append(name)
    noisy_tips = tips + rng.normal(0.0, FINGERTIP_NOISE, tips.shape)
    noisy_p = palm_p + rng.normal(0.0, PALM_NOISE[0], palm_p.shape)
    noisy_R = _tracker_orientation(palm_R, rng)
    recording = HandRecording(
        object_spec=tuple(t.object_spec for t in plan), object_family=tuple(t.family for t in plan),
        object_dimensions=np.array([t.dimensions for t in plan]), grasp_type=tuple(t.grasp_type for t in plan),
        fingertips=noisy_tips, palm_position=noisy_p, palm_quaternion=matrix_to_quat(noisy_R),
        subject=np.array([t.subject for t in plan], dtype=np.int64), hand_length=hand_lengths,
        object_position_global=object_position, object_quaternion_global=matrix_to_quat(object_rotation),
        arm_recording=tuple(names), human_joints=np.array(joints),
    )
    path = out / HAND_FILE
    write_hand_recording(path, recording)
    if rgbd:
        _write_rgbd(out / RGBD_FOLDER, recording, np.array(joints), palm_p, palm_R, seed)
    return path, recording


RGBD_FOLDER = "rgbd"


def _write_rgbd(folder: Path, recording: HandRecording, joints: np.ndarray, palm_p: np.ndarray, palm_R: np.ndarray,
                seed: int) -> None:
    from synergrasp.demonstration.rgbd import RgbdRenderer, write_rgbd_grasp

    rng = np.random.default_rng([seed, 1])
    renderers: dict[float, RgbdRenderer] = {}
    try:
        for k in range(len(recording)):
            hand_length = float(recording.hand_length[k])
            renderer = renderers.get(hand_length) or renderers.setdefault(hand_length, RgbdRenderer(hand_length))
            scene = {"object": recording.object_spec[k], "family": recording.object_family[k],
                     "dimensions": recording.object_dimensions[k].tolist(), "grasp": recording.grasp_type[k],
                     "hand_length": hand_length, "subject": int(recording.subject[k]),
                     "arm_recording": f"../../{recording.arm_recording[k]}",
                     "object_position_global": recording.object_position_global[k].tolist(),
                     "object_quaternion_global": recording.object_quaternion_global[k].tolist()}
            write_rgbd_grasp(folder / f"{k:03d}", renderer, joints[k], palm_p[k], palm_R[k], scene, rng)
    finally:
        for renderer in renderers.values():
            renderer.close()


def true_elbow_flexion(recording: MvnxRecording) -> np.ndarray:
    """(F,) [rad] elbow flexion of an MVNX recording from segment positions (angle between upper arm and forearm)."""
    shoulder, elbow, wrist = (recording.position[:, recording.segment(s)] for s in
                              ("RightUpperArm", "RightForeArm", "RightHand"))
    a, b = elbow - shoulder, wrist - elbow
    cosine = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.arccos(np.clip(cosine, -1.0, 1.0))


__all__ = ["DemonstrationTask", "demonstration_plan", "synthesize_demonstrations", "true_elbow_flexion", "ELBOW_JOINT"]
