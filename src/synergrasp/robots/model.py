"""The immutable robot model: an MJCF file compiled by MuJoCo, plus what MJCF cannot say (the sidecar).

A :class:`RobotModel` never changes after loading. Per-call state (configurations) lives in the arrays passed to the
functions of :mod:`synergrasp.robots.kinematics`, Pinocchio-style.

MJCF is the single source of truth for geometry, joints, limits, couplings and actuators. What MJCF cannot say (which
site is the palm frame, the approach axis, which sites are contact candidates) comes from a small TOML sidecar:
``<name>.toml`` beside a built-in model, or for a user's MJCF file ``hand.xml`` the file ``hand.synergrasp.toml``
(or ``hand.toml``) beside it, or one named explicitly: ``load_robot(spec, sidecar=PATH)``, or in the hand spec
itself, ``hand.xml?sidecar=PATH`` (what the command line's ``--sidecar`` makes, and what a grasp file stores, so later
commands load the same hand). What a hand's sidecar does not name is inferred from
the MJCF (:mod:`synergrasp.robots.inference`): the root body (below a forearm and wrist), the palm frame and approach
axis, the fingertips; the contact candidates are then the fingertips, the palm and the MJCF's own sites.

Sidecar keys (all optional for a user hand)::

    kind = "hand"                     # "hand" | "arm" | "arm_hand"
    root_body = "base"                # default: hands, the palm (robots.inference); else the first body under
                                      #   <worldbody>
    palm_site = "palm"                # hands: site whose frame is the palm frame
    approach_axis = [0.0, 0.0, 1.0]   # hands: approach direction in the palm site frame
    fingertip_sites = ["f1_tip", ...]
    contact_sites = ["f1_tip", ...]   # contact candidates (fingertips, phalanx pads, palm)
    flange_site = "flange"            # arms: where a hand mounts
    max_velocity = [...]              # arms: joint speed limits [rad/s], MJCF has no field for them
    posture_actuators = ["spread"]    # hands: actuators held at the grasp's value while the others close
    backdrivable = true               # hands: false locks the joints once closed (worm gears)
    clutch_couplings = ["f1_clutch"]  # hands: joint equalities a clutch releases (the Barrett TorqueSwitch)
    digit_bases = ["thumb_base", ...] # hands: the body at the base of each fingertip's digit (fingertip mapping)
    opposition_actuator = "thumb_opp" # hands: the actuator that opposes the thumb (default: robots.hand_closing.
                                      #   opposition infers it; the placement tries values)
    palm_axes = [[0, 1, 0], ...]      # hands: the anatomical palm axes (columns: radial, distal, palmar) in the
                                      #   palm site frame, 3 rows (fingertip mapping from a human hand)
    home = { a2 = -0.5, a4 = 1.4 }    # the home posture [rad or m] by joint name (default: the MJCF keyframe
                                      #   "home", else qpos0; joints not named keep that default)
    hand_prefix = "svh_"              # arm_hand: the prefix <attach> gave the hand's names
    closing_directions = { f1 = -1 }  # hands: the way an actuator closes (1, -1, or 0 to hold it), over the
                                      #   geometric guess (robots.hand_closing)
    [sites.palm]                      # sites the MJCF lacks, by body + offset (a frame for palm_site and the
    body = "base"                     #   other site keys): pos [m] and quat (w, x, y, z) in the body frame
    pos = [0.0, 0.0, 0.09]
    quat = [1.0, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.digest import model_digest
from synergrasp.errors import InvalidParameterError, ModelError, NotFoundError
from synergrasp.robots.inference import PALM_SITE, body_descends_from, infer_root_body, inferred_sites
from synergrasp.robots.linkage import fit_linkage
from synergrasp.spatial import quat_to_matrix

MODELS_DIR = Path(__file__).parent / "models"
"""Folder of the built-in MJCF files and their sidecars."""

KINDS = ("hand", "arm", "arm_hand")
_SIDECAR_KEYS = {
    "kind",
    "root_body",
    "palm_site",
    "approach_axis",
    "fingertip_sites",
    "contact_sites",
    "flange_site",
    "max_velocity",
    "description",
    "posture_actuators",
    "backdrivable",
    "clutch_couplings",
    "digit_bases",
    "opposition_actuator",
    "palm_axes",
    "home",
    "hand_prefix",
    "closing_directions",
    "sites",
}


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class KinematicTree:
    """The MJCF body tree below the root body, flattened once into index arrays for batched kinematics.

    Bodies are numbered ``0 .. nbody-1`` in MuJoCo's (topological) order, body 0 being the robot's root body.
    Poses are computed in the root body frame.
    """

    body_names: tuple[str, ...]
    body_parent: np.ndarray  # (nbody,) int, -1 for the root
    body_pos: np.ndarray  # (nbody, 3) [m] position in the parent frame
    body_rot: np.ndarray  # (nbody, 3, 3) orientation in the parent frame
    body_joints: tuple[tuple[int, ...], ...]  # per body, indices into the joint list, in MJCF order
    joint_is_hinge: np.ndarray  # (nj,) bool; False means slide
    joint_pos: np.ndarray  # (nj, 3) [m] joint anchor in its body frame
    joint_axis: np.ndarray  # (nj, 3) unit axis in its body frame
    joint_ref: np.ndarray  # (nj,) [rad or m] MuJoCo's qpos0 (the joint's `ref`)
    joint_body: np.ndarray  # (nj,) int, the body that carries each joint
    site_names: tuple[str, ...]
    site_body: np.ndarray  # (nsite,) int
    site_pos: np.ndarray  # (nsite, 3) [m] in the body frame
    site_rot: np.ndarray  # (nsite, 3, 3) in the body frame
    body_ancestors: tuple[frozenset[int], ...] = field(repr=False)  # per body, itself and all its ancestors
    mj_body: np.ndarray = field(repr=False)  # (nbody,) int, each body's id in the compiled MuJoCo model
    mj_joint: np.ndarray = field(repr=False)  # (nj,) int, each joint's MuJoCo id
    mj_site: np.ndarray = field(repr=False)  # (nsite,) int, each site's MuJoCo id


@dataclass(frozen=True)
class Mount:
    """Where a robot's root body sits in its MJCF at qpos0, and the bodies above it (a forearm, a wrist), rigid with
    it in every scene (their joints, a hand's ``mount_joints``, are held at qpos0).

    Attributes:
        bodies: MuJoCo ids of the bodies above the root, from its parent up to the child of the world (empty when the
            root is that child).
        position, rotation: (n, 3) [m] and (n, 3, 3) their poses in the root frame.
        top: name of the child of the world the root hangs from (the root itself when ``bodies`` is empty).
        root_position, root_rotation: (3,) [m] and (3, 3) the root's pose in the MJCF's world frame.
    """

    bodies: tuple[int, ...]
    position: np.ndarray
    rotation: np.ndarray
    top: str
    root_position: np.ndarray
    root_rotation: np.ndarray


@dataclass(frozen=True, eq=False)
class RobotModel:
    """An immutable robot description compiled from MJCF.

    Joints are the model's hinge and slide joints in MJCF order; ``nj`` of them. The *actuated* coordinates are the
    joints that no equality constraint makes follow another joint (for the built-in hands, exactly the joints that
    carry an actuator); ``na`` of them. Every joint configuration the hand can take is
    ``joints = coupling @ actuated + coupling_offset``.

    Attributes:
        name: built-in name, or the MJCF path as given.
        kind: "hand", "arm" or "arm_hand".
        mjcf_path: the MJCF file (None for a model compiled from a string).
        mj_model: the compiled MuJoCo model. Treat it as read-only; make an ``mujoco.MjData`` for state.
        root_body: name of the robot's root body (the hand base). Kinematics is expressed in its frame. A hand's
            joints on it or above it are the mount (``mount_joints``), not the hand's.
        joint_names: (nj,) names.
        joint_lower, joint_upper: (nj,) joint limits [rad] (or [m] for slide joints).
        actuated_joints: (na,) indices into ``joint_names`` of the actuated coordinates.
        coupling: (nj, na) matrix C with joints = C @ actuated + offset.
        coupling_offset: (nj,) [rad].
        actuator_names: names of the robot's MJCF actuators (a hand's mount actuators are not among them).
        palm_site, approach_axis: hands: the palm frame's site and the approach direction (3,) in that frame.
        fingertip_sites, contact_sites: hands: site names.
        flange_site: arms: site where a hand mounts.
        max_velocity: arms: (nj,) joint speed limits [rad/s], or None.
        tree: the flattened kinematic tree used by :mod:`synergrasp.robots.kinematics`.
        posture_actuators: hands: actuators that set the posture (finger spread, thumb opposition) and hold the
            grasp's value while the others open and close; () closes every actuator.
        backdrivable: False for drives that hold their position under any load once closed (the Barrett's worm
            gears): the physics locks the joints after the closing.
        clutch_couplings: joint equalities (distal follows proximal) that a clutch releases when the proximal link
            is blocked (the Barrett TorqueSwitch); () for none.
        digit_bases: hands: the body at the base of each digit, in ``fingertip_sites`` order (the fingertip mapping
            scales each digit about its base); () when the sidecar names none.
        opposition_actuator: hands: the actuator that turns the thumb into opposition, or None (then
            :func:`synergrasp.robots.hand_closing.opposition` infers one).
        palm_axes: hands: (3, 3) the anatomical palm axes (columns: radial, distal, palmar) in the palm site frame,
            or None when the sidecar does not say (the fingertip mapping needs them).
        home: (nj,) the home posture [rad or m], within the joint limits.
        hand_prefix: arm_hand: the prefix of the hand's names in the combined model ("" for none).
        closing_overrides: hands: (actuator, +1 / -1 / 0) pairs of the sidecar's ``closing_directions``, over the
            geometric guess of :func:`synergrasp.robots.hand_closing.closing_directions`.
        sidecar_sites: the sites the sidecar adds to the MJCF, (name, body, pos (3,) [m], quat (4,)), and the
            inferred ones; every scene built from the MJCF file adds them too (:func:`add_sidecar_sites`).
        actuator_coordinates: (nu,) int, per actuator (``actuator_names`` order) the actuated coordinate it drives.
        actuator_gain, actuator_bias: (nu,) the control that puts each actuator at a coordinate, as
            ``gain x coordinate + bias``: its length (gear x coefficients through the coupling), in the units of
            its control (:meth:`actuator_controls`).
        mount_joints: a hand's joints on its root body or above it (a wrist): held at qpos0 in the scenes, their
            actuators not the hand's.
        inferred: the sidecar keys that were inferred from the MJCF ("root_body", "palm_site", ...).
        sidecar_path: the sidecar file read (beside the MJCF file, or named), None when there was none.
        linkage_closure: [m] for a robot with a closed-chain linkage, the widest its loops open under the coupling
            fitted from MuJoCo's equilibrium (:mod:`synergrasp.robots.linkage`); None without one.
        linkage_equalities: the names of the connect and weld equalities that close its loops.
    """

    name: str
    kind: str
    mjcf_path: Path | None
    mj_model: mujoco.MjModel = field(repr=False)
    root_body: str
    joint_names: tuple[str, ...]
    joint_lower: np.ndarray = field(repr=False)
    joint_upper: np.ndarray = field(repr=False)
    actuated_joints: np.ndarray = field(repr=False)
    coupling: np.ndarray = field(repr=False)
    coupling_offset: np.ndarray = field(repr=False)
    actuator_names: tuple[str, ...]
    palm_site: str | None
    approach_axis: np.ndarray | None = field(repr=False)
    fingertip_sites: tuple[str, ...]
    contact_sites: tuple[str, ...]
    flange_site: str | None
    max_velocity: np.ndarray | None = field(repr=False)
    tree: KinematicTree = field(repr=False)
    description: str = ""
    posture_actuators: tuple[str, ...] = ()
    backdrivable: bool = True
    clutch_couplings: tuple[str, ...] = ()
    digit_bases: tuple[str, ...] = ()
    opposition_actuator: str | None = None
    palm_axes: np.ndarray | None = field(default=None, repr=False)
    home: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]  (always set by compile_model)
    hand_prefix: str = ""
    closing_overrides: tuple[tuple[str, int], ...] = ()
    sidecar_sites: tuple[tuple[str, str, tuple[float, ...], tuple[float, ...]], ...] = ()
    actuator_coordinates: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]  (compile_model)
    actuator_gain: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]  (compile_model)
    actuator_bias: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]  (compile_model)
    mount_joints: tuple[str, ...] = ()
    sidecar_path: Path | None = None
    linkage_closure: float | None = None
    linkage_equalities: tuple[str, ...] = ()
    inferred: tuple[str, ...] = ()

    @property
    def nj(self) -> int:
        """Number of hinge/slide joints."""
        return len(self.joint_names)

    @property
    def na(self) -> int:
        """Number of actuated coordinates."""
        return len(self.actuated_joints)

    @property
    def actuated_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, in the order of the actuated coordinates."""
        return tuple(self.joint_names[i] for i in self.actuated_joints)

    @property
    def actuated_lower(self) -> np.ndarray:
        """(na,) lower limits of the actuated coordinates."""
        return self.joint_lower[self.actuated_joints]

    @property
    def actuated_upper(self) -> np.ndarray:
        """(na,) upper limits of the actuated coordinates."""
        return self.joint_upper[self.actuated_joints]

    @cached_property
    def mount(self) -> Mount:
        """The root's pose in the MJCF and the bodies above it (:class:`Mount`), at qpos0."""
        m = self.mj_model
        data = mujoco.MjData(m)
        mujoco.mj_kinematics(m, data)
        root = int(self.tree.mj_body[0])
        R_root = data.xmat[root].reshape(3, 3).copy()
        p_root = data.xpos[root].copy()
        bodies = []
        body = int(m.body_parentid[root])
        while body > 0:
            bodies.append(body)
            body = int(m.body_parentid[body])
        return Mount(
            bodies=tuple(bodies),
            position=_readonly(np.array([R_root.T @ (data.xpos[b] - p_root) for b in bodies]).reshape(-1, 3)),
            rotation=_readonly(np.array([R_root.T @ data.xmat[b].reshape(3, 3) for b in bodies]).reshape(-1, 3, 3)),
            top=_name(m, mujoco.mjtObj.mjOBJ_BODY, bodies[-1] if bodies else root),
            root_position=_readonly(p_root),
            root_rotation=_readonly(R_root),
        )

    def content_digest(self) -> str:
        """A digest of what the robot was loaded from (:func:`synergrasp.digest.model_digest` of its compiled model
        with its sidecar's text): it changes when the MJCF, a file it includes, a mesh it reads or the sidecar is
        edited."""
        sidecar = self.sidecar_path.read_text() if self.sidecar_path is not None and self.sidecar_path.is_file() else ""
        return model_digest(self.mj_model, sidecar)

    def actuator_controls(self, actuated: np.ndarray) -> np.ndarray:
        """The controls (batch, nu) of the robot's actuators (``actuator_names`` order) that put each at the length
        of actuated coordinates (batch, na): a joint actuator's length is ``gear x joint``, a fixed tendon's
        ``gear x sum(coef x joint)``. A position servo's control is its target length; a servo with a fixed gain
        and an affine bias (``force = g ctrl + b0 + b1 length + b2 velocity``, b1 < 0) rests where
        ``ctrl = -(b0 + b1 length) / g`` (the Robotiq 2F-85's 0-255)."""
        actuated = np.asarray(actuated, dtype=np.float64)
        return self.actuator_gain * actuated[..., self.actuator_coordinates] + self.actuator_bias

    def actuator_coordinate(self, actuator: str) -> int:
        """The index into the actuated coordinates of the joint that actuator ``actuator`` (its name) drives."""
        if actuator not in self.actuator_names:
            raise NotFoundError("actuator", actuator, self.actuator_names)
        return int(self.actuator_coordinates[self.actuator_names.index(actuator)])

    def joint_index(self, name: str) -> int:
        """Index of joint ``name`` in ``joint_names``."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise NotFoundError("joint", name, self.joint_names) from None

    def site_index(self, name: str) -> int:
        """Index of site ``name`` in the kinematic tree's site list."""
        try:
            return self.tree.site_names.index(name)
        except ValueError:
            raise NotFoundError("site", name, self.tree.site_names) from None

    def chain_joints(self, site: str) -> tuple[str, ...]:
        """Names of the joints that move site ``site`` (those of its body and the body's ancestors), in joint order:
        for an arm with a hand, the arm's joints are the chain of the palm site."""
        ancestors = self.tree.body_ancestors[int(self.tree.site_body[self.site_index(site)])]
        return tuple(n for n, body in zip(self.joint_names, self.tree.joint_body) if int(body) in ancestors)

    def joints_from_actuated(self, actuated: np.ndarray) -> np.ndarray:
        """Joint configurations (batch, nj) [rad] from actuated coordinates (batch, na) (or (na,) -> (nj,))."""
        actuated = np.asarray(actuated, dtype=np.float64)
        if actuated.shape[-1:] != (self.na,):
            raise InvalidParameterError(
                f"The 'actuated' parameter must be an array of shape (batch, {self.na}). Got shape {actuated.shape} instead."
            )
        return actuated @ self.coupling.T + self.coupling_offset

    def actuated_from_joints(self, joints: np.ndarray) -> np.ndarray:
        """Actuated coordinates (batch, na) read off joint configurations (batch, nj)."""
        joints = np.asarray(joints, dtype=np.float64)
        if joints.shape[-1:] != (self.nj,):
            raise InvalidParameterError(
                f"The 'joints' parameter must be an array of shape (batch, {self.nj}). Got shape {joints.shape} instead."
            )
        return joints[..., self.actuated_joints]

    def within_limits(self, joints: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
        """(batch,) bool: every joint of each configuration (batch, nj) within its limits (+- tolerance)."""
        joints = np.asarray(joints, dtype=np.float64)
        return np.all((joints >= self.joint_lower - tolerance) & (joints <= self.joint_upper + tolerance), axis=-1)

    def require_hand(self) -> RobotModel:
        """This model, if it is a hand a grasp can be made with (a palm frame, an approach axis and contact sites);
        else InvalidParameterError (an arm, or a hand whose sidecar names none of them)."""
        missing = [what for what, value in (("palm site", self.palm_site), ("approach axis", self.approach_axis),
                                            ("contact sites", self.contact_sites)) if value is None or len(value) == 0]
        if missing:
            raise InvalidParameterError(f"{self.name!r} is not a hand to grasp with: it has no "
                                        f"{' and no '.join(missing)} (an arm, or a hand whose sidecar must name them)")
        return self

    def clip_actuated(self, actuated: np.ndarray) -> np.ndarray:
        """Actuated coordinates clipped to the limits of their joints."""
        return np.clip(actuated, self.actuated_lower, self.actuated_upper)


def _name(m: mujoco.MjModel, obj: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(m, obj, index) or f"{obj.name.removeprefix('mjOBJ_').lower()}{index}"


def _flatten_tree(m: mujoco.MjModel, root: int, joint_ids: list[int]) -> KinematicTree:
    """Flatten the MuJoCo body subtree of ``root`` into index arrays (root body frame = identity)."""
    bodies = [b for b in range(1, m.nbody) if body_descends_from(m, b, root)]
    local = {b: i for i, b in enumerate(bodies)}
    joint_local = {j: i for i, j in enumerate(joint_ids)}
    parent = np.array([-1 if b == root else local[int(m.body_parentid[b])] for b in bodies], dtype=np.int64)
    body_pos = np.array([np.zeros(3) if b == root else m.body_pos[b] for b in bodies])
    body_rot = np.array([np.eye(3) if b == root else quat_to_matrix(m.body_quat[b]) for b in bodies])
    body_joints = tuple(
        tuple(joint_local[j] for j in range(m.njnt) if m.jnt_bodyid[j] == b and j in joint_local) for b in bodies
    )
    ancestors: list[frozenset[int]] = []
    for i in range(len(bodies)):
        chain = {i}
        p = parent[i]
        while p >= 0:
            chain.add(int(p))
            p = parent[p]
        ancestors.append(frozenset(chain))
    sites = [s for s in range(m.nsite) if int(m.site_bodyid[s]) in local]
    return KinematicTree(
        body_names=tuple(_name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies),
        body_parent=parent,
        body_pos=_readonly(body_pos),
        body_rot=_readonly(body_rot),
        body_joints=body_joints,
        joint_is_hinge=np.array([int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE) for j in joint_ids], dtype=bool),
        joint_pos=_readonly(np.array([m.jnt_pos[j] for j in joint_ids]).reshape(-1, 3)),
        joint_axis=_readonly(np.array([m.jnt_axis[j] for j in joint_ids]).reshape(-1, 3)),
        joint_ref=_readonly(np.array([m.qpos0[m.jnt_qposadr[j]] for j in joint_ids])),
        joint_body=np.array([local[int(m.jnt_bodyid[j])] for j in joint_ids], dtype=np.int64),
        site_names=tuple(_name(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in sites),
        site_body=np.array([local[int(m.site_bodyid[s])] for s in sites], dtype=np.int64),
        site_pos=_readonly(np.array([m.site_pos[s] for s in sites]).reshape(-1, 3)),
        site_rot=_readonly(np.array([quat_to_matrix(m.site_quat[s]) for s in sites]).reshape(-1, 3, 3)),
        body_ancestors=tuple(ancestors),
        mj_body=np.array(bodies, dtype=np.int64),
        mj_joint=np.array(joint_ids, dtype=np.int64),
        mj_site=np.array(sites, dtype=np.int64),
    )


Wraps = tuple[tuple[int, float], ...]
"""An actuator's transmission as (MuJoCo joint id, weight) pairs: its length is ``sum(weight x qpos)`` (a joint
actuator: one pair, the weight its gear; a fixed tendon: its joints, each weight ``gear x coef``)."""


def _transmissions(m: mujoco.MjModel, name: str, joint_ids: list[int], mount_ids: list[int]
                   ) -> list[tuple[int, Wraps]]:
    """(actuator id, wraps) of each actuator of the robot, in MJCF order. Actuators of the mount joints (on the root
    body or above it) and of joints outside the robot are not the robot's; a transmission the kinematic model cannot
    follow (a site, a slider-crank, a spatial tendon, a tendon mixing robot and mount joints) is a ModelError."""
    robot, mount = set(joint_ids), set(mount_ids)
    result = []
    for a in range(m.nu):
        trn, target = int(m.actuator_trntype[a]), int(m.actuator_trnid[a, 0])
        gear = float(m.actuator_gear[a, 0])
        label = f"{name}: actuator {_name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)}"
        if trn in (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT)):
            wraps: Wraps = ((target, gear),)
        elif trn == int(mujoco.mjtTrn.mjTRN_TENDON):
            start, count = int(m.tendon_adr[target]), int(m.tendon_num[target])
            if any(int(m.wrap_type[w]) != int(mujoco.mjtWrap.mjWRAP_JOINT) for w in range(start, start + count)):
                raise ModelError(f"{label} drives spatial tendon {_name(m, mujoco.mjtObj.mjOBJ_TENDON, target)}; "
                                 "only fixed tendons (of joints) are supported")
            wraps = tuple((int(m.wrap_objid[w]), gear * float(m.wrap_prm[w])) for w in range(start, start + count))
        else:
            kind_name = mujoco.mjtTrn(trn).name.removeprefix("mjTRN_").lower()
            raise ModelError(f"{label} has a {kind_name} transmission; only joint and fixed-tendon actuators are "
                             "supported")
        joints = {j for j, _ in wraps}
        if joints <= mount or not joints & robot:
            continue
        if not joints <= robot:
            raise ModelError(f"{label} drives joints of the robot and joints above its root body together")
        result.append((a, wraps))
    return result


def _check_constraints(m: mujoco.MjModel, name: str, joint_ids: list[int]) -> list[int]:
    """The connect and weld equalities that close loops of the robot's links (a closed-chain linkage:
    :mod:`synergrasp.robots.linkage`); refuse what the kinematic model cannot follow: a tendon equality on the
    robot, and a passive tendon of the robot's joints with a length limit."""
    robot = set(joint_ids)
    bodies = {int(m.jnt_bodyid[j]) for j in joint_ids}
    linkage = []
    for e in range(m.neq):
        if not m.eq_active0[e] or int(m.eq_type[e]) == int(mujoco.mjtEq.mjEQ_JOINT):
            continue
        kind = mujoco.mjtEq(int(m.eq_type[e])).name.removeprefix("mjEQ_").lower()
        if kind in ("connect", "weld"):
            objects = [int(m.eq_obj1id[e]), int(m.eq_obj2id[e])]
            if int(m.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
                objects = [int(m.site_bodyid[s]) for s in objects if s >= 0]
            if any(any(body_descends_from(m, b, j_body) for j_body in bodies) for b in objects if b > 0):
                linkage.append(e)
        else:
            raise ModelError(f"{name}: equality {_name(m, mujoco.mjtObj.mjOBJ_EQUALITY, e)} is a {kind} constraint "
                             "on the robot; only joint couplings and connect or weld linkages are supported")
    driven = {int(m.actuator_trnid[a, 0]) for a in range(m.nu)
              if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON)}
    for t in range(m.ntendon):
        joints = {int(m.wrap_objid[w]) for w in range(int(m.tendon_adr[t]), int(m.tendon_adr[t] + m.tendon_num[t]))
                  if int(m.wrap_type[w]) == int(mujoco.mjtWrap.mjWRAP_JOINT)}
        if t not in driven and m.tendon_limited[t] and joints & robot:
            raise ModelError(f"{name}: tendon {_name(m, mujoco.mjtObj.mjOBJ_TENDON, t)} limits the robot's joints "
                             "without an actuator; passive tendon limits are not supported")
    return linkage


def _coupling(m: mujoco.MjModel, joint_ids: list[int], tendons: list[Wraps]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Derive joints = C @ actuated + offset from the MJCF's active joint equality constraints and its actuated
    fixed tendons. A tendon of joints ``q_i`` with weights ``w_i`` is one coordinate, its first joint: the others
    follow it as ``q_i = (w_i / w_1) q_1``, the split of the tendon's length ``sum(w_i q_i)`` of least norm."""
    index = {j: i for i, j in enumerate(joint_ids)}
    leader: dict[int, tuple[int, float, float]] = {}  # follower -> (leader, c0, c1)
    for e in range(m.neq):
        if int(m.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or not m.eq_active0[e]:
            continue
        follower, lead = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        c = m.eq_data[e]
        if lead < 0:  # a joint fixed at a constant: q = c0
            raise ModelError(f"joint equality {e} fixes joint {_name(m, mujoco.mjtObj.mjOBJ_JOINT, follower)} to a constant; not supported")
        if np.any(np.abs(c[2:5]) > 0):
            raise ModelError(
                f"joint equality {e} ({_name(m, mujoco.mjtObj.mjOBJ_JOINT, follower)}) is nonlinear (polycoef beyond c1); "
                "only linear couplings are supported"
            )
        if follower in leader:
            raise ModelError(f"joint {_name(m, mujoco.mjtObj.mjOBJ_JOINT, follower)} follows more than one joint")
        leader[follower] = (lead, float(c[0]), float(c[1]))
    for wraps in tendons:
        (lead, w_lead), *others = wraps
        for follower, w in others:
            ratio = w / w_lead if w_lead else np.inf
            if leader.get(follower) == (lead, 0.0, ratio) or leader.get(lead) == (follower, 0.0, 1.0 / ratio):
                continue  # a joint equality that says what the tendon does (the Robotiq 2F-85's two drivers)
            if follower in leader or w_lead == 0:
                raise ModelError(f"joint {_name(m, mujoco.mjtObj.mjOBJ_JOINT, follower)} follows more than one joint "
                                 "(a tendon and another coupling)")
            leader[follower] = (lead, 0.0, w / w_lead)

    def resolve(j: int, depth: int = 0) -> tuple[int, float, float]:
        if j not in leader:
            return j, 0.0, 1.0
        if depth > len(joint_ids):
            raise ModelError("joint equality constraints form a cycle")
        lead, c0, c1 = leader[j]
        root, r0, r1 = resolve(lead, depth + 1)
        return root, c0 + c1 * r0, c1 * r1

    actuated = [j for j in joint_ids if j not in leader]
    column = {j: k for k, j in enumerate(actuated)}
    C = np.zeros((len(joint_ids), len(actuated)))
    offset = np.zeros(len(joint_ids))
    for j in joint_ids:
        root, c0, c1 = resolve(j)
        C[index[j], column[root]] = c1
        offset[index[j]] = c0
    return np.array([index[j] for j in actuated], dtype=np.int64), C, offset


def _actuator_maps(m: mujoco.MjModel, transmissions: list[tuple[int, Wraps]], joint_ids: list[int], C: np.ndarray,
                   offset: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per actuator: the actuated coordinate it drives, and the gain and bias of the control that puts it at a
    coordinate (control = gain x coordinate + bias; :meth:`RobotModel.actuator_controls`), (nu,) each, read-only."""
    index = {j: i for i, j in enumerate(joint_ids)}
    coordinates, gains, biases = [], [], []
    for a, wraps in transmissions:
        rows = [index[j] for j, _ in wraps]
        weights = np.array([w for _, w in wraps])
        columns = np.flatnonzero(np.any(np.abs(C[rows]) > 0, axis=0))
        if columns.size != 1:
            raise ModelError(f"actuator {a} drives joints of more than one actuated coordinate")
        k = int(columns[0])
        coordinates.append(k)
        scale, shift = 1.0, 0.0
        g, b = m.actuator_gainprm[a, 0], m.actuator_biasprm[a]
        if (int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED) and g != 0 and b[1] < 0
                and int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)):
            scale, shift = -b[1] / g, -b[0] / g  # ctrl = -(b0 + b1 length) / g
        gains.append(scale * float(weights @ C[rows, k]))
        biases.append(scale * float(weights @ offset[rows]) + shift)
    arrays = (np.array(coordinates, dtype=np.int64), np.array(gains), np.array(biases))
    for array in arrays:
        array.setflags(write=False)
    return arrays


def _load_sidecar(path: Path | None) -> dict:
    if path is None:
        return {}
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except OSError as error:
        raise ModelError(f"cannot read sidecar {path}: {error.strerror or error}") from None
    except tomllib.TOMLDecodeError as error:
        raise ModelError(f"sidecar {path} is not valid TOML: {error}") from None
    unknown = set(data) - _SIDECAR_KEYS
    if unknown:
        raise ModelError(f"sidecar {path} has unknown keys {sorted(unknown)}; known keys: {sorted(_SIDECAR_KEYS)}")
    return data


def _find_sidecar(mjcf_path: Path) -> Path | None:
    """``<file>.synergrasp.toml`` or ``<file>.toml`` beside the MJCF file, or None. A ``*.synergrasp.toml`` beside it
    that belongs to no MJCF file there (a misnamed sidecar, which would be ignored silently) is a ModelError."""
    for candidate in (mjcf_path.with_suffix(".synergrasp.toml"), mjcf_path.with_suffix(".toml")):
        if candidate.is_file():
            return candidate
    orphans = sorted(side.name for side in mjcf_path.parent.glob("*.synergrasp.toml")
                     if not any(side.with_name(side.name.removesuffix(".synergrasp.toml") + suffix).is_file()
                                for suffix in (".xml", ".mjcf")))
    if orphans:
        raise ModelError(f"{mjcf_path.name} has no sidecar ({mjcf_path.with_suffix('.synergrasp.toml').name}), but "
                         f"{', '.join(orphans)} beside it belongs to no MJCF file; rename it to go with "
                         f"{mjcf_path.name}, or name it (--sidecar FILE, or {mjcf_path.name}{SIDECAR_SUFFIX}FILE)")
    return None


def compile_model(
    mj_model: mujoco.MjModel,
    *,
    name: str,
    mjcf_path: Path | None = None,
    sidecar: dict | None = None,
) -> RobotModel:
    """Build a :class:`RobotModel` from a compiled MuJoCo model and sidecar data (a dict of the sidecar keys)."""
    meta = dict(sidecar or {})
    m = mj_model
    if m.nbody < 2:
        raise ModelError(f"{name}: the MJCF has no body under <worldbody>")
    kind = meta.get("kind", "hand")
    if kind not in KINDS:
        raise ModelError(f"{name}: sidecar kind must be one of {', '.join(KINDS)}; got {kind!r}")
    top = next(b for b in range(1, m.nbody) if m.body_parentid[b] == 0)
    root_name = meta.get("root_body")
    inferred = []
    if root_name is None:
        root = infer_root_body(m, top) if kind == "hand" else top
        if root != top:
            inferred.append("root_body")
    else:
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, root_name)
        if root < 0:
            raise NotFoundError("body", root_name, [_name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)])
    joint_ids, mount_ids = [], []
    for j in range(m.njnt):
        body = int(m.jnt_bodyid[j])
        jtype = int(m.jnt_type[j])
        if jtype == int(mujoco.mjtJoint.mjJNT_FREE) and body_descends_from(m, root, body):
            continue  # a free joint on the root body or above it is the floating base: the grasp pose replaces it
        if body_descends_from(m, root, body) and (kind == "hand" or body != root):
            mount_ids.append(j)  # a hand's joint on its root body or above it (a wrist): held in the scenes
            continue
        if not body_descends_from(m, body, root):
            continue
        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ModelError(
                f"{name}: joint {_name(m, mujoco.mjtObj.mjOBJ_JOINT, j)} is a {mujoco.mjtJoint(jtype).name} joint; "
                "only hinge and slide joints are supported below the root body"
            )
        joint_ids.append(j)
    if not joint_ids:
        raise ModelError(f"{name}: the robot has no hinge or slide joint")
    lower = np.array([m.jnt_range[j, 0] if m.jnt_limited[j] else -np.inf for j in joint_ids])
    upper = np.array([m.jnt_range[j, 1] if m.jnt_limited[j] else np.inf for j in joint_ids])
    transmissions = _transmissions(m, name, joint_ids, mount_ids)
    linkage = _check_constraints(m, name, joint_ids)
    actuated, C, offset = _coupling(m, joint_ids, [wraps for _, wraps in transmissions if len(wraps) > 1])
    closure = None
    if linkage:
        index = {j: i for i, j in enumerate(joint_ids)}
        columns = sorted({int(np.flatnonzero(C[index[j]])[0]) for _, wraps in transmissions for j, _ in wraps})
        actuated = actuated[columns]
        C, offset, closure = fit_linkage(m, name, joint_ids, [int(i) for i in actuated], C, offset, lower, upper,
                                         linkage)
    tree = _flatten_tree(m, root, joint_ids)
    actuator_coordinates, actuator_gain, actuator_bias = _actuator_maps(m, transmissions, joint_ids, C, offset)

    def site(key: str) -> str | None:
        value = meta.get(key)
        if value is not None and value not in tree.site_names:
            raise NotFoundError("site", value, tree.site_names)
        return value

    def sites(key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        names = tuple(meta.get(key, default))
        for s in names:
            if s not in tree.site_names:
                raise NotFoundError("site", s, tree.site_names)
        return names

    approach = None
    if kind != "arm":
        approach = np.asarray(meta.get("approach_axis", [0.0, 0.0, 1.0]), dtype=np.float64)
        norm = np.linalg.norm(approach)
        if approach.shape != (3,) or not np.isfinite(norm) or norm == 0:
            raise ModelError(f"{name}: approach_axis must be a nonzero 3-vector; got {meta.get('approach_axis')!r}")
        approach = _readonly(approach / norm)
    max_velocity = meta.get("max_velocity")
    if max_velocity is not None:
        max_velocity = np.asarray(max_velocity, dtype=np.float64)
        if max_velocity.shape != (len(joint_ids),):
            raise ModelError(f"{name}: max_velocity must list {len(joint_ids)} values; got {max_velocity.shape[0]}")
        max_velocity = _readonly(max_velocity)
    contact_default = tree.site_names if kind != "arm" else ()
    posture = _names_of(meta, "posture_actuators", m, mujoco.mjtObj.mjOBJ_ACTUATOR, "actuator", m.nu)
    clutches = _names_of(meta, "clutch_couplings", m, mujoco.mjtObj.mjOBJ_EQUALITY, "equality", m.neq)
    opposition = _names_of(meta, "opposition_actuator", m, mujoco.mjtObj.mjOBJ_ACTUATOR, "actuator", m.nu)
    digit_bases = tuple(str(b) for b in meta.get("digit_bases", ()))
    for body in digit_bases:
        if body not in tree.body_names:
            raise NotFoundError("body", body, tree.body_names)
    fingertips = sites("fingertip_sites", ())
    if digit_bases and len(digit_bases) != len(fingertips):
        raise ModelError(f"{name}: sidecar digit_bases must name one body per fingertip site ({len(fingertips)}); "
                         f"got {len(digit_bases)}")
    palm_axes = meta.get("palm_axes")
    if palm_axes is not None:
        palm_axes = np.asarray(palm_axes, dtype=np.float64)
        if (palm_axes.shape != (3, 3) or not np.allclose(palm_axes.T @ palm_axes, np.eye(3), atol=1e-9)
                or np.linalg.det(palm_axes) < 0):
            raise ModelError(f"{name}: sidecar palm_axes must be 3 rows of a rotation matrix; "
                             f"got {meta['palm_axes']!r}")
        palm_axes = _readonly(palm_axes)
    home = _home(meta.get("home", {}), m, name, joint_ids, lower, upper)
    hand_prefix = meta.get("hand_prefix", "")
    if not isinstance(hand_prefix, str):
        raise ModelError(f"{name}: sidecar hand_prefix must be a string; got {hand_prefix!r}")
    closing = meta.get("closing_directions", {})
    if not isinstance(closing, dict):
        raise ModelError(f"{name}: sidecar closing_directions must be a table of actuator = 1, -1 or 0; "
                         f"got {closing!r}")
    _names_of(meta, "closing_directions", m, mujoco.mjtObj.mjOBJ_ACTUATOR, "actuator", m.nu)  # the table's keys
    for actuator, sense in closing.items():
        if isinstance(sense, bool) or sense not in (1, -1, 0):
            raise ModelError(f"{name}: sidecar closing_directions {actuator} must be 1, -1 or 0; got {sense!r}")
    backdrivable = meta.get("backdrivable", True)
    if not isinstance(backdrivable, bool):
        raise ModelError(f"{name}: sidecar backdrivable must be true or false; got {backdrivable!r}")
    return RobotModel(
        name=name,
        kind=kind,
        mjcf_path=mjcf_path,
        mj_model=m,
        root_body=_name(m, mujoco.mjtObj.mjOBJ_BODY, root),
        joint_names=tuple(_name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joint_ids),
        joint_lower=_readonly(lower),
        joint_upper=_readonly(upper),
        actuated_joints=actuated,
        coupling=_readonly(C),
        coupling_offset=_readonly(offset),
        actuator_names=tuple(_name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a, _ in transmissions),
        palm_site=site("palm_site"),
        approach_axis=approach,
        fingertip_sites=fingertips,
        contact_sites=sites("contact_sites", contact_default),
        flange_site=site("flange_site"),
        max_velocity=max_velocity,
        tree=tree,
        description=str(meta.get("description", "")),
        posture_actuators=posture,
        backdrivable=backdrivable,
        clutch_couplings=clutches,
        digit_bases=digit_bases,
        opposition_actuator=opposition[0] if opposition else None,
        palm_axes=palm_axes,
        home=home,
        hand_prefix=hand_prefix,
        closing_overrides=tuple((str(a), int(v)) for a, v in closing.items()),
        sidecar_sites=parse_sidecar_sites(meta, name),
        actuator_coordinates=actuator_coordinates,
        actuator_gain=actuator_gain,
        actuator_bias=actuator_bias,
        mount_joints=tuple(_name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in mount_ids),
        inferred=tuple(inferred),
        linkage_closure=closure,
        linkage_equalities=tuple(_name(m, mujoco.mjtObj.mjOBJ_EQUALITY, e) for e in linkage),
    )


def _home(named: object, m: mujoco.MjModel, name: str, joint_ids: list[int], lower: np.ndarray, upper: np.ndarray
          ) -> np.ndarray:
    """(nj,) the home posture: the sidecar's values by joint name over the MJCF keyframe "home" (else qpos0, which
    may lie outside a joint's range: clipped into it)."""
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    qpos = m.key_qpos[key] if key >= 0 else m.qpos0
    home = np.clip([qpos[m.jnt_qposadr[j]] for j in joint_ids], lower, upper)
    if not isinstance(named, dict):
        raise ModelError(f"{name}: sidecar home must be a table of joint = value; got {named!r}")
    names = [_name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joint_ids]
    for joint, value in named.items():
        if joint not in names:
            raise NotFoundError("joint", joint, names)
        k = names.index(joint)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lower[k] <= value <= upper[k]:
            raise ModelError(f"{name}: sidecar home {joint} must be a number within the joint range "
                             f"[{lower[k]:g}, {upper[k]:g}]; got {value!r}")
        home[k] = value
    return _readonly(home)


def parse_sidecar_sites(meta: dict, name: str) -> tuple[tuple[str, str, tuple[float, ...], tuple[float, ...]], ...]:
    """The sidecar's ``sites`` table as (site, body, pos (3,) [m], quat (4,), normalized) entries, checked."""
    table = meta.get("sites", {})
    entry_form = "{ body = NAME, pos = [x, y, z], quat = [w, x, y, z] }"
    if not isinstance(table, dict):
        raise ModelError(f"{name}: sidecar sites must be a table of site = {entry_form}; got {table!r}")
    entries = []
    for site, entry in table.items():
        if (not isinstance(entry, dict) or not isinstance(entry.get("body"), str)
                or set(entry) - {"body", "pos", "quat"}):
            raise ModelError(f"{name}: sidecar sites.{site} must be {entry_form}; got {entry!r}")
        try:
            pos = np.asarray(entry.get("pos", (0.0, 0.0, 0.0)), dtype=np.float64)
            quat = np.asarray(entry.get("quat", (1.0, 0.0, 0.0, 0.0)), dtype=np.float64)
        except (TypeError, ValueError):
            pos = quat = np.full(1, np.nan)
        if (pos.shape != (3,) or quat.shape != (4,) or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat)))
                or np.linalg.norm(quat) == 0):
            raise ModelError(f"{name}: sidecar sites.{site} needs pos = 3 finite numbers [m] and quat = 4 finite "
                             f"numbers, not all zero; got {entry!r}")
        entries.append((str(site), entry["body"], tuple(float(v) for v in pos),
                        tuple(float(v) for v in quat / np.linalg.norm(quat))))
    return tuple(entries)


def add_sidecar_sites(spec: mujoco.MjSpec, sites: tuple, name: str) -> None:
    """Add the sidecar's sites (:func:`parse_sidecar_sites`) to the bodies of ``spec``."""
    for site, body, pos, quat in sites:
        parent = spec.body(body)
        if parent is None or body == "world":
            raise NotFoundError("body", body, [b.name for b in spec.bodies[1:] if b.name])
        if spec.site(site) is not None:
            raise ModelError(f"{name}: sidecar site {site!r} is a site of the MJCF already; give it another name")
        parent.add_site(name=site, pos=list(pos), quat=list(quat))


def _names_of(meta: dict, key: str, m: mujoco.MjModel, kind: mujoco.mjtObj, label: str, count: int) -> tuple[str, ...]:
    """The sidecar's name or list of names ``key`` of MJCF elements of ``kind``, each checked to exist
    (NotFoundError)."""
    value = meta.get(key, ())
    names = (str(value),) if isinstance(value, str) else tuple(str(n) for n in value)
    for n in names:
        if mujoco.mj_name2id(m, kind, n) < 0:
            raise NotFoundError(label, n, [_name(m, kind, i) for i in range(count)])
    return names


def _compile_file(path: Path, meta: dict, name: str) -> mujoco.MjModel:
    """MJCF file ``path`` compiled with the sidecar's sites added (through ``MjSpec`` when it has any)."""
    sites = parse_sidecar_sites(meta, name)
    try:
        if sites:
            spec = mujoco.MjSpec.from_file(str(path))
            add_sidecar_sites(spec, sites, name)
            return spec.compile()
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as error:
        message = " ".join(str(error).split())
        raise ModelError(f"MJCF {path} does not compile: {message}") from None


def _load_file(path: Path, meta: dict, name: str) -> RobotModel:
    """The robot of MJCF file ``path`` with sidecar data ``meta``: :func:`compile_model` of the compiled file.

    For a hand whose sidecar names no palm frame (``palm_site`` or ``approach_axis``) or no fingertips
    (``fingertip_sites`` or ``contact_sites``), those are inferred (:mod:`synergrasp.robots.inference`) and added
    as sidecar sites, and the contact sites are the fingertips, the palm and the MJCF's own sites; the model's
    ``inferred`` lists what was."""
    model = compile_model(_compile_file(path, meta, name), name=name, mjcf_path=path.resolve(), sidecar=meta)
    if model.kind != "hand":
        return model
    palm = "palm_site" not in meta and "approach_axis" not in meta
    tips = "fingertip_sites" not in meta and "contact_sites" not in meta
    entries = inferred_sites(model.mj_model, int(model.tree.mj_body[0]), [int(j) for j in model.tree.mj_joint],
                             palm=palm, fingertips=tips) if palm or tips else []
    tip_entries = [entry for entry in entries if entry[0] != PALM_SITE]
    palm, tips = len(tip_entries) < len(entries), bool(tip_entries)
    if not (palm or tips):
        return model
    meta = {**meta, "sites": {**meta.get("sites", {}), **{
        site: {"body": body, "pos": list(pos), "quat": list(quat)} for site, body, pos, quat in entries}}}
    inferred = list(model.inferred)
    if palm:
        meta.update(palm_site=PALM_SITE, approach_axis=[0.0, 0.0, 1.0])
        inferred += ["palm_site", "approach_axis"]
    if tips:
        meta["fingertip_sites"] = [site for site, *_ in tip_entries]
        own = [site for site in model.tree.site_names if site not in meta["sites"]]
        meta["contact_sites"] = meta["fingertip_sites"] + [PALM_SITE] * palm + own
        inferred += ["fingertip_sites", "contact_sites"]
    model = compile_model(_compile_file(path, meta, name), name=name, mjcf_path=path.resolve(), sidecar=meta)
    return replace(model, inferred=tuple(dict.fromkeys(inferred)))


SIDECAR_SUFFIX = "?sidecar="
"""A hand spec followed by ``?sidecar=PATH`` is loaded with that sidecar."""


def split_sidecar(spec: str) -> tuple[str, str | None]:
    """``SPEC?sidecar=PATH`` -> (SPEC, PATH); any other spec -> (spec, None)."""
    head, found, sidecar = str(spec).partition(SIDECAR_SUFFIX)
    return (head, sidecar) if found else (head, None)


def with_sidecar(spec: str, sidecar: str | Path | None) -> str:
    """The hand spec that loads ``spec`` with the sidecar file ``sidecar`` (``spec`` itself when None)."""
    if sidecar is None:
        return spec
    if split_sidecar(spec)[1] is not None:
        raise ModelError(f"hand {spec!r} already names a sidecar; give one sidecar")
    return f"{spec}{SIDECAR_SUFFIX}{sidecar}"


def builtin_robot_names() -> tuple[str, ...]:
    """Names of the built-in robots (the MJCF files shipped with the package)."""
    return tuple(sorted(p.stem for p in MODELS_DIR.glob("*.xml") if (MODELS_DIR / f"{p.stem}.toml").is_file()))


def load_robot(name_or_path: str | Path, *, sidecar: str | Path | None = None) -> RobotModel:
    """Load a built-in robot by name, a user's MJCF file by path, or a MuJoCo Menagerie model by hand spec.

    Args:
        name_or_path: a built-in name (see :func:`builtin_robot_names`), the path of an MJCF file, or
            ``menagerie:NAME[/ENTRY]`` (:mod:`synergrasp.robots.menagerie`: the file the optional mujoco-menagerie
            package has, or downloads, loaded as a user's MJCF path); any of them may end in ``?sidecar=PATH``
            (:func:`with_sidecar`). The model's name is the spec string as given.
        sidecar: optional TOML sidecar, instead of the one beside the MJCF file (``<file>.synergrasp.toml`` or
            ``<file>.toml``, if present) or of a built-in's own; the same as ``?sidecar=PATH``.

    Raises:
        NotFoundError: an unknown built-in name (the message lists the built-ins) or Menagerie model.
        ModelError: a missing file, an MJCF that does not compile, or an unusable sidecar; for a Menagerie spec,
            the package not installed or the model not downloadable.
    """
    from synergrasp.robots.menagerie import is_menagerie_spec, menagerie_mjcf

    name = str(name_or_path) if sidecar is None else with_sidecar(str(name_or_path), sidecar)
    text, sidecar = split_sidecar(name)
    builtins = builtin_robot_names()
    if text in builtins:
        path = MODELS_DIR / f"{text}.xml"
        if sidecar is None:
            return _load_cached(text)
    else:
        path = menagerie_mjcf(text) if is_menagerie_spec(text) else Path(text).expanduser()
        looks_like_path = path.suffix.lower() in (".xml", ".mjcf") or "/" in text or path.exists()
        if not looks_like_path:
            raise NotFoundError("robot", text, builtins)
        if not path.is_file():
            raise ModelError(f"MJCF file {path} does not exist")
    sidecar_path = Path(sidecar).expanduser() if sidecar is not None else _find_sidecar(path)
    if sidecar_path is not None and not sidecar_path.is_file():
        raise ModelError(f"sidecar {sidecar_path} does not exist")
    return replace(_load_file(path, _load_sidecar(sidecar_path), name), sidecar_path=sidecar_path.resolve()
                   if sidecar_path is not None else None)


_CACHE: dict[str, RobotModel] = {}


def _load_cached(name: str) -> RobotModel:
    if name not in _CACHE:
        sidecar = MODELS_DIR / f"{name}.toml"
        _CACHE[name] = replace(_load_file(MODELS_DIR / f"{name}.xml", _load_sidecar(sidecar), name),
                               sidecar_path=sidecar)
    return _CACHE[name]
