"""Cartesian arm synergies of paper 1, eqs. (5)-(8): the first principal component of the palm positions and of the
palm quaternions' vector parts, both in the object frame.

P (N, 3) holds palm positions p_h^obj and E (N, 3) quaternion vector parts. After mean-centring, PCA gives S_p and
S_eps (3 x 3); their first components e_p, e_eps give a palm pose from two coefficients:
p = p_mean + e_p alpha_p (6), eps = eps_mean + e_eps alpha_eps (7), eta = sqrt(1 - |eps|^2) (8).

Quaternion sign. q and -q are one rotation but have opposite vector parts, so E needs one sign per row chosen
consistently, and eq. (8) (eta >= 0) must hold for it. Taking eta >= 0 of the raw quaternions (the paper's literal
reading, ``reference="identity"``) is consistent only while every palm orientation is well within 180 degrees of the
object frame; the robot palm of a grasp from above (palm facing down, -z) is about 180 degrees from it, eta is then
about 0 and sensor noise flips the row's sign, which splits alpha_eps of one object family into two clusters. By
default (``reference="mean"``) each orientation is therefore taken relative to the set's mean orientation
q_ref (:func:`~synergrasp.spatial.quat_mean`): q_rel = q * q_ref^-1 (R = R_rel R_ref: the rotation from
the mean palm orientation to this one, its axis in object-frame coordinates), sign eta_rel >= 0; E holds the vector
parts of q_rel and eqs. (7)-(8) give q_rel, so q = q_rel * q_ref. With q_ref = identity this is eqs. (5)-(8) as
printed.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.decomposition import PCA

from synergrasp._validation import as_batch, check_choice
from synergrasp.errors import InvalidParameterError
from synergrasp.spatial import (quat_conjugate, quat_mean, quat_multiply, quat_normalize, quat_to_matrix,
                                          rotation_angle)

ORIENTATION_REFERENCES = ("mean", "identity")
IDENTITY_QUATERNION = np.array([1.0, 0.0, 0.0, 0.0])


class CartesianSynergies(BaseEstimator):
    """PCA of palm positions and quaternion vector parts (scikit-learn PCA, full bases kept).

    Parameters:
        reference: the orientation the quaternions are taken relative to before PCA: ``"mean"`` (the palm
            orientations' mean, the default) or ``"identity"`` (the object frame, eqs. (5)-(8) as printed).

    Attributes:
        position_mean_: (3,) [m]; position_components_: (3, 3) rows S_p^T (decreasing variance); e_p = row 0.
        position_variance_ratio_: (3,).
        orientation_reference_: (4,) q_ref (w, x, y, z), object frame.
        orientation_mean_: (3,); orientation_components_: (3, 3); e_eps = row 0; orientation_variance_ratio_: (3,).
    """

    def __init__(self, reference: str = "mean"):
        self.reference = reference

    def fit(self, palm_position: np.ndarray, palm_quaternion: np.ndarray) -> CartesianSynergies:
        """Fit from (N, 3) [m] positions and (N, 4) quaternions (w, x, y, z), object frame; returns self."""
        check_choice("reference", self.reference, ORIENTATION_REFERENCES)
        p, _ = as_batch("palm_position", palm_position, (3,))
        q, _ = as_batch("palm_quaternion", palm_quaternion, (4,))
        if len(p) != len(q) or len(p) < 3:
            raise InvalidParameterError(f"The palm poses must be at least 3 rows of equal count. Got {len(p)} and {len(q)} instead.")
        self.orientation_reference_ = quat_mean(q) if self.reference == "mean" else IDENTITY_QUATERNION.copy()
        eps = self._relative(q)[:, 1:]
        for name, data in (("position", p), ("orientation", eps)):
            pca = PCA(n_components=3, svd_solver="full").fit(data)
            # C-ordered copies (PCA gives Fortran-ordered views): a basis read back from a file, which is C-ordered,
            # then takes the same BLAS path and gives the same coefficients to the bit.
            setattr(self, f"{name}_mean_", np.ascontiguousarray(pca.mean_))
            setattr(self, f"{name}_components_", np.ascontiguousarray(pca.components_))
            setattr(self, f"{name}_variance_ratio_", np.ascontiguousarray(pca.explained_variance_ratio_))
        return self

    def _relative(self, q: np.ndarray) -> np.ndarray:
        """q_rel = q * q_ref^-1 (..., 4), sign eta_rel >= 0."""
        return quat_normalize(quat_multiply(quat_normalize(q), quat_conjugate(self.orientation_reference_)))

    @property
    def e_p(self) -> np.ndarray:
        """(3,) first position synergy."""
        return self.position_components_[0]

    @property
    def e_eps(self) -> np.ndarray:
        """(3,) first orientation synergy."""
        return self.orientation_components_[0]

    def transform(self, palm_position: np.ndarray, palm_quaternion: np.ndarray) -> np.ndarray:
        """Coefficients (N, 2): alpha_p [m], alpha_eps [-], projections on e_p and e_eps."""
        eps = self._relative(np.asarray(palm_quaternion, dtype=np.float64))[..., 1:]
        alpha_p = (np.asarray(palm_position) - self.position_mean_) @ self.e_p
        alpha_eps = (eps - self.orientation_mean_) @ self.e_eps
        return np.stack([alpha_p, alpha_eps], axis=-1)

    def inverse_transform(self, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Palm positions (N, 3) [m] and unit quaternions (N, 4) (w >= 0, object frame) from coefficients (N, 2),
        eqs. (6)-(8), then q = q_rel * q_ref.

        Where |eps| > 1 the vector part is scaled back to the unit sphere (eta = 0).
        """
        alpha = np.asarray(alpha, dtype=np.float64)
        position = self.position_mean_ + alpha[..., :1] * self.e_p
        eps = self.orientation_mean_ + alpha[..., 1:2] * self.e_eps
        norm = np.linalg.norm(eps, axis=-1, keepdims=True)
        eps = np.where(norm > 1, eps / norm, eps)
        eta = np.sqrt(np.clip(1 - np.sum(eps**2, axis=-1, keepdims=True), 0.0, None))
        relative = np.concatenate([eta, eps], axis=-1)
        return position, quat_normalize(quat_multiply(relative, self.orientation_reference_))

    def reconstruction_error(self, palm_position: np.ndarray, palm_quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per pose: position error (N,) [m] and orientation error (N,) [rad] of the two-coefficient reconstruction."""
        position, quaternion = self.inverse_transform(self.transform(palm_position, palm_quaternion))
        return (np.linalg.norm(position - palm_position, axis=-1),
                rotation_angle(quat_to_matrix(quaternion), quat_to_matrix(palm_quaternion)))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Learned state as plain arrays."""
        names = ("position_mean", "position_components", "position_variance_ratio", "orientation_reference",
                 "orientation_mean", "orientation_components", "orientation_variance_ratio")
        return {name: np.array(getattr(self, name + "_")) for name in names}

    @classmethod
    def from_arrays(cls, arrays: dict) -> CartesianSynergies:
        """Rebuild from :meth:`to_arrays`. Arrays without ``orientation_reference`` (files written before it existed)
        get the identity, which is what their coefficients were computed with."""
        basis = cls("mean" if "orientation_reference" in arrays else "identity")
        basis.orientation_reference_ = IDENTITY_QUATERNION.copy()
        for name, value in arrays.items():
            setattr(basis, name + "_", np.asarray(value, dtype=np.float64))
        return basis
