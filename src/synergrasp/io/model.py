"""The model file (HDF5): format ``"synergrasp.model"``, version 1.

Layout: root attributes ``format``, ``version``, ``method`` (``"synergy"`` | ``"gmr"``), ``hand``, ``object`` and any
other attributes; root datasets ``feature_names`` (D,) strings, ``joint_names`` (nj,) strings, ``threshold`` (scalar,
natural-log likelihood), optional ``feature_offset`` (D,) and ``feature_scale`` (D,); group ``gmm`` (``weights``
(K,), ``means`` (K, D), ``covariances`` (K, D, D)); group ``pca`` (``mean`` (nj,), ``components`` (ns, nj),
``explained_variance`` (ns,), ``explained_variance_ratio`` (ns,)). Any other root dataset is kept in
:attr:`ModelData.arrays`, any other group (of datasets) in :attr:`ModelData.groups`, so a learner can store what it
needs. Features are standardized as ``(x - feature_offset) / feature_scale`` before the GMM when those are given.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from synergrasp.errors import InvalidParameterError
from synergrasp.io._hdf5 import (
    FORMAT_ATTR,
    VERSION_ATTR,
    check_attrs,
    file_error,
    open_for_reading,
    open_for_writing,
    read_array,
    read_attr,
    read_attrs,
    read_strings,
    write_attrs,
    write_strings,
)
from synergrasp.io.paths import resolved_spec, stored_spec

MODEL_FORMAT = "synergrasp.model"
MODEL_VERSION = 1
METHODS = ("synergy", "gmr")

_WEIGHT_TOLERANCE = 1e-6  # |sum(weights) - 1|
_SYMMETRY_TOLERANCE = 1e-8  # relative to the largest covariance entry
_NAME_ATTRS = ("method", "hand", "object")
_RESERVED_ATTRS = (FORMAT_ATTR, VERSION_ATTR, *_NAME_ATTRS)
_STRING_DATASETS = ("feature_names", "joint_names")
_ARRAY_DATASETS = ("threshold", "feature_offset", "feature_scale")
_GROUPS = ("pca", "gmm")


def _fail(name: str, expected: str, got: object) -> InvalidParameterError:
    return InvalidParameterError(f"The {name!r} array must be {expected}. Got {got} instead.")


def _finite(name: str, value: object, ndim: int) -> np.ndarray:
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise _fail(name, "numeric", f"dtype {array.dtype}")
    array = array.astype(np.float64, copy=False)
    if array.ndim != ndim:
        raise _fail(name, f"{ndim}-dimensional", f"shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise _fail(name, "finite (no NaN or infinity)", "non-finite values")
    return array


@dataclass(frozen=True, eq=False)
class PCAArrays:
    """A fitted PCA (scikit-learn's attribute names), e.g. the finger-joint synergies.

    Attributes:
        mean: (nj,) mean joint vector [rad].
        components: (ns, nj) principal axes, one per row (unit norm).
        explained_variance: (ns,) variance along each axis [rad^2].
        explained_variance_ratio: (ns,) fraction of the total variance along each axis.
    """

    mean: np.ndarray
    components: np.ndarray
    explained_variance: np.ndarray
    explained_variance_ratio: np.ndarray

    def __post_init__(self) -> None:
        for name, ndim in (("mean", 1), ("components", 2), ("explained_variance", 1),
                           ("explained_variance_ratio", 1)):
            object.__setattr__(self, name, _finite(f"pca/{name}", getattr(self, name), ndim))
        count, size = self.components.shape
        if len(self.mean) != size:
            raise _fail("pca/mean", f"of shape ({size},) like the components' columns", f"shape {self.mean.shape}")
        for name in ("explained_variance", "explained_variance_ratio"):
            if getattr(self, name).shape != (count,):
                raise _fail(f"pca/{name}", f"of shape ({count},), one per component",
                            f"shape {getattr(self, name).shape}")


@dataclass(frozen=True, eq=False)
class GMMArrays:
    """A Gaussian mixture with full covariances (scikit-learn's attribute names).

    Attributes:
        weights: (K,) mixing weights, >= 0, summing to 1.
        means: (K, D) component means (in standardized feature units when an offset and scale are stored).
        covariances: (K, D, D) symmetric positive-definite covariance matrices.
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    def __post_init__(self) -> None:
        for name, ndim in (("weights", 1), ("means", 2), ("covariances", 3)):
            object.__setattr__(self, name, _finite(f"gmm/{name}", getattr(self, name), ndim))
        count, size = self.means.shape
        if self.weights.shape != (count,):
            raise _fail("gmm/weights", f"of shape ({count},), one per component", f"shape {self.weights.shape}")
        if np.any(self.weights < 0) or abs(self.weights.sum() - 1.0) > _WEIGHT_TOLERANCE:
            raise _fail("gmm/weights", "non-negative and sum to 1", f"sum {self.weights.sum():.9g}")
        if self.covariances.shape != (count, size, size):
            raise _fail("gmm/covariances", f"of shape ({count}, {size}, {size})", f"shape {self.covariances.shape}")
        asymmetry = np.abs(self.covariances - self.covariances.transpose(0, 2, 1)).max(initial=0.0)
        if asymmetry > _SYMMETRY_TOLERANCE * max(np.abs(self.covariances).max(initial=0.0), 1e-300):
            raise _fail("gmm/covariances", "symmetric", f"asymmetry {asymmetry:.3g}")
        try:
            np.linalg.cholesky(self.covariances)
        except np.linalg.LinAlgError:
            raise _fail("gmm/covariances", "positive definite", "a singular or indefinite matrix") from None

    @property
    def n_components(self) -> int:
        """Number of components K."""
        return len(self.weights)

    @property
    def n_features(self) -> int:
        """Dimension D."""
        return self.means.shape[1]


@dataclass(frozen=True, eq=False)
class ModelData:
    """What a model file holds: arrays and names, no behaviour (the learners convert to and from it).

    Attributes:
        method: ``"synergy"`` (PCA synergies + GMM graspable space, paper 2) or ``"gmr"`` (GMM + GMR baseline).
        hand: built-in hand name or MJCF path the model was learned for.
        object: object name, mesh path or spec the model was learned for.
        feature_names: (D,) names of the feature columns of the GMM, e.g. o1, o2, h, s for Barrett.
        gmm: the Gaussian mixture over the features.
        joint_names: (nj,) the hand's joints, in the order of the PCA mean and of grasp-file joints.
        pca: the synergies (required for method ``"synergy"``).
        threshold: natural-log likelihood threshold of the graspable space (required for method ``"synergy"``).
        feature_offset: optional (D,) subtracted from the features before the GMM.
        feature_scale: optional (D,) positive, divides the features (after the offset) before the GMM.
        arrays: other root datasets by name.
        groups: other groups by name, each a mapping of dataset name to array.
        attrs: other root attributes (str, bool, int, float or 1-D sequences), e.g. the BIC choice of K.
    """

    method: str
    hand: str
    object: str
    feature_names: tuple[str, ...]
    gmm: GMMArrays
    joint_names: tuple[str, ...] = ()
    pca: PCAArrays | None = None
    threshold: float | None = None
    feature_offset: np.ndarray | None = None
    feature_scale: np.ndarray | None = None
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    groups: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)
    attrs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.method not in METHODS:
            raise InvalidParameterError(
                f"The 'method' field must be one of {', '.join(map(repr, METHODS))}. Got {self.method!r} instead."
            )
        for name in ("hand", "object"):
            if not isinstance(getattr(self, name), str):
                raise InvalidParameterError(
                    f"The {name!r} field must be a string. Got {getattr(self, name)!r} instead."
                )
        for name in _STRING_DATASETS:
            names = tuple(getattr(self, name))
            if not all(isinstance(item, str) for item in names) or len(set(names)) != len(names):
                raise InvalidParameterError(f"The {name!r} field must hold distinct strings. Got {names!r} instead.")
            set_(self, name, names)
        if not isinstance(self.gmm, GMMArrays):
            raise InvalidParameterError(f"The 'gmm' field must be a GMMArrays. Got {type(self.gmm).__name__} instead.")
        size = self.gmm.n_features
        if len(self.feature_names) != size:
            raise InvalidParameterError(
                f"The 'feature_names' field must name the GMM's {size} features. Got {len(self.feature_names)} names."
            )
        for name in ("feature_offset", "feature_scale"):
            if getattr(self, name) is not None:
                array = _finite(name, getattr(self, name), 1)
                if array.shape != (size,):
                    raise _fail(name, f"of shape ({size},), one per feature", f"shape {array.shape}")
                set_(self, name, array)
        if self.feature_scale is not None and np.any(self.feature_scale <= 0):
            raise _fail("feature_scale", "positive", "a value <= 0")
        if self.threshold is not None:
            set_(self, "threshold", float(_finite("threshold", self.threshold, 0)))
        if self.method == "synergy" and (self.pca is None or self.threshold is None):
            raise InvalidParameterError("The 'synergy' method needs the 'pca' and 'threshold' fields. Got None.")
        if self.pca is not None and self.joint_names and len(self.pca.mean) != len(self.joint_names):
            raise _fail("pca/mean", f"of shape ({len(self.joint_names)},), one per joint name",
                        f"shape {self.pca.mean.shape}")
        reserved = {*_STRING_DATASETS, *_ARRAY_DATASETS, *_GROUPS}
        arrays = {}
        for name, value in dict(self.arrays).items():
            if not isinstance(name, str) or not name or "/" in name or name in reserved:
                raise InvalidParameterError(f"The 'arrays' field must use names other than {sorted(reserved)}. "
                                            f"Got {name!r} instead.")
            arrays[name] = np.asarray(value)
            if arrays[name].dtype.kind not in "biuf":
                raise _fail(name, "numeric or boolean", f"dtype {arrays[name].dtype}")
        groups = {}
        for group_name, members in dict(self.groups).items():
            if not isinstance(group_name, str) or not group_name or "/" in group_name or group_name in reserved:
                raise InvalidParameterError(f"The 'groups' field must use names other than {sorted(reserved)}. "
                                            f"Got {group_name!r} instead.")
            groups[group_name] = {name: np.asarray(value) for name, value in dict(members).items()}
            for name, array in groups[group_name].items():
                if not isinstance(name, str) or not name or "/" in name or array.dtype.kind not in "biuf":
                    raise _fail(f"{group_name}/{name}", "numeric or boolean and named without '/'", f"{array.dtype}")
        set_(self, "arrays", arrays)
        set_(self, "groups", groups)
        set_(self, "attrs", dict(self.attrs))


def write_model(path: str | os.PathLike[str], model: ModelData) -> None:
    """Write a model file atomically.

    Raises:
        FileFormatError: invalid attributes (the message names the file).
        InvalidParameterError: the destination directory does not exist or is not writable.
    """
    try:
        stored_attrs = check_attrs(model.attrs, _RESERVED_ATTRS)
    except InvalidParameterError as error:
        raise file_error(path, str(error)) from None
    with open_for_writing(path, MODEL_FORMAT, MODEL_VERSION) as handle:
        for name in _NAME_ATTRS:
            handle.attrs[name] = stored_spec(getattr(model, name), Path(path).parent)
        write_attrs(handle, stored_attrs)
        for name in _STRING_DATASETS:
            write_strings(handle, name, getattr(model, name))
        for name in _ARRAY_DATASETS:
            if getattr(model, name) is not None:
                handle.create_dataset(name, data=getattr(model, name))
        parts = {"gmm": model.gmm, "pca": model.pca}
        for group_name, part in parts.items():
            if part is not None:
                group = handle.create_group(group_name)
                for name in part.__dataclass_fields__:
                    group.create_dataset(name, data=getattr(part, name))
        for name, array in model.arrays.items():
            handle.create_dataset(name, data=array)
        for group_name, members in model.groups.items():
            group = handle.create_group(group_name)
            for name, array in members.items():
                group.create_dataset(name, data=array)


def _read_group(path: str | os.PathLike[str], handle: h5py.File, name: str, kind: type) -> Any:
    group = handle[name]
    if not isinstance(group, h5py.Group):
        raise file_error(path, f"{name!r} must be a group")
    missing = [member for member in kind.__dataclass_fields__ if not isinstance(group.get(member), h5py.Dataset)]
    if missing:
        raise file_error(path, f"dataset {name}/{missing[0]} is missing")
    return kind(**{member: read_array(group[member]) for member in kind.__dataclass_fields__})


def read_model(path: str | os.PathLike[str]) -> ModelData:
    """Read and validate a model file.

    Raises:
        FileFormatError: missing or non-HDF5 file, wrong format or version, missing or invalid arrays.
    """
    with open_for_reading(path, MODEL_FORMAT, MODEL_VERSION) as handle:
        try:
            names = {}
            for name in _NAME_ATTRS:
                value = read_attr(handle, name)
                if not isinstance(value, str):
                    raise file_error(path, f"attribute {name!r} is missing or not a string")
                names[name] = resolved_spec(value, Path(path).parent)
            if "gmm" not in handle:
                raise file_error(path, "group 'gmm' is missing")
            if "feature_names" not in handle:
                raise file_error(path, "dataset 'feature_names' is missing")
            strings = {name: read_strings(handle[name]) for name in _STRING_DATASETS if name in handle}
            arrays = {name: read_array(handle[name]) for name in _ARRAY_DATASETS if name in handle}
            reserved = {*_STRING_DATASETS, *_ARRAY_DATASETS, *_GROUPS}
            extra_arrays = {name: read_array(node) for name, node in handle.items()
                            if name not in reserved and isinstance(node, h5py.Dataset)}
            extra_groups = {
                name: {member: read_array(item) for member, item in node.items() if isinstance(item, h5py.Dataset)}
                for name, node in handle.items() if name not in reserved and isinstance(node, h5py.Group)
            }
            return ModelData(
                **names,
                **strings,
                gmm=_read_group(path, handle, "gmm", GMMArrays),
                pca=_read_group(path, handle, "pca", PCAArrays) if "pca" in handle else None,
                **arrays,
                arrays=extra_arrays,
                groups=extra_groups,
                attrs=read_attrs(handle, skip=_RESERVED_ATTRS),
            )
        except InvalidParameterError as error:
            raise file_error(path, str(error)) from None
