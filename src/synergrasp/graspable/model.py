"""The two grasp models: paper 2's synergy graspable space, and the joint-space GMM + GMR baseline.

Both learn from a grasp set given as plain arrays in the object frame: ``position`` (N, 3) [m] and ``rotation``
(N, 3, 3) of the hand root body, ``joints`` (N, nj) [rad]; both answer the same :meth:`synthesize` call (start poses,
the object centre, :class:`~synergrasp.graspable.synthesis.SynthesisOptions`) with a
:class:`~synergrasp.graspable.synthesis.SynthesisResult`, and say what a run records (:meth:`synthesis_attrs`,
:meth:`start_joints`); both convert to and from a plain dictionary of arrays
(:meth:`to_arrays`, :func:`model_from_arrays`) that the model file stores.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from sklearn.base import BaseEstimator, clone

from synergrasp._validation import as_batch
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.graspable.features import (
    N_POSE_FEATURES,
    POSITION_COLUMNS,
    POSTURE_COLUMNS,
    SCALE_GROUPS,
    joint_feature_names,
    pose_features,
    split_features,
    synergy_feature_names,
)
from synergrasp.graspable.gmr import GaussianMixtureRegression
from synergrasp.graspable.space import GraspableSpace
from synergrasp.graspable.synthesis import SynthesisOptions, SynthesisResult, ascend_likelihood
from synergrasp.progress import ProgressCallback
from synergrasp.synergy import SynergyBasis

SYNERGY_METHOD = "synergy"
GMR_METHOD = "gmr"
METHODS = (SYNERGY_METHOD, GMR_METHOD)


class _GraspModel(BaseEstimator):
    """What both models share: the fitted graspable space and its views."""

    method: str

    def component_positions(self) -> np.ndarray:
        """Hand-position part (K, 3) [m] of the GMM centres, in the object frame (unscaled)."""
        return self._fitted_space().component_means()[:, POSITION_COLUMNS]

    def position_log_likelihood(self, position: np.ndarray) -> np.ndarray:
        """Natural-log marginal likelihood (N,) of hand positions (N, 3) [m] (the hand-position projection of the
        graspable space, paper 2's Figs. 4b and 6), evaluated in model coordinates."""
        space = self._fitted_space()
        positions, _ = as_batch("position", position, (3,))
        offset, scale = space.feature_offset_[POSITION_COLUMNS], space.feature_scale_[POSITION_COLUMNS]
        return space.density_.marginal(POSITION_COLUMNS).log_likelihood((positions - offset) / scale)

    def score_samples(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """Natural-log likelihood (N,) (model coordinates) of grasps: position (N, 3) [m], rotation (N, 3, 3),
        joints (N, nj) [rad]."""
        return self._fitted_space().score_samples(self.features(position, rotation, joints))

    def features(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """The model's features x (N, D), unscaled, of grasps (see :meth:`score_samples`)."""
        raise NotImplementedError

    @property
    def n_joints_(self) -> int:
        """Number of hand joints the fitted model synthesizes."""
        raise NotImplementedError

    @property
    def explained_variance_ratio_(self) -> tuple[float, ...]:
        """Variance share [-] of the hand postures each synergy explains; () for a model without synergies."""
        return ()

    def synthesize(self, init_position: np.ndarray, init_rotation: np.ndarray, *,
                   center: np.ndarray = (0.0, 0.0, 0.0), options: SynthesisOptions = SynthesisOptions(),
                   record_path: bool = False) -> SynthesisResult:
        """Grasps from start poses: init_position (trials, 3) [m], init_rotation (trials, 3, 3) ``R_object_hand``;
        center (3,) [m] the object centre; with ``record_path`` each trial's path."""
        raise NotImplementedError

    def synthesis_attrs(self, options: SynthesisOptions) -> dict[str, float | int]:
        """The settings of ``options`` this model's synthesis uses, as grasp-file attributes."""
        raise NotImplementedError

    def start_joints(self, result: SynthesisResult) -> np.ndarray:
        """(trials, nj) [rad] the postures the trials of ``result`` started from."""
        raise NotImplementedError

    def _fitted_space(self) -> GraspableSpace:
        if not hasattr(self, "space_"):
            raise InvalidParameterError(f"This {type(self).__name__} is not fitted yet; call fit first.")
        return self.space_

    def _space_template(self) -> GraspableSpace:
        return GraspableSpace() if self.space is None else clone(self.space)


class SynergyGraspModel(_GraspModel):
    """Paper 2: PCA synergies of the finger joints, a GMM over ``x = (o1, o2, h, s)``, and likelihood ascent.

    Parameters
    ----------
    synergies: the (unfitted) :class:`SynergyBasis` to fit, default ``SynergyBasis(n_synergies=3)``.
    space: the (unfitted) :class:`GraspableSpace` to fit, default ``GraspableSpace()`` (K by BIC).
    prefit_synergies: ``synergies`` is already fitted (one basis over many objects' grasps of the hand) and is kept
        as it is; only the graspable space is fitted.

    Attributes
    ----------
    synergies_: the fitted :class:`SynergyBasis`; space_: the fitted :class:`GraspableSpace`.
    """

    method = SYNERGY_METHOD

    def __init__(self, synergies: SynergyBasis | None = None, space: GraspableSpace | None = None,
                 prefit_synergies: bool = False):
        self.synergies = synergies
        self.space = space
        self.prefit_synergies = prefit_synergies

    def fit(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray, *,
            progress: ProgressCallback | None = None) -> SynergyGraspModel:
        """Learn from grasps: position (N, 3) [m], rotation (N, 3, 3), joints (N, nj) [rad]; returns ``self``.
        ``progress(done, total)`` is called after each mixture fitted (:meth:`GraspableSpace.fit`)."""
        if self.prefit_synergies:
            if getattr(self.synergies, "components_", None) is None:
                raise InvalidParameterError("The 'synergies' parameter must be a fitted SynergyBasis with "
                                            "prefit_synergies=True. Got an unfitted one.")
            if np.shape(joints)[-1] != self.synergies.n_joints_:
                raise InvalidParameterError(f"The grasps must have the basis's {self.synergies.n_joints_} joints. "
                                            f"Got {np.shape(joints)[-1]} instead.")
            self.synergies_ = self.synergies
        else:
            self.synergies_ = (SynergyBasis() if self.synergies is None else clone(self.synergies)).fit(joints)
        x = self.features(position, rotation, joints)
        names = synergy_feature_names(x.shape[1] - N_POSE_FEATURES)
        self.space_ = self._space_template().fit(x, feature_names=names, scale_groups=SCALE_GROUPS, progress=progress)
        return self

    def features(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """Features ``(o1, o2, h, s)`` (N, 9 + ns) of grasps (see :meth:`fit`)."""
        pose = pose_features(position, rotation)
        coefficients = np.atleast_2d(self._fitted_synergies().transform(joints))
        return np.concatenate([pose, _same_rows("joints", coefficients, len(pose))], axis=1)

    @property
    def n_joints_(self) -> int:
        return int(self._fitted_synergies().n_joints_)

    @property
    def explained_variance_ratio_(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self._fitted_synergies().explained_variance_ratio_)

    def synthesize(
        self,
        init_position: np.ndarray,
        init_rotation: np.ndarray,
        *,
        center: np.ndarray = (0.0, 0.0, 0.0),
        options: SynthesisOptions = SynthesisOptions(),
        record_path: bool = False,
        init_synergies: np.ndarray | None = None,
    ) -> SynthesisResult:
        """Likelihood ascent from start poses (paper 2, eqs. 3-4; step rule in :mod:`.synthesis`, ``options.ascent``).

        init_position: (trials, 3) [m]; init_rotation: (trials, 3, 3) ``R_object_hand``.
        center: (3,) [m] the object centre, where the fallback moves the hand.
        init_synergies: (trials, ns) [rad] start coefficients; default zeros, the mean posture.
        """
        space = self._fitted_space()
        pose = pose_features(init_position, init_rotation)
        n_synergies = self.synergies_.components_.shape[0]
        if init_synergies is None:
            start_synergies = np.zeros((len(pose), n_synergies))
        else:
            start_synergies, _ = as_batch("init_synergies", init_synergies, (n_synergies,))
            start_synergies = _same_rows("init_synergies", start_synergies, len(pose))
        centre, _ = as_batch("center", center, (3,))
        x_start = np.concatenate([pose, start_synergies], axis=1)
        trace = ascend_likelihood(space, x_start, centre[0], options.ascent, record_path)
        rotation, position, synergies = split_features(trace.features)
        return SynthesisResult(
            position=position.copy(),
            rotation=rotation,
            joints=self.synergies_.inverse_transform(synergies),
            synergies=synergies.copy(),
            log_likelihood=trace.log_likelihood,
            reached=trace.reached,
            iterations=trace.iterations,
            fallback_iterations=trace.fallback_iterations,
            init_position=pose[:, POSITION_COLUMNS].copy(),
            init_rotation=np.asarray(init_rotation, dtype=np.float64).reshape(-1, 3, 3).copy(),
            features=trace.features,
            feature_names=space.feature_names_,
            path=trace.path,
        )

    def synthesis_attrs(self, options: SynthesisOptions) -> dict[str, float | int]:
        return {f"ascent_{name}": getattr(options.ascent, name) for name in options.ascent.__dataclass_fields__}

    def start_joints(self, result: SynthesisResult) -> np.ndarray:
        """The mean posture, for every trial (the ascent starts at zero synergy coefficients)."""
        return np.repeat(self._fitted_synergies().mean_[None], result.trials, axis=0)

    def to_arrays(self) -> dict:
        """Plain arrays for the model file: ``method``, ``pca`` group, and the graspable space's arrays."""
        space = self._fitted_space()
        return {"method": np.str_(self.method), "pca": self._fitted_synergies().to_arrays(), **space.to_arrays()}

    @classmethod
    def from_arrays(cls, arrays: Mapping) -> SynergyGraspModel:
        """Rebuild a fitted model from :meth:`to_arrays`' dictionary."""
        if "pca" not in arrays:
            raise FileFormatError("a synergy model needs a 'pca' group")
        basis = SynergyBasis.from_arrays(arrays["pca"])
        space = GraspableSpace.from_arrays(arrays)
        expected = N_POSE_FEATURES + basis.components_.shape[0]
        if space.density_.n_features != expected:
            raise FileFormatError(
                f"a synergy model with {basis.components_.shape[0]} synergies needs {expected} features, "
                f"got {space.density_.n_features}"
            )
        model = cls(synergies=SynergyBasis(basis.n_synergies), space=GraspableSpace(n_components=space.n_components_))
        model.synergies_, model.space_ = basis, space
        return model

    def _fitted_synergies(self) -> SynergyBasis:
        if not hasattr(self, "synergies_"):
            raise InvalidParameterError("This SynergyGraspModel is not fitted yet; call fit first.")
        return self.synergies_


class GMRGraspModel(_GraspModel):
    """The baseline of paper 2's ref. [12]: a GMM over ``x = (o1, o2, h, q)``, query projection, then GMR.

    Parameters
    ----------
    space: the (unfitted) :class:`GraspableSpace` to fit, default ``GraspableSpace()`` (K by BIC).

    Attributes
    ----------
    space_: the fitted :class:`GraspableSpace`; regression_: the :class:`GaussianMixtureRegression` from the pose
    columns to the joint columns (model coordinates).
    """

    method = GMR_METHOD

    def __init__(self, space: GraspableSpace | None = None):
        self.space = space

    def fit(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        joints: np.ndarray,
        joint_names: Sequence[str] | None = None,
        *,
        progress: ProgressCallback | None = None,
    ) -> GMRGraspModel:
        """Learn from grasps: position (N, 3) [m], rotation (N, 3, 3), joints (N, nj) [rad]; returns ``self``.
        ``progress(done, total)`` is called after each mixture fitted (:meth:`GraspableSpace.fit`)."""
        x = self.features(position, rotation, joints)
        n_joints = x.shape[1] - N_POSE_FEATURES
        names = tuple(joint_names) if joint_names is not None else tuple(str(i + 1) for i in range(n_joints))
        self.space_ = self._space_template().fit(x, feature_names=joint_feature_names(names), scale_groups=SCALE_GROUPS,
                                                 progress=progress)
        self._build_regression()
        return self

    def features(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """Features ``(o1, o2, h, q)`` (N, 9 + nj) of grasps (see :meth:`fit`)."""
        pose = pose_features(position, rotation)
        if np.ndim(joints) not in (1, 2) or np.shape(joints)[-1] == 0:
            raise InvalidParameterError(
                f"The 'joints' parameter must be an array of shape (N, nj). Got shape {np.shape(joints)} instead."
            )
        postures, _ = as_batch("joints", joints, (np.shape(joints)[-1],))
        return np.concatenate([pose, _same_rows("joints", postures, len(pose))], axis=1)

    @property
    def n_joints_(self) -> int:
        return int(self._fitted_space().density_.n_features - N_POSE_FEATURES)

    def synthesize(
        self,
        init_position: np.ndarray,
        init_rotation: np.ndarray,
        *,
        center: np.ndarray = (0.0, 0.0, 0.0),
        options: SynthesisOptions = SynthesisOptions(),
        record_path: bool = False,
    ) -> SynthesisResult:
        """Project start poses to valid query points (``options.projection_radius``), then regress the joints
        (rules in :mod:`.gmr`; ``center`` is not used: the projection needs no fallback).

        init_position: (trials, 3) [m]; init_rotation: (trials, 3, 3) ``R_object_hand``. ``iterations`` is 1
        for every trial; the path has 2 rows, the start (with the joints GMR gives at the unprojected start pose)
        and the final grasp.
        """
        space = self._fitted_space()
        radius = options.projection_radius
        pose = pose_features(init_position, init_rotation)
        pose_model = self._pose_to_model(pose)
        projected_model, _ = self.regression_.project(pose_model, radius)
        projected = self._pose_from_model(projected_model)
        rotation, position, _ = split_features(projected)
        final_pose = np.concatenate([rotation[:, :, 0], rotation[:, :, 1], position], axis=1)
        final = self._with_joints(final_pose)
        log_p = space.density_.log_likelihood(space.to_model(final))
        n_trials = len(pose)
        return SynthesisResult(
            position=position.copy(),
            rotation=rotation,
            joints=final[:, POSTURE_COLUMNS].copy(),
            synergies=None,
            log_likelihood=log_p,
            reached=log_p >= space.threshold_,
            iterations=np.ones(n_trials, dtype=np.int64),
            fallback_iterations=np.zeros(n_trials, dtype=np.int64),
            init_position=pose[:, POSITION_COLUMNS].copy(),
            init_rotation=np.asarray(init_rotation, dtype=np.float64).reshape(-1, 3, 3).copy(),
            features=final,
            feature_names=space.feature_names_,
            path=np.stack([self._with_joints(pose), final], axis=1) if record_path else None,
        )

    def synthesis_attrs(self, options: SynthesisOptions) -> dict[str, float | int]:
        return {"projection_radius": float(options.projection_radius)}

    def start_joints(self, result: SynthesisResult) -> np.ndarray:
        """The first path row's joints (GMR's at the unprojected start), else the final joints: the baseline keeps
        no start posture of its own."""
        return (result.path[:, 0, N_POSE_FEATURES:] if result.path is not None else result.joints).copy()

    def to_arrays(self) -> dict:
        """Plain arrays for the model file: ``method`` and the graspable space's arrays."""
        return {"method": np.str_(self.method), **self._fitted_space().to_arrays()}

    @classmethod
    def from_arrays(cls, arrays: Mapping) -> GMRGraspModel:
        """Rebuild a fitted model from :meth:`to_arrays`' dictionary."""
        space = GraspableSpace.from_arrays(arrays)
        if space.density_.n_features <= N_POSE_FEATURES:
            raise FileFormatError(f"a GMR model needs more than {N_POSE_FEATURES} features")
        model = cls(space=GraspableSpace(n_components=space.n_components_))
        model.space_ = space
        model._build_regression()
        return model

    def _build_regression(self) -> None:
        n_features = self.space_.density_.n_features
        self.regression_ = GaussianMixtureRegression(
            self.space_.density_, np.arange(N_POSE_FEATURES), np.arange(N_POSE_FEATURES, n_features)
        )

    def _pose_to_model(self, pose: np.ndarray) -> np.ndarray:
        pose_columns = slice(0, N_POSE_FEATURES)
        return (pose - self.space_.feature_offset_[pose_columns]) / self.space_.feature_scale_[pose_columns]

    def _pose_from_model(self, pose_model: np.ndarray) -> np.ndarray:
        pose_columns = slice(0, N_POSE_FEATURES)
        return pose_model * self.space_.feature_scale_[pose_columns] + self.space_.feature_offset_[pose_columns]

    def _with_joints(self, pose: np.ndarray) -> np.ndarray:
        """Full features (batch, D) (unscaled): the pose (batch, 9) and the joints GMR predicts for it."""
        joints_model = self.regression_.predict(self._pose_to_model(pose))
        scale, offset = self.space_.feature_scale_[POSTURE_COLUMNS], self.space_.feature_offset_[POSTURE_COLUMNS]
        joints = joints_model * scale + offset
        return np.concatenate([pose, joints], axis=1)


GraspModel = SynergyGraspModel | GMRGraspModel
"""Either fitted grasp model."""


def model_from_arrays(arrays: Mapping) -> GraspModel:
    """Rebuild whichever model ``arrays["method"]`` names (``"synergy"`` or ``"gmr"``)."""
    method = str(arrays.get("method", ""))
    if method == SYNERGY_METHOD:
        return SynergyGraspModel.from_arrays(arrays)
    if method == GMR_METHOD:
        return GMRGraspModel.from_arrays(arrays)
    raise FileFormatError(f"unknown model method {method!r}; known: {', '.join(METHODS)}")


def _same_rows(name: str, values: np.ndarray, n_rows: int) -> np.ndarray:
    if len(values) != n_rows:
        raise InvalidParameterError(
            f"The {name!r} parameter must have as many rows as 'position' ({n_rows}). Got {len(values)} instead."
        )
    return values
