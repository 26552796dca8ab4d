"""The graspable space of paper 2: a GMM over grasp features, BIC selection, a threshold, likelihood-ascent
synthesis, and the joint-space GMM + GMR baseline (Huang et al., ICRA 2013).

A public name is imported from its module when first used, so that importing one module of the package (the
protocol numbers of :mod:`.paper` that the command line's help quotes) does not load scikit-learn.
"""

from synergrasp._lazy import lazy_attributes

_HOMES = {
    **{name: "features" for name in ("joint_feature_names", "pose_features", "synergy_feature_names")},
    "GaussianMixtureRegression": "gmr",
    **{name: "mixture" for name in ("GaussianMixtureDensity", "paper_bic", "standard_bic")},
    **{name: "model" for name in ("GMRGraspModel", "SynergyGraspModel", "model_from_arrays")},
    **{name: "protocol" for name in ("SynthesisMetrics", "initial_poses", "joints_within_limits",
                                     "palm_facing_rotation", "synthesis_metrics")},
    "GraspableSpace": "space",
    **{name: "synthesis" for name in ("AscentOptions", "SynthesisOptions", "SynthesisResult")},
}
"""Where each public name lives."""


__getattr__ = lazy_attributes("synergrasp.graspable", _HOMES)

__all__ = sorted(_HOMES)
