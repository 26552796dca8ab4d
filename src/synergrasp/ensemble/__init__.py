"""The multiple neural networks of paper 1: fitnet-like networks trained by Levenberg-Marquardt, batched over an
ensemble, and their use from object size and grasp type to hand and arm synergy coefficients.

* :class:`EnsembleRegressor`: the scikit-learn-style ensemble (fit / predict / predict_networks).
* :func:`train_grasp_networks`, :func:`evaluate_grasp_networks`, :func:`predict_grasp`: paper 1's hand and arm MNNs.
* Building blocks: :class:`MinMaxScaling` (removeconstantrows + mapminmax), :func:`divide_rand`, :class:`Architecture`,
  :func:`nguyen_widrow`, :class:`LMSettings`, :func:`train_lm`, :func:`damped_step`.
"""

from synergrasp._lazy import lazy_attributes

_HOMES = {
    "DIVISION": "division", "divide_rand": "division",
    "EnsembleRegressor": "estimator",
    **{name: "grasp_networks" for name in (
        "ARM_OUTPUT_NAMES", "FEATURE_NAMES", "GRASP_TYPE_BITS", "HAND_OUTPUT_NAMES", "PAPER_RATIO", "GraspNetworks",
        "GraspPrediction", "HandCoupling", "HeldOut", "NetworkEvaluation", "evaluate_grasp_networks", "grasp_features",
        "grasp_type_bit", "held_out_objects", "object_features", "predict_grasp", "spec_features",
        "train_grasp_networks")},
    **{name: "levenberg_marquardt" for name in ("STOP_REASONS", "LMResult", "LMSettings", "damped_step", "train_lm")},
    **{name: "network" for name in ("ACTIVATIONS", "Architecture", "forward", "jacobian", "nguyen_widrow")},
    "MinMaxScaling": "scaling",
}
"""Where each public name lives: a name is imported from its module when first used, so that importing one module
of the package (the command line's help) does not load scikit-learn with the estimator."""


__getattr__ = lazy_attributes("synergrasp.ensemble", _HOMES)

__all__ = sorted(_HOMES)
