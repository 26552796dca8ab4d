"""Paper 1's multiple neural networks (section 3): object size and grasp type -> hand and arm synergy coefficients.

Inputs (``FEATURE_NAMES``): diameter, height, length [m] and the grasp-type bit (spheres: height = diameter,
length 0; cylinders: length 0; boxes: diameter = width; any other object, a mesh, is described as its bounding box in
its own frame, as a box is). The bit is 1 for a precision grasp of a sphere or cylinder (0 power) and 1 for a lateral
grasp of a box (0 otherwise); a mesh takes power grasps. Outputs: the hand ensemble gives the 3 SVH motor synergy
coefficients, the arm ensemble alpha_p [m] and alpha_eps [-] (eqs. 6-8). A prediction becomes SVH motors
(mean + coefficients @ components, clipped to the motor limits), all 20 joints (the MJCF coupling), and the palm pose
in the object frame (eqs. 6-8).

Held-out objects are chosen per object, not per row (both grasps of a held-out object leave training), per family,
among the objects inside the family's size range (never its smallest or largest), so testing interpolates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from synergrasp._validation import check_fits_in_memory, check_int, check_positive
from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.objects import Box, Cylinder, GraspObject, Sphere, get_object

if TYPE_CHECKING:  # the ensemble itself never needs MuJoCo; scikit-learn only where it trains or predicts
    from synergrasp.ensemble.estimator import EnsembleRegressor
    from synergrasp.synergy import SynergyBasis
    from synergrasp.synergy.arm import CartesianSynergies
    from synergrasp.io.robot_grasps import RobotGrasps
    from synergrasp.robots.model import RobotModel

FEATURE_NAMES = ("diameter", "height", "length", "grasp_type_bit")
HAND_OUTPUT_NAMES = ("sigma_1", "sigma_2", "sigma_3")
ARM_OUTPUT_NAMES = ("alpha_p", "alpha_eps")
GRASP_TYPE_BITS: dict[str, dict[str, int]] = {
    "sphere": {"power": 0, "precision": 1},
    "cylinder": {"power": 0, "precision": 1},
    "box": {"lateral": 1, "power": 0, "precision": 0},
    "mesh": {"power": 0},
}
"""The grasp types each family takes, and their input bit (paper 1, section 3)."""
PRIMARY_DIMENSION = {"sphere": 0, "cylinder": 0, "box": 2}
"""The feature column that orders a family's objects by size (diameter; boxes: length)."""
NETWORK_BYTES = 65536
"""[bytes] held per network of an ensemble, over-estimated (its weights, its training state, its seed): what bounds
the network count to the machine's memory before anything is allocated."""
HELD_OUT_FRACTION = 0.2
"""Share of each family's objects kept out of training by default."""


def grasp_type_bit(family: str, grasp_type: str) -> int:
    """The grasp-type input (0 or 1) of ``grasp_type`` for an object of ``family``; NotFoundError if not taken."""
    if family not in GRASP_TYPE_BITS:
        raise NotFoundError("object family", family, GRASP_TYPE_BITS)
    bits = GRASP_TYPE_BITS[family]
    if grasp_type not in bits:
        raise NotFoundError(f"grasp type for a {family}", grasp_type, bits)
    return bits[grasp_type]


def object_features(obj: GraspObject) -> tuple[str, np.ndarray]:
    """The family (a ``GRASP_TYPE_BITS`` key) and the size features (3,) diameter, height, length [m] of an object
    (module docstring): a sphere's, cylinder's or box's from its dimensions, anything else's from its bounding box."""
    if isinstance(obj, Sphere):
        return "sphere", np.array([2 * obj.radius, 2 * obj.radius, 0.0])
    if isinstance(obj, Cylinder):
        return "cylinder", np.array([2 * obj.radius, obj.height, 0.0])
    length, width, height = 2 * np.asarray(obj.half_extents) if isinstance(obj, Box) else obj.aabb.extents
    return ("box" if isinstance(obj, Box) else "mesh"), np.array([width, height, length])


def spec_features(spec: str | GraspObject, grasp_type: str) -> np.ndarray:
    """The network inputs (4,) [m, m, m, -] of object ``spec`` (e.g. ``cylinder:diameter=0.05,height=0.2``, a mesh
    path, or a loaded object) for ``grasp_type``."""
    family, dimensions = object_features(get_object(spec))
    return np.array([*dimensions, grasp_type_bit(family, grasp_type)], dtype=np.float64)


def grasp_features(grasps: RobotGrasps) -> np.ndarray:
    """The network inputs (N, 4) of every row of a robot grasp database."""
    bits = [grasp_type_bit(f, t) for f, t in zip(grasps.columns["object_family"], grasps.columns["grasp_type"])]
    return np.column_stack([np.asarray(grasps.columns["object_dimensions"], dtype=np.float64), bits])


