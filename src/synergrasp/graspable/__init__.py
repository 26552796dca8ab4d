"""The graspable space of paper 2: a GMM over grasp features, BIC selection, a threshold, likelihood-ascent
synthesis, and the joint-space GMM + GMR baseline (Huang et al., ICRA 2013)."""

from synergrasp.graspable.features import joint_feature_names, pose_features, synergy_feature_names
from synergrasp.graspable.gmr import GaussianMixtureRegression
from synergrasp.graspable.mixture import GaussianMixtureDensity, paper_bic, standard_bic
from synergrasp.graspable.model import GMRGraspModel, SynergyGraspModel, model_from_arrays
from synergrasp.graspable.protocol import (
    SynthesisMetrics,
    initial_poses,
    joints_within_limits,
    palm_facing_rotation,
    synthesis_metrics,
)
from synergrasp.graspable.space import GraspableSpace
from synergrasp.graspable.synthesis import AscentOptions, SynthesisOptions, SynthesisResult

__all__ = [
    "AscentOptions",
    "GMRGraspModel",
    "GaussianMixtureDensity",
    "GaussianMixtureRegression",
    "GraspableSpace",
    "SynergyGraspModel",
    "SynthesisMetrics",
    "SynthesisOptions",
    "SynthesisResult",
    "initial_poses",
    "joint_feature_names",
    "joints_within_limits",
    "model_from_arrays",
    "palm_facing_rotation",
    "paper_bic",
    "pose_features",
    "standard_bic",
    "synergy_feature_names",
    "synthesis_metrics",
]
