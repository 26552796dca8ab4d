"""Postural synergies of the finger joints: principal components of grasp postures (paper 2, section III).

A posture ``q`` (nj joints) [rad] maps to synergy coefficients ``s = W^T (q - q_mean)`` and back with
``q = q_mean + W s``, ``W`` holding the first ``n_synergies`` principal directions as columns. (The paper writes
``s = W^T q``; centring on the mean posture is the usual PCA reading and is what Fig. 2 plots around ``q_mean``.)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.decomposition import PCA

from synergrasp._validation import as_batch, check_int
from synergrasp.errors import FileFormatError, InvalidParameterError

PCA_ARRAY_NAMES = ("mean", "components", "explained_variance", "explained_variance_ratio")


class SynergyBasis(BaseEstimator):
    """Principal-component synergies of finger joint angles, wrapping :class:`sklearn.decomposition.PCA`.

    Parameters
    ----------
    n_synergies:
        Number of synergies (principal components) kept; paper 2 keeps 3 for the Barrett hand.

    Attributes
    ----------
    components_: (n_synergies, nj) [-] unit synergy directions in joint space, rows ordered by variance.
    mean_: (nj,) [rad] mean posture.
    explained_variance_: (n_synergies,) [rad^2] variance of the training postures along each synergy.
    explained_variance_ratio_: (n_synergies,) [-] that variance over the total joint variance.
    n_joints_: number of joints nj.
    """

    def __init__(self, n_synergies: int = 3):
        self.n_synergies = n_synergies

    def fit(self, q: np.ndarray) -> SynergyBasis:
        """Learn the synergies from postures ``q`` of shape (n_grasps, nj) [rad]; returns ``self``."""
        if np.ndim(q) != 2:
            raise InvalidParameterError(
                f"The 'q' parameter must be an array of shape (n_grasps, nj). Got shape {np.shape(q)} instead."
            )
        postures, _ = as_batch("q", q, (np.shape(q)[1],))
        n_grasps, n_joints = postures.shape
        n_synergies = check_int("n_synergies", self.n_synergies, minimum=1, maximum=min(n_grasps, n_joints))
        pca = PCA(n_components=n_synergies, svd_solver="full").fit(postures)
        self._set_learned(pca.mean_, pca.components_, pca.explained_variance_, pca.explained_variance_ratio_)
        return self

    def transform(self, q: np.ndarray) -> np.ndarray:
        """Synergy coefficients ``s`` (batch, n_synergies) [rad] of postures ``q`` (batch, nj) or (nj,) [rad]."""
        postures, single = as_batch("q", q, (self._n_joints(),))
        coefficients = (postures - self.mean_) @ self.components_.T
        return coefficients[0] if single else coefficients

    def inverse_transform(self, s: np.ndarray) -> np.ndarray:
        """Postures ``q`` (batch, nj) [rad] from coefficients ``s`` (batch, n_synergies) or (n_synergies,) [rad]."""
        self._n_joints()
        coefficients, single = as_batch("s", s, (self.components_.shape[0],))
        postures = self.mean_ + coefficients @ self.components_
        return postures[0] if single else postures

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The learned state as plain arrays (the model file's ``pca`` group)."""
        self._n_joints()
        return {name: np.array(getattr(self, name + "_")) for name in PCA_ARRAY_NAMES}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> SynergyBasis:
        """Rebuild a fitted basis from :meth:`to_arrays`' dictionary."""
        missing = [name for name in PCA_ARRAY_NAMES if name not in arrays]
        if missing:
            raise FileFormatError(f"synergy arrays lack {', '.join(missing)}")
        components = np.asarray(arrays["components"], dtype=np.float64)
        if components.ndim != 2:
            raise FileFormatError(f"synergy components must be 2-D, got shape {components.shape}")
        n_synergies, n_joints = components.shape
        shapes = {"mean": (n_joints,), "explained_variance": (n_synergies,), "explained_variance_ratio": (n_synergies,)}
        for name, shape in shapes.items():
            if np.shape(arrays[name]) != shape:
                raise FileFormatError(f"synergy array {name!r} must have shape {shape}, got {np.shape(arrays[name])}")
        basis = cls(n_synergies=n_synergies)
        basis._set_learned(arrays["mean"], components, arrays["explained_variance"], arrays["explained_variance_ratio"])
        return basis

    def _set_learned(self, mean, components, explained_variance, explained_variance_ratio) -> None:
        # C order whatever the source (scikit-learn's PCA gives a Fortran-ordered view): a fitted basis and the same
        # basis read back from a file then take the same BLAS path, so their transforms agree to the bit.
        self.mean_ = np.array(mean, dtype=np.float64, order="C")
        self.components_ = np.array(components, dtype=np.float64, order="C")
        self.explained_variance_ = np.array(explained_variance, dtype=np.float64)
        self.explained_variance_ratio_ = np.array(explained_variance_ratio, dtype=np.float64)
        self.n_joints_ = self.components_.shape[1]

    def _fitted(self) -> bool:
        return hasattr(self, "components_")

    def _n_joints(self) -> int:
        if not self._fitted():
            raise InvalidParameterError("This SynergyBasis is not fitted yet; call fit(q) first.")
        return self.n_joints_
