"""The graspable space against scikit-learn and analytic answers; synthesis, the GMR baseline and the protocol."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal
from sklearn.mixture import GaussianMixture

from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.graspable import (
    AscentOptions,
    GaussianMixtureDensity,
    GaussianMixtureRegression,
    GMRGraspModel,
    GraspableSpace,
    SynergyGraspModel,
    SynthesisOptions,
    SynthesisResult,
    initial_poses,
    joints_within_limits,
    model_from_arrays,
    palm_facing_rotation,
    paper_bic,
    pose_features,
    standard_bic,
    synthesis_metrics,
)
from synergrasp.graspable.features import orthonormal_rotation
from synergrasp.graspable.synthesis import _tangent_direction
from synergrasp.graspable.toy import TOY_APPROACH_AXIS, TOY_CYLINDER_RADIUS, TOY_PALM_OFFSET, toy_grasp_set
from synergrasp.synergy import SynergyBasis

APPROACH_AXIS = np.array([0.0, 0.0, 1.0])
PALM_OFFSET = np.array([0.0, 0.0, 0.05])


def random_mixture(rng: np.random.Generator, n_components: int = 3, n_features: int = 5) -> GaussianMixtureDensity:
    factors = rng.normal(size=(n_components, n_features, n_features))
    covariances = factors @ factors.transpose(0, 2, 1) + 0.3 * np.eye(n_features)
    weights = rng.uniform(0.5, 1.5, n_components)
    means = 2.0 * rng.normal(size=(n_components, n_features))
    return GaussianMixtureDensity(weights / weights.sum(), means, covariances)


def two_cluster_grasps(n_grasps: int = 400, seed: int = 0):
    """Grasps in two tight clusters, palm facing the centre from +x and from -y, two finger postures."""
    rng = np.random.default_rng(seed)
    cluster = rng.integers(2, size=n_grasps)
    palm_centres = np.array([[0.10, 0.0, 0.02], [0.0, -0.10, -0.03]])
    palm = palm_centres[cluster] + 0.008 * rng.normal(size=(n_grasps, 3))
    facing = -palm_centres[cluster] + 0.01 * rng.normal(size=(n_grasps, 3))
    roll = np.array([0.3, -1.0])[cluster] + 0.1 * rng.normal(size=n_grasps)
    rotation = palm_facing_rotation(facing, roll, APPROACH_AXIS)
    position = palm - rotation @ PALM_OFFSET
    postures = np.array([[0.2, 0.9, 1.1, 0.4], [1.0, 0.3, 0.5, 1.2]])
    joints = postures[cluster] + 0.05 * rng.normal(size=(n_grasps, 4))
    return position, rotation, joints


@pytest.fixture(scope="module")
def grasps():
    return two_cluster_grasps()


@pytest.fixture(scope="module")
def synergy_model(grasps):
    space = GraspableSpace(n_components=2, random_state=0)
    return SynergyGraspModel(synergies=SynergyBasis(n_synergies=2), space=space).fit(*grasps)


@pytest.fixture(scope="module")
def gmr_model(grasps):
    return GMRGraspModel(space=GraspableSpace(n_components=2, random_state=0)).fit(*grasps)


@pytest.fixture(scope="module")
def far_starts():
    return initial_poses(60, APPROACH_AXIS, PALM_OFFSET, radius=0.4, random_state=7)


# ---------------------------------------------------------------------------------------------- mixture density
def test_log_likelihood_equals_sklearn_score_samples():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 4)) @ rng.normal(size=(4, 4)) + rng.integers(3, size=(500, 1)) * 3.0
    reference = GaussianMixture(n_components=3, covariance_type="full", random_state=0).fit(x)
    density = GaussianMixtureDensity(reference.weights_, reference.means_, reference.covariances_)
    np.testing.assert_allclose(density.precisions_cholesky, reference.precisions_cholesky_, atol=1e-10)
    points = np.concatenate([x[:50], 10.0 * rng.normal(size=(400, 4))])  # more than one evaluation block
    np.testing.assert_allclose(density.log_likelihood(points), reference.score_samples(points), rtol=1e-12)
    np.testing.assert_allclose(density.responsibilities(points), reference.predict_proba(points), atol=1e-12)


def test_fitted_space_matches_sklearn_fit():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.normal(size=(300, 3)), rng.normal(size=(300, 3)) + 4.0])
    space = GraspableSpace(n_components=2, scaling="none", random_state=5).fit(x)
    reference = GaussianMixture(n_components=2, covariance_type="full", init_params="kmeans", random_state=5).fit(x)
    np.testing.assert_allclose(space.score_samples(x), reference.score_samples(x), rtol=1e-10)
    np.testing.assert_allclose(space.means_, reference.means_)


def test_gradient_equals_finite_differences_of_the_log_likelihood():
    rng = np.random.default_rng(2)
    density = random_mixture(rng)
    x = rng.normal(size=(20, 5)) * 3.0
    _, gradient = density.log_likelihood_and_gradient(x)
    step = 1e-6
    numeric = np.stack(
        [
            (density.log_likelihood(x + step * unit) - density.log_likelihood(x - step * unit)) / (2 * step)
            for unit in np.eye(5)
        ],
        axis=1,
    )
    np.testing.assert_allclose(gradient, numeric, rtol=1e-6, atol=1e-7)


def test_likelihood_gradient_is_paper_equation_4():
    rng = np.random.default_rng(3)
    density = random_mixture(rng)
    x = rng.normal(size=(6, 5))
    log_p, gradient = density.log_likelihood_and_gradient(x)
    expected = np.zeros_like(x)
    for weight, mean, covariance in zip(density.weights, density.means, density.covariances):
        pdf = multivariate_normal(mean, covariance).pdf(x)
        expected += weight * pdf[:, None] * np.linalg.solve(covariance, (mean - x).T).T
    np.testing.assert_allclose(np.exp(log_p)[:, None] * gradient, expected, rtol=1e-9, atol=1e-15)


def test_batched_evaluation_equals_row_by_row():
    rng = np.random.default_rng(4)
    density = random_mixture(rng)
    x = rng.normal(size=(700, 5)) * 2.0
    log_p, gradient = density.log_likelihood_and_gradient(x)
    rows = [density.log_likelihood_and_gradient(x[i : i + 1]) for i in range(0, 700, 37)]
    np.testing.assert_allclose(log_p[::37], [row[0][0] for row in rows], rtol=1e-13)
    np.testing.assert_allclose(gradient[::37], [row[1][0] for row in rows], rtol=1e-12, atol=1e-12)


def test_marginal_is_the_marginal_of_each_component():
    rng = np.random.default_rng(5)
    density = random_mixture(rng)
    marginal = density.marginal([0, 3])
    x = rng.normal(size=(4, 2))
    expected = sum(
        w * multivariate_normal(m[[0, 3]], c[np.ix_([0, 3], [0, 3])]).pdf(x)
        for w, m, c in zip(density.weights, density.means, density.covariances)
    )
    np.testing.assert_allclose(np.exp(marginal.log_likelihood(x)), expected, rtol=1e-12)


def test_sampling_reproduces_the_mixture_moments():
    rng = np.random.default_rng(6)
    density = random_mixture(rng, n_components=2, n_features=2)
    samples = density.sample(40000, np.random.default_rng(0))
    mean = density.weights @ density.means
    np.testing.assert_allclose(samples.mean(axis=0), mean, atol=0.05)


# ---------------------------------------------------------------------------------------------- BIC and threshold
def test_bic_formulas_against_hand_computation():
    rng = np.random.default_rng(7)
    x = rng.normal(size=(250, 3))
    mixture = GaussianMixture(n_components=2, covariance_type="full", random_state=0).fit(x)
    total = mixture.score_samples(x).sum()
    assert paper_bic(total, 2, 250) == pytest.approx(-2.0 * total + 2 * np.log(250))
    # free parameters of 2 full-covariance components in 3-D: 2 * (3 + 6) + 1 = 19
    assert standard_bic(total, 2, 3, 250) == pytest.approx(-2.0 * total + 19 * np.log(250))
    assert standard_bic(total, 2, 3, 250) == pytest.approx(mixture.bic(x))


@pytest.mark.parametrize("criterion", ["standard", "paper"])
def test_bic_sweep_curves_and_selection(criterion):
    rng = np.random.default_rng(8)
    centres = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 6.0]])
    x = centres[rng.integers(3, size=600)] + rng.normal(size=(600, 2))
    space = GraspableSpace(component_range=(1, 5), criterion=criterion, scaling="none").fit(x)
    np.testing.assert_array_equal(space.bic_n_components_, np.arange(1, 6))
    for count, standard, paper in zip(space.bic_n_components_, space.bic_standard_, space.bic_paper_):
        mixture = GaussianMixture(n_components=count, covariance_type="full", random_state=0).fit(x)
        assert standard == pytest.approx(mixture.bic(x))
        assert paper == pytest.approx(-2.0 * mixture.score(x) * 600 + count * np.log(600))
    curve = space.bic_standard_ if criterion == "standard" else space.bic_paper_
    assert space.n_components_ == space.bic_n_components_[np.argmin(curve)]
    assert space.n_components_by_criterion_["standard"] == 3  # three well-separated blobs


def test_bic_sweep_over_processes_equals_serial():
    rng = np.random.default_rng(8)
    x = rng.normal(size=(300, 3)) + np.where(rng.random(300) < 0.5, 4.0, 0.0)[:, None]
    serial = GraspableSpace(component_range=(1, 4), workers=1).fit(x)
    parallel = GraspableSpace(component_range=(1, 4), workers=2).fit(x)
    np.testing.assert_array_equal(parallel.bic_standard_, serial.bic_standard_)
    np.testing.assert_array_equal(parallel.bic_paper_, serial.bic_paper_)
    np.testing.assert_array_equal(parallel.density_.means, serial.density_.means)


def test_coarse_to_fine_search_fits_coarse_points_and_the_neighbourhood():
    rng = np.random.default_rng(9)
    centres = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 6.0], [6.0, 6.0], [3.0, 10.0]])
    x = centres[rng.integers(5, size=800)] + 0.7 * rng.normal(size=(800, 2))
    space = GraspableSpace(component_range=(1, 9), search="coarse-to-fine", coarse_step=3, scaling="none").fit(x)
    fitted = set(space.bic_n_components_.tolist())
    assert {1, 4, 7, 9} <= fitted
    assert {space.n_components_ - 1, space.n_components_ + 1} & set(range(1, 10)) <= fitted
    assert space.n_components_ == 5
    assert len(fitted) < 9


def test_threshold_leaves_one_percent_of_training_points_below():
    rng = np.random.default_rng(10)
    x = rng.normal(size=(1000, 3)) @ np.diag([1.0, 2.0, 0.5])
    space = GraspableSpace(n_components=2).fit(x)
    scores = space.score_samples(x)
    assert np.count_nonzero(scores < space.threshold_) == 10
    assert np.count_nonzero(space.is_graspable(x)) == 990


def test_standard_scaling_and_shared_scale_groups():
    rng = np.random.default_rng(11)
    x = rng.normal(size=(400, 4)) * [1.0, 3.0, 0.1, 5.0] + [1.0, 2.0, 3.0, 4.0]
    space = GraspableSpace(n_components=1, reg_covar=1e-12).fit(x, scale_groups=[(0, 1)])
    std = x.std(axis=0)
    np.testing.assert_allclose(space.feature_offset_, x.mean(axis=0))
    np.testing.assert_allclose(space.feature_scale_, [np.sqrt((std[0] ** 2 + std[1] ** 2) / 2)] * 2 + list(std[2:]))
    np.testing.assert_allclose(space.from_model(space.to_model(x)), x)
    # a scaled mixture differs from the unscaled one only by the log-determinant of the scaling
    unscaled = GraspableSpace(n_components=1, scaling="none", reg_covar=1e-12).fit(x)
    np.testing.assert_allclose(
        space.score_samples(x) - np.log(space.feature_scale_).sum(), unscaled.score_samples(x), atol=1e-6
    )


def test_space_arrays_round_trip():
    rng = np.random.default_rng(12)
    x = rng.normal(size=(300, 3))
    space = GraspableSpace(component_range=(1, 3)).fit(x, feature_names=["a", "b", "c"])
    arrays = space.to_arrays()
    assert set(arrays["gmm"]) == {"weights", "means", "covariances"}
    rebuilt = GraspableSpace.from_arrays(arrays)
    np.testing.assert_array_equal(rebuilt.score_samples(x), space.score_samples(x))
    assert rebuilt.threshold_ == space.threshold_
    assert rebuilt.feature_names_ == ("a", "b", "c")
    np.testing.assert_array_equal(rebuilt.bic_paper_, space.bic_paper_)
    assert rebuilt.n_components_by_criterion_ == space.n_components_by_criterion_
    with pytest.raises(FileFormatError, match="gmm"):
        GraspableSpace.from_arrays({"threshold": 1.0})


def test_the_bic_sweep_tries_no_more_gaussians_than_samples():
    """Eight samples and the default sweep (up to 30): K runs 1..8, as the sweep of (1, 8) does."""
    x = np.random.default_rng(5).normal(size=(8, 2))
    default = GraspableSpace(scaling="none").fit(x)
    explicit = GraspableSpace(component_range=(1, 8), scaling="none").fit(x)
    np.testing.assert_array_equal(default.bic_paper_, explicit.bic_paper_)
    assert len(default.bic_paper_) == 8
    with pytest.raises(InvalidParameterError, match=r"'component_range\[0\]'"):
        GraspableSpace(component_range=(9, 12)).fit(x)


def test_space_parameter_errors():
    x = np.random.default_rng(13).normal(size=(50, 2))
    with pytest.raises(InvalidParameterError, match="'criterion'"):
        GraspableSpace(criterion="aic").fit(x)
    with pytest.raises(InvalidParameterError, match="'n_components'"):
        GraspableSpace(n_components="many").fit(x)
    with pytest.raises(InvalidParameterError, match=r"'component_range\[1\]'"):
        GraspableSpace(component_range=(3, 2)).fit(x)
    with pytest.raises(InvalidParameterError, match="not fitted"):
        GraspableSpace().score_samples(x)


# ---------------------------------------------------------------------------------------------- rotations
def test_gram_schmidt_matches_qr_and_keeps_o1():
    rng = np.random.default_rng(14)
    o1, o2 = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    rotation = orthonormal_rotation(o1, o2)
    q, r = np.linalg.qr(np.stack([o1, o2], axis=2))
    q = q * np.sign(np.diagonal(r, axis1=1, axis2=2))[:, None, :]
    np.testing.assert_allclose(rotation[:, :, :2], q, atol=1e-12)
    np.testing.assert_allclose(rotation[:, :, 2], np.cross(q[:, :, 0], q[:, :, 1]), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rotation), 1.0)


def test_tangent_direction_is_a_tangent_ascent_direction():
    rng = np.random.default_rng(15)
    rotation = orthonormal_rotation(rng.normal(size=(30, 3)), rng.normal(size=(30, 3)))
    displacement = rng.normal(size=(30, 8))
    projected = _tangent_direction(rotation, displacement)
    o1, o2 = rotation[:, :, 0], rotation[:, :, 1]
    d1, d2 = projected[:, 0:3], projected[:, 3:6]
    # the derivative of o1.o1, o2.o2 and o1.o2 along the direction vanishes
    np.testing.assert_allclose(np.sum(o1 * d1, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(o2 * d2, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(o1 * d2 + o2 * d1, axis=1), 0.0, atol=1e-12)
    # it is the orthogonal projection: the removed part is orthogonal to the tangent part
    removed = displacement - projected
    np.testing.assert_allclose(np.sum(removed[:, :6] * projected[:, :6], axis=1), 0.0, atol=1e-12)
    np.testing.assert_array_equal(projected[:, 6:], displacement[:, 6:])


# ---------------------------------------------------------------------------------------------- synthesis
def assert_rotations(rotation: np.ndarray) -> None:
    identity = np.broadcast_to(np.eye(3), rotation.shape)
    np.testing.assert_allclose(rotation.transpose(0, 2, 1) @ rotation, identity, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rotation), 1.0, atol=1e-12)


def test_synthesis_reaches_the_threshold_from_far_starts(synergy_model, far_starts):
    result = synergy_model.synthesize(*far_starts)
    assert isinstance(result, SynthesisResult)
    assert result.reached.all()
    assert np.all(result.log_likelihood >= synergy_model.space_.threshold_)
    distance = np.linalg.norm(far_starts[0], axis=1)
    assert np.all(result.fallback_iterations[distance > 0.3] > 0)  # the fallback carried the far trials in
    assert_rotations(result.rotation)
    np.testing.assert_allclose(result.joints, synergy_model.synergies_.inverse_transform(result.synergies))
    np.testing.assert_allclose(
        result.log_likelihood,
        synergy_model.score_samples(result.position, result.rotation, result.joints),
        rtol=1e-9,
    )


def test_without_fallback_far_starts_still_use_log_gradient(synergy_model, far_starts):
    result = synergy_model.synthesize(*far_starts, options=SynthesisOptions(AscentOptions(min_gradient_ratio=0.0)))
    assert np.all(result.fallback_iterations == 0)
    assert result.reached.all()  # the log-likelihood gradient does not vanish far away


def test_batched_synthesis_equals_looped(synergy_model, far_starts):
    position, rotation = far_starts[0][:8], far_starts[1][:8]
    batched = synergy_model.synthesize(position, rotation)
    for i in range(8):
        single = synergy_model.synthesize(position[i : i + 1], rotation[i : i + 1])
        np.testing.assert_allclose(single.features[0], batched.features[i], rtol=1e-10, atol=1e-12)
        assert single.iterations[0] == batched.iterations[i]
        assert single.fallback_iterations[0] == batched.fallback_iterations[i]


def test_path_starts_at_the_start_ends_at_the_result_and_ascends(synergy_model, far_starts):
    position, rotation = far_starts[0][:10], far_starts[1][:10]
    result = synergy_model.synthesize(position, rotation, record_path=True)
    path = result.path
    assert path.shape == (10, result.iterations.max() + 1, 11)
    np.testing.assert_allclose(path[:, 0, 6:9], position)
    np.testing.assert_allclose(path[:, 0, 0:3], rotation[:, :, 0], atol=1e-12)
    np.testing.assert_allclose(path[:, -1], result.features)
    np.testing.assert_allclose(result.path_position, path[:, :, 6:9])
    scores = synergy_model.space_.score_samples(path.reshape(-1, 11)).reshape(path.shape[:2])
    assert np.all(np.diff(scores, axis=1) >= -1e-9)  # every accepted step raises ln p


def test_start_inside_the_graspable_space_takes_no_step(synergy_model, grasps):
    position, rotation, joints = grasps
    synergies = synergy_model.synergies_.transform(joints[:20])
    inside = synergy_model.space_.is_graspable(synergy_model.features(position[:20], rotation[:20], joints[:20]))
    result = synergy_model.synthesize(position[:20], rotation[:20], init_synergies=synergies)
    np.testing.assert_array_equal(result.iterations[inside], 0)
    np.testing.assert_allclose(result.position[inside], position[:20][inside])


def test_position_log_likelihood_is_the_position_marginal(synergy_model):
    space = synergy_model.space_
    points = np.array([[0.15, 0.0, 0.02], [0.0, -0.15, -0.03], [0.3, 0.3, 0.3]])
    scale, offset = space.feature_scale_[6:9], space.feature_offset_[6:9]
    expected = sum(
        w * multivariate_normal(m[6:9], c[6:9, 6:9]).pdf((points - offset) / scale)
        for w, m, c in zip(space.weights_, space.means_, space.covariances_)
    )
    np.testing.assert_allclose(np.exp(synergy_model.position_log_likelihood(points)), expected, rtol=1e-10)


def test_synergy_model_arrays_round_trip(synergy_model, far_starts):
    arrays = synergy_model.to_arrays()
    assert str(arrays["method"]) == "synergy"
    assert set(arrays) >= {"pca", "gmm", "threshold", "feature_offset", "feature_scale", "feature_names"}
    assert list(arrays["feature_names"][:3]) == ["o1_x", "o1_y", "o1_z"]
    rebuilt = model_from_arrays(arrays)
    assert isinstance(rebuilt, SynergyGraspModel)
    a = synergy_model.synthesize(*far_starts)
    b = rebuilt.synthesize(*far_starts)
    np.testing.assert_array_equal(a.features, b.features)


# ---------------------------------------------------------------------------------------------- GMR baseline
def test_gmr_of_a_single_gaussian_is_the_analytic_conditional_mean():
    rng = np.random.default_rng(16)
    factor = rng.normal(size=(5, 5))
    covariance = factor @ factor.T + 0.5 * np.eye(5)
    mean = rng.normal(size=5)
    density = GaussianMixtureDensity(np.ones(1), mean[None], covariance[None])
    regression = GaussianMixtureRegression(density, np.array([0, 1, 2]), np.array([3, 4]))
    x = rng.normal(size=(7, 3))
    precision = np.linalg.inv(covariance)  # conditional mean from the precision blocks: mu_y - P_yy^-1 P_yx (x - mu_x)
    expected = mean[3:] - np.linalg.solve(precision[3:, 3:], precision[3:, :3] @ (x - mean[:3]).T).T
    np.testing.assert_allclose(regression.predict(x), expected, rtol=1e-10)


def test_gmr_near_one_of_two_separated_components_follows_it():
    covariance = np.array([[1.0, 0.8], [0.8, 1.0]])
    density = GaussianMixtureDensity([0.5, 0.5], [[0.0, 0.0], [50.0, -20.0]], np.stack([covariance, covariance]))
    regression = GaussianMixtureRegression(density, np.array([0]), np.array([1]))
    np.testing.assert_allclose(regression.predict(np.array([[1.0], [49.0]]))[:, 0], [0.8, -20.8], rtol=1e-9)


def test_projection_onto_the_nearest_component_in_mahalanobis_metric():
    rng = np.random.default_rng(17)
    density = random_mixture(rng, n_components=4, n_features=3)
    regression = GaussianMixtureRegression(density, np.array([0, 1]), np.array([2]))
    x = 6.0 * rng.normal(size=(40, 2))
    distances = np.stack(
        [
            np.einsum("nd,de,ne->n", x - m[:2], np.linalg.inv(c[:2, :2]), x - m[:2])
            for m, c in zip(density.means, density.covariances)
        ],
        axis=1,
    )
    nearest = distances.argmin(axis=1)
    at_centre, chosen = regression.project(x, radius=0.0)
    np.testing.assert_array_equal(chosen, nearest)
    np.testing.assert_allclose(at_centre, density.means[nearest, :2])
    on_ellipsoid, _ = regression.project(x, radius=1.5)
    d_new = np.einsum(
        "nd,nde,ne->n",
        on_ellipsoid - density.means[nearest, :2],
        np.linalg.inv(density.covariances[nearest][:, :2, :2]),
        on_ellipsoid - density.means[nearest, :2],
    )
    np.testing.assert_allclose(np.sqrt(d_new), np.minimum(np.sqrt(distances[np.arange(40), nearest]), 1.5))


def test_gmr_model_synthesis(gmr_model, far_starts):
    result = gmr_model.synthesize(*far_starts, record_path=True)
    assert result.synergies is None
    np.testing.assert_array_equal(result.iterations, 1)
    assert result.reached.all()
    assert_rotations(result.rotation)
    # radius 0: the final position is a component centre's position
    centres = gmr_model.component_positions()
    to_nearest_centre = np.linalg.norm(result.position[:, None] - centres[None], axis=2).min(axis=1)
    np.testing.assert_allclose(to_nearest_centre, 0.0, atol=1e-12)
    # the joints are the regression at the final pose
    features = pose_features(result.position, result.rotation)
    space = gmr_model.space_
    expected = gmr_model.regression_.predict(space.to_model(np.concatenate([features, result.joints], axis=1))[:, :9])
    np.testing.assert_allclose(space.to_model(result.features)[:, 9:], expected, atol=1e-12)
    assert result.path.shape == (60, 2, 13)
    rebuilt = model_from_arrays(gmr_model.to_arrays())
    assert isinstance(rebuilt, GMRGraspModel)
    np.testing.assert_array_equal(rebuilt.synthesize(*far_starts).joints, result.joints)


def test_model_from_arrays_rejects_unknown_method(synergy_model):
    arrays = dict(synergy_model.to_arrays(), method=np.str_("magic"))
    with pytest.raises(FileFormatError, match="magic"):
        model_from_arrays(arrays)


# ---------------------------------------------------------------------------------------------- protocol
def test_toy_grasp_set_faces_the_cylinder_from_its_standoff():
    position, rotation, joints = toy_grasp_set(500, n_joints=6, random_state=3)
    assert position.shape == (500, 3) and joints.shape == (500, 6)
    assert_rotations(rotation)
    palm = position + rotation @ TOY_PALM_OFFSET
    approach = rotation @ TOY_APPROACH_AXIS
    radial = np.linalg.norm(palm[:, :2], axis=1)
    side = radial > TOY_CYLINDER_RADIUS
    # side grasps: palm a few centimetres off the surface, facing the axis; top grasps: above the top, facing down
    assert np.all(np.abs(radial[side] - TOY_CYLINDER_RADIUS - 0.025) < 0.02)
    inward = -palm[side, :2] / radial[side, None]
    assert np.all(np.sum(approach[side, :2] * inward, axis=1) > 0.8)
    assert np.all(palm[~side, 2] > 0.12) and np.all(approach[~side, 2] < -0.8)


def test_initial_poses_face_the_centre_from_inside_the_ball():
    centre = np.array([0.1, -0.2, 0.3])
    axis = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    offset = np.array([0.01, 0.02, 0.06])
    position, rotation = initial_poses(4000, axis, offset, radius=0.4, center=centre, random_state=0)
    assert_rotations(rotation)
    palm = position + rotation @ offset
    to_centre = centre - palm
    distance = np.linalg.norm(to_centre, axis=1)
    assert distance.max() <= 0.4
    np.testing.assert_allclose(rotation @ axis, to_centre / distance[:, None], atol=1e-12)
    # uniform in the ball: a fraction (1/2)^3 lies within half the radius (binomial sd about 0.005)
    assert abs(np.mean(distance < 0.2) - 0.125) < 0.02
    # the roll is random: the hand's x axis, seen about the approach direction, takes every angle
    assert np.abs(rotation[:, :, 0].mean(axis=0)).max() < 0.05


def test_metrics_against_hand_computation():
    init = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    final = init + np.array([[0.0, 0.0, 0.3], [0.0, 0.4, 0.0], [0.5, 0.0, 0.0]])
    eye = np.broadcast_to(np.eye(3), (3, 3, 3))
    result = SynthesisResult(
        position=final,
        rotation=eye,
        joints=np.array([[0.1, 0.2], [0.5, 0.5], [0.1, 1.5]]),
        synergies=None,
        log_likelihood=np.zeros(3),
        reached=np.array([True, True, False]),
        iterations=np.array([3, 5, 10]),
        fallback_iterations=np.zeros(3, dtype=int),
        init_position=init,
        init_rotation=eye,
        features=np.zeros((3, 11)),
        feature_names=(),
    )
    centres = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.5]])
    metrics = synthesis_metrics(result, centres, lower=np.zeros(2), upper=np.ones(2))
    assert metrics.trials == 3 and metrics.reached == 2
    assert (metrics.iterations_min, metrics.iterations_max) == (3, 10)
    assert metrics.iterations_mean == pytest.approx(6.0)
    assert metrics.kinematically_feasible == 2
    assert metrics.distance_init_final_m_mean == pytest.approx(0.4)
    assert metrics.distance_init_final_m_std == pytest.approx(np.std([0.3, 0.4, 0.5]))
    nearest = [1.0, 0.5, np.sqrt(4.0 + 1.0)]
    assert metrics.distance_init_nearest_center_m_mean == pytest.approx(np.mean(nearest))
    assert metrics.distance_init_nearest_center_m_std == pytest.approx(np.std(nearest))
    assert list(metrics.as_dict())[0] == "trials"
    np.testing.assert_array_equal(joints_within_limits(result.joints, np.zeros(2), np.ones(2)), [True, True, False])


def test_synthesis_input_errors(synergy_model, far_starts):
    with pytest.raises(InvalidParameterError, match="'init_synergies'"):
        synergy_model.synthesize(*far_starts, init_synergies=np.zeros((3, 2)))
    with pytest.raises(InvalidParameterError, match="'rotation'"):
        synergy_model.synthesize(far_starts[0], far_starts[1][:5])
    with pytest.raises(InvalidParameterError, match="'step'"):
        AscentOptions(step=0.0)
    with pytest.raises(InvalidParameterError, match="not fitted"):
        SynergyGraspModel().synthesize(*far_starts)