def held_out_objects(object_spec: Sequence[str], object_family: Sequence[str], features: np.ndarray,
                     fraction: float = HELD_OUT_FRACTION, seed: int = 0) -> tuple[str, ...]:
    """The specs of the objects to keep out of training: per family, ``round(fraction * n_objects)`` objects drawn
    at random among those strictly inside the family's size range (by ``PRIMARY_DIMENSION``), sorted."""
    fraction = check_positive("held_out_fraction", fraction, allow_zero=True)
    if fraction >= 1:
        raise InvalidParameterError(f"The 'held_out_fraction' parameter must be in [0, 1). Got {fraction!r} instead.")
    rng = np.random.default_rng(check_int("seed", seed, minimum=0))
    chosen: list[str] = []
    for family in sorted(set(object_family)):
        sizes = {s: features[i, PRIMARY_DIMENSION.get(family, 0)] for i, s in enumerate(object_spec)
                 if object_family[i] == family}
        ordered = sorted(sizes, key=lambda s: (sizes[s], s))
        interior = ordered[1:-1]
        count = min(round(fraction * len(ordered)), len(interior))
        chosen += [interior[i] for i in np.sort(rng.choice(len(interior), count, replace=False))]
    return tuple(sorted(chosen))


@dataclass(frozen=True)
class HandCoupling:
    """What turns SVH motor values into joint angles, copied from the MJCF model so predictions need no MuJoCo.

    Attributes:
        motor_names: (nu,) actuator channel names; joint_names: (nj,).
        motor_to_actuated: (nu,) int, the actuated coordinate each motor drives.
        coupling: (nj, na), offset: (nj,) [rad]: joints = coupling @ actuated + offset.
        motor_lower, motor_upper: (nu,) [rad] motor limits (actuator channel order).
    """

    motor_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    motor_to_actuated: np.ndarray
    coupling: np.ndarray
    offset: np.ndarray
    motor_lower: np.ndarray
    motor_upper: np.ndarray

    @classmethod
    def from_robot(cls, model: RobotModel) -> HandCoupling:
        """The coupling of a loaded hand model."""
        order = model.actuator_coordinates
        names = tuple(model.actuator_names)
        return cls(names, tuple(model.joint_names), order, np.array(model.coupling), np.array(model.coupling_offset),
                   model.actuated_lower[order], model.actuated_upper[order])

    @classmethod
    def joint_space(cls, model: RobotModel) -> HandCoupling:
        """The identity coupling over a hand's joints: its "motors" are its joint angles, within their limits (for
        synergies fitted on joint postures, as a dataset's are)."""
        n = len(model.joint_names)
        return cls(tuple(model.joint_names), tuple(model.joint_names), np.arange(n), np.eye(n), np.zeros(n),
                   np.array(model.joint_lower, dtype=np.float64), np.array(model.joint_upper, dtype=np.float64))

    def joints(self, motors: np.ndarray) -> np.ndarray:
        """Joint angles (batch, nj) [rad] from motor values (batch, nu) [rad], after clipping to the limits."""
        motors = np.clip(np.asarray(motors, dtype=np.float64), self.motor_lower, self.motor_upper)
        actuated = np.zeros(motors.shape[:-1] + (self.coupling.shape[1],))
        actuated[..., self.motor_to_actuated] = motors
        return actuated @ self.coupling.T + self.offset


@dataclass(frozen=True)
class HeldOut:
    """The held-out rows: ``object_spec`` (n,), ``features`` (n, 4), targets ``hand`` (n, 3) and ``arm`` (n, 2)."""

    object_spec: tuple[str, ...]
    features: np.ndarray
    hand: np.ndarray
    arm: np.ndarray


@dataclass(frozen=True)
class GraspNetworks:
    """The trained hand and arm ensembles with what a prediction needs (synergy bases, coupling, robot names).

    ``training_objects``: the specs of the objects the networks were trained on (sorted, unique); empty when not
    known (model files written before they were stored).
    """

    hand: EnsembleRegressor
    arm: EnsembleRegressor
    hand_synergies: SynergyBasis
    arm_synergies: CartesianSynergies
    coupling: HandCoupling
    held_out: HeldOut
    hand_name: str
    arm_name: str
    training_objects: tuple[str, ...] = ()


@dataclass(frozen=True)
class NetworkEvaluation:
    """Paper 1's figure 3 on the held-out objects. MSE over rows and outputs, in output units^2.

    Attributes:
        mse_individual_hand, mse_individual_arm: (n_networks,) each network's MSE.
        mse_ensemble_hand, mse_ensemble_arm: the averaged prediction's MSE.
        ratio_hand, ratio_arm: best network's MSE / ensemble MSE (paper 1's claim: >= 10).
        n_rows: held-out rows; objects: held-out object specs.
    """

    mse_individual_hand: np.ndarray
    mse_individual_arm: np.ndarray
    mse_ensemble_hand: float
    mse_ensemble_arm: float
    n_rows: int
    objects: tuple[str, ...]

    @property
    def ratio_hand(self) -> float:
        return float(np.min(self.mse_individual_hand) / self.mse_ensemble_hand)

    @property
    def ratio_arm(self) -> float:
        return float(np.min(self.mse_individual_arm) / self.mse_ensemble_arm)


PAPER_RATIO = 10.0
"""Paper 1: the average's MSE is at least an order of magnitude below every single network's."""


