"""A fitted grasp model to and from :class:`~synergrasp.io.model.ModelData`, the typed record that
:func:`synergrasp.io.write_model` and :func:`synergrasp.io.read_model` store (no file access here)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from synergrasp.errors import FileFormatError
from synergrasp.graspable.model import GraspModel, model_from_arrays
from synergrasp.io.model import GMMArrays, ModelData, PCAArrays


def model_to_data(
    model: GraspModel,
    *,
    hand: str,
    object: str,
    joint_names: Sequence[str],
    attrs: Mapping[str, Any] | None = None,
) -> ModelData:
    """The model file's content of a fitted model: groups ``pca`` (synergy method), ``gmm``, ``bic``; datasets
    ``threshold``, ``feature_offset``, ``feature_scale``, ``feature_names``, ``joint_names``; attributes ``method``,
    ``hand``, ``object``, ``n_components``, ``bic_criterion`` and ``attrs``."""
    arrays = model.to_arrays()
    groups: dict[str, dict[str, np.ndarray]] = {}
    stored_attrs: dict[str, Any] = {"n_components": int(model.space_.n_components_)}
    if "bic" in arrays:
        bic = dict(arrays["bic"])
        stored_attrs["bic_criterion"] = str(bic.pop("criterion"))
        groups["bic"] = bic
    return ModelData(
        method=model.method,
        hand=hand,
        object=object,
        feature_names=tuple(str(name) for name in arrays["feature_names"]),
        gmm=GMMArrays(**arrays["gmm"]),
        joint_names=tuple(joint_names),
        pca=PCAArrays(**arrays["pca"]) if "pca" in arrays else None,
        threshold=float(arrays["threshold"]),
        feature_offset=arrays["feature_offset"],
        feature_scale=arrays["feature_scale"],
        groups=groups,
        attrs={**stored_attrs, **dict(attrs or {})},
    )


def model_from_data(data: ModelData) -> GraspModel:
    """Rebuild the fitted model a model file holds (inverse of :func:`model_to_data`).

    Raises :class:`FileFormatError` when the data lack what the method needs.
    """
    if data.threshold is None:
        raise FileFormatError("the model has no 'threshold'")
    arrays: dict[str, Any] = {
        "method": data.method,
        "gmm": {name: getattr(data.gmm, name) for name in ("weights", "means", "covariances")},
        "threshold": data.threshold,
        "feature_names": data.feature_names,
    }
    for name in ("feature_offset", "feature_scale"):
        if getattr(data, name) is not None:
            arrays[name] = getattr(data, name)
    if data.pca is not None:
        arrays["pca"] = {name: getattr(data.pca, name) for name in PCAArrays.__dataclass_fields__}
    if "bic" in data.groups:
        bic = data.groups["bic"]
        missing = [name for name in ("n_components", "standard", "paper") if name not in bic]
        if missing:
            raise FileFormatError(f"the model's 'bic' group lacks {', '.join(missing)}")
        arrays["bic"] = {**bic, "criterion": str(data.attrs.get("bic_criterion", "standard"))}
    model = model_from_arrays(arrays)
    if data.joint_names and model.n_joints_ != len(data.joint_names):
        raise FileFormatError(f"the model has {model.n_joints_} joints but it names "
                              f"{len(data.joint_names)}")
    return model