@dataclass(frozen=True)
class GraspPrediction:
    """One predicted grasp.

    Attributes:
        features: (4,) network inputs. hand_synergies: (3,) [rad]; motors: (nu,) [rad] (actuator order, clipped);
        joints: (nj,) [rad]; arm_synergies: (2,) alpha_p [m], alpha_eps [-];
        palm_position: (3,) [m] and palm_quaternion: (4,) (w, x, y, z): the palm site in the object frame.
        hand_spread, arm_spread: (3,), (2,) standard deviation of the networks' outputs.
    """

    features: np.ndarray
    hand_synergies: np.ndarray
    motors: np.ndarray
    joints: np.ndarray
    arm_synergies: np.ndarray
    palm_position: np.ndarray
    palm_quaternion: np.ndarray
    hand_spread: np.ndarray
    arm_spread: np.ndarray


def train_grasp_networks(grasps: RobotGrasps, coupling: HandCoupling, n_networks: int = 50, *,
                         held_out_fraction: float = HELD_OUT_FRACTION, random_state: int = 0,
                         activation: str = "tansig", hidden: Sequence[int] = (10, 10)) -> GraspNetworks:
    """Train the hand and arm ensembles on a robot grasp database, its held-out objects left out.

    Only the rows whose placed grasp held in physics are used (``RobotGrasps.held``): a grasp the robot hand cannot
    execute is no example to learn from. ``coupling`` turns the hand synergies' space into joint angles
    (``HandCoupling.from_robot`` of the robot hand the database was mapped onto); it goes into the result.
    """
    check_fits_in_memory("n_networks", check_int("n_networks", n_networks, minimum=1), NETWORK_BYTES)
    grasps = grasps.held()
    features = grasp_features(grasps)
    specs, families = grasps.columns["object_spec"], grasps.columns["object_family"]
    held = set(held_out_objects(specs, families, features, held_out_fraction, random_state))
    test = np.array([s in held for s in specs], dtype=bool)
    if np.count_nonzero(~test) < 3:
        raise InvalidParameterError(f"The robot grasp database must leave at least 3 training rows. "
                                    f"Got {np.count_nonzero(~test)} instead.")
    targets = {"hand": np.asarray(grasps.columns["hand_synergies"], dtype=np.float64),
               "arm": np.asarray(grasps.columns["arm_synergies"], dtype=np.float64)}
    from synergrasp.ensemble.estimator import EnsembleRegressor
    from synergrasp.synergy import SynergyBasis
    from synergrasp.synergy.arm import CartesianSynergies

    ensembles = {name: EnsembleRegressor(n_networks, tuple(hidden), activation, random_state + k).fit(
        features[~test], y[~test]) for k, (name, y) in enumerate(targets.items())}
    attrs = grasps.attrs
    hand_synergies = SynergyBasis.from_arrays({k.removeprefix("hand_synergy_"): v for k, v in attrs.items()
                                               if k.startswith("hand_synergy_")})
    arm_synergies = CartesianSynergies.from_arrays({k.removeprefix("arm_synergy_"): v for k, v in attrs.items()
                                                    if k.startswith("arm_synergy_")})
    held_out = HeldOut(tuple(s for s, t in zip(specs, test) if t), features[test], targets["hand"][test],
                       targets["arm"][test])
    training = tuple(sorted({s for s, t in zip(specs, test) if not t}))
    return GraspNetworks(ensembles["hand"], ensembles["arm"], hand_synergies, arm_synergies,
                         coupling, held_out, str(attrs.get("hand", "")), str(attrs.get("arm", "")),
                         training)


def evaluate_grasp_networks(networks: GraspNetworks) -> NetworkEvaluation:
    """Each network's and the ensemble's MSE on the held-out objects (paper 1, fig. 3)."""
    held = networks.held_out
    if not len(held.features):
        raise InvalidParameterError("The model holds no held-out objects to evaluate on (trained with "
                                    "held_out_fraction 0).")
    return NetworkEvaluation(networks.hand.mse_networks(held.features, held.hand),
                             networks.arm.mse_networks(held.features, held.arm),
                             networks.hand.mse(held.features, held.hand), networks.arm.mse(held.features, held.arm),
                             len(held.features), tuple(dict.fromkeys(held.object_spec)))


def predict_grasp(networks: GraspNetworks, spec: str, grasp_type: str) -> GraspPrediction:
    """The ensemble's grasp of object ``spec`` with ``grasp_type`` (see ``GRASP_TYPE_BITS``)."""
    features = spec_features(spec, grasp_type)[None]
    hand_all, arm_all = networks.hand.predict_networks(features), networks.arm.predict_networks(features)
    sigma, alpha = hand_all.mean(axis=0), arm_all.mean(axis=0)
    motors = np.clip(networks.hand_synergies.inverse_transform(sigma), networks.coupling.motor_lower,
                     networks.coupling.motor_upper)
    position, quaternion = networks.arm_synergies.inverse_transform(alpha)
    return GraspPrediction(features[0], sigma[0], motors[0], networks.coupling.joints(motors)[0], alpha[0],
                           position[0], quaternion[0], hand_all.std(axis=0)[0], arm_all.std(axis=0)[0])
