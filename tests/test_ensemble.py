"""The fitnet-like networks: scaling, division, Jacobians, Nguyen-Widrow, Levenberg-Marquardt, the ensemble."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.neural_network import MLPRegressor

from synergrasp.ensemble import (Architecture, EnsembleRegressor, LMSettings, MinMaxScaling, damped_step, divide_rand,
                                 forward, jacobian, nguyen_widrow, train_lm)
from synergrasp.ensemble.network import NGUYEN_WIDROW_FACTOR
from synergrasp.errors import InvalidParameterError

ACTIVE = {"tansig": 2.0, "logsig": 4.0}  # half-width of each transfer function's active input range
OUT_RANGE = {"tansig": (-1.0, 1.0), "logsig": (0.0, 1.0)}


def _smooth_data(n: int, rng: np.random.Generator, noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    X = rng.uniform(-1.0, 1.0, (n, 2))
    Y = np.column_stack([np.sin(2 * X[:, 0]) * np.cos(X[:, 1]), X[:, 0] * X[:, 1]])
    return X, Y + noise * rng.standard_normal(Y.shape)


def test_mapminmax_round_trip_and_constant_rows():
    rng = np.random.default_rng(0)
    data = np.column_stack([rng.normal(3.0, 2.0, 20), np.full(20, 0.7), rng.uniform(-5, 1, 20)])
    scaling = MinMaxScaling.fit(data)
    assert scaling.kept.tolist() == [True, False, True]
    scaled = scaling.transform(data)
    assert scaled.shape == (20, 2)
    np.testing.assert_allclose(scaled.min(axis=0), -1.0)
    np.testing.assert_allclose(scaled.max(axis=0), 1.0)
    np.testing.assert_allclose(scaling.inverse_transform(scaled), data, atol=1e-12)
    rebuilt = MinMaxScaling.from_arrays(scaling.to_arrays())
    np.testing.assert_array_equal(rebuilt.transform(data), scaled)


def test_divide_rand_partitions_with_matlab_rounding():
    train, validation, test = divide_rand(41, (0.7, 0.15, 0.15), np.random.default_rng(1))
    assert (len(train), len(validation), len(test)) == (41 - 2 * round(0.15 * 41), round(0.15 * 41), round(0.15 * 41))
    np.testing.assert_array_equal(np.sort(np.concatenate([train, validation, test])), np.arange(41))


@pytest.mark.parametrize("activation", ["tansig", "logsig"])
def test_jacobian_matches_finite_differences(activation):
    rng = np.random.default_rng(2)
    architecture = Architecture((3, 5, 4, 2), activation)
    params = rng.normal(0, 0.8, (2, architecture.n_parameters))
    x = rng.uniform(-1, 1, (2, 6, 3))
    y, J = jacobian(architecture, params, x)
    np.testing.assert_allclose(y, forward(architecture, params, x), atol=1e-14)
    step = 1e-6
    numeric = np.empty_like(J)
    for k in range(architecture.n_parameters):
        delta = np.zeros(architecture.n_parameters)
        delta[k] = step
        numeric[..., k] = (forward(architecture, params + delta, x)
                           - forward(architecture, params - delta, x)) / (2 * step)
    np.testing.assert_allclose(J, numeric, atol=1e-8)


def test_forward_matches_scikit_learn_mlp():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (15, 4))
    mlp = MLPRegressor(hidden_layer_sizes=(10, 10), activation="tanh", solver="lbfgs", max_iter=1)
    mlp.fit(X, rng.normal(size=(15, 3)))
    architecture = Architecture((4, 10, 10, 3), "tansig")
    params = architecture.pack([(W.T[None], b[None]) for W, b in zip(mlp.coefs_, mlp.intercepts_)])
    np.testing.assert_allclose(forward(architecture, params, X[None])[0], mlp.predict(X), atol=1e-12)


@pytest.mark.parametrize("activation", ["tansig", "logsig"])
def test_nguyen_widrow_initialization(activation):
    architecture = Architecture((4, 10, 10, 3), activation)
    initial = np.array([nguyen_widrow(architecture, np.random.default_rng(seed)) for seed in range(300)])
    layers = architecture.unpack(initial)
    in_low, in_high = (-1.0, 1.0)
    for k, (W, b) in enumerate(layers[:-1]):
        s, r = W.shape[1:]
        # express the layer for inputs in [-1, 1]: x = (u + 1)(in_high - in_low)/2 + in_low
        half = (in_high - in_low) / 2
        W_unit = W * half
        b_unit = b + np.einsum("nsr,r->ns", W, np.full(r, in_low + half))
        magnitude = NGUYEN_WIDROW_FACTOR * s ** (1.0 / r) * ACTIVE[activation]
        np.testing.assert_allclose(np.linalg.norm(W_unit, axis=2), magnitude)
        np.testing.assert_allclose(b_unit, magnitude * np.linspace(-1, 1, s) * np.sign(W_unit[:, :, 0]), atol=1e-12)
        directions = W_unit / magnitude  # isotropic unit rows: mean 0, covariance I / r
        assert np.abs(directions.mean(axis=(0, 1))).max() < 0.05
        np.testing.assert_allclose(np.einsum("nsi,nsj->ij", directions, directions) / (len(W) * s), np.eye(r) / r,
                                   atol=0.03)
        in_low, in_high = OUT_RANGE[activation]
    W, b = layers[-1]
    assert W.min() >= -1 and W.max() <= 1 and b.min() >= -1 and b.max() <= 1
    assert abs(W.mean()) < 0.05 and abs(W.var() - 1 / 3) < 0.03  # uniform on [-1, 1]


@pytest.mark.parametrize("shape", [(3, 4, 7), (3, 9, 5)])  # fewer and more residuals than parameters
def test_damped_step_is_the_closed_form(shape):
    rng = np.random.default_rng(4)
    J, e, mu = rng.normal(size=shape), rng.normal(size=shape[:2]), np.array([1e-3, 0.5, 20.0])
    expected = [np.linalg.solve(J[b].T @ J[b] + mu[b] * np.eye(shape[2]), J[b].T @ e[b]) for b in range(3)]
    np.testing.assert_allclose(damped_step(J, e, mu), expected, rtol=1e-9, atol=1e-12)


def test_lm_step_on_a_linear_model():
    """A network without hidden layers is y = W x + b: one LM epoch is the closed-form damped step."""
    rng = np.random.default_rng(5)
    architecture = Architecture((3, 2))
    x, t = rng.uniform(-1, 1, (1, 12, 3)), rng.normal(size=(1, 12, 2))
    params = rng.normal(size=(1, architecture.n_parameters))
    scale = np.array([1.0, 1.0])
    settings = LMSettings(epochs=1)
    result = train_lm(architecture, params, x, t, x[:, :0], t[:, :0], scale, settings)
    # J of y_k(n) with respect to (W row-major, b): [delta_ko x_n, delta_ko]
    J = np.concatenate([np.einsum("ko,ni->nkoi", np.eye(2), x[0]).reshape(12, 2, 6),
                        np.broadcast_to(np.eye(2), (12, 2, 2))], axis=2).reshape(24, 8)
    e = (t - forward(architecture, params, x))[0].reshape(24)
    expected = params[0] + np.linalg.solve(J.T @ J + settings.mu * np.eye(8), J.T @ e)
    np.testing.assert_allclose(result.params[0], expected, rtol=1e-10)
    # and with more epochs LM converges to the least-squares solution
    many = train_lm(architecture, params, x, t, x[:, :0], t[:, :0], scale, LMSettings(epochs=50))
    W, b = architecture.unpack(many.params)[0]
    design = np.column_stack([x[0], np.ones(12)])
    solution = np.linalg.lstsq(design, t[0], rcond=None)[0]
    np.testing.assert_allclose(np.column_stack([W[0], b[0]]), solution.T, atol=1e-8)


def test_batched_training_equals_looped_training():
    X, Y = _smooth_data(40, np.random.default_rng(6), noise=0.02)
    batched = EnsembleRegressor(n_networks=6, hidden=(6, 5), random_state=3).fit(X, Y)
    looped = EnsembleRegressor(n_networks=6, hidden=(6, 5), random_state=3, batched=False).fit(X, Y)
    np.testing.assert_array_equal(batched.epochs_, looped.epochs_)
    np.testing.assert_array_equal(batched.division_, looped.division_)
    np.testing.assert_allclose(batched.params_, looped.params_, rtol=1e-8, atol=1e-10)
    fewer = EnsembleRegressor(n_networks=2, hidden=(6, 5), random_state=3).fit(X, Y)
    np.testing.assert_allclose(fewer.params_, batched.params_[:2], rtol=1e-8, atol=1e-10)  # network i is network i


@pytest.mark.parametrize("activation", ["tansig", "logsig"])
def test_network_fits_a_smooth_function(activation):
    rng = np.random.default_rng(7)
    X, Y = _smooth_data(120, rng)
    model = EnsembleRegressor(n_networks=3, activation=activation, random_state=1).fit(X, Y)
    X_new, Y_new = _smooth_data(200, rng)
    relative = model.mse_networks(X_new, Y_new) / Y_new.var()
    assert relative.min() < 1e-3 and relative.max() < 0.05  # early stopping on 18 validation rows may stop early
    assert set(model.stop_reason_.tolist()) <= {0, 2, 3}  # epochs, min_grad or validation; never mu_max


def test_ensemble_mse_is_the_mean_mse_minus_the_spread():
    """Averaging: mean_i MSE_i = MSE(average) + mean variance of the networks (so MSE(average) <= mean MSE_i)."""
    rng = np.random.default_rng(8)
    X, Y = _smooth_data(30, rng, noise=0.1)
    model = EnsembleRegressor(n_networks=12, random_state=0).fit(X, Y)
    X_new, Y_new = _smooth_data(50, rng, noise=0.1)
    individual = model.mse_networks(X_new, Y_new)
    spread = model.predict_networks(X_new).var(axis=0).mean()
    np.testing.assert_allclose(individual.mean(), model.mse(X_new, Y_new) + spread, rtol=1e-10)
    assert model.mse(X_new, Y_new) <= individual.mean()
    np.testing.assert_allclose(model.predict(X_new), model.predict_networks(X_new).mean(axis=0))


def test_serialization_round_trip_and_errors():
    X, Y = _smooth_data(30, np.random.default_rng(9))
    model = EnsembleRegressor(n_networks=3, random_state=2).fit(X, Y[:, 0])
    rebuilt = EnsembleRegressor.from_arrays(model.to_arrays(), "tansig", 2)
    np.testing.assert_array_equal(rebuilt.predict(X), model.predict(X))
    assert model.predict(X).shape == (30, 1)
    with pytest.raises(InvalidParameterError, match="not fitted"):
        EnsembleRegressor().predict(X)
    with pytest.raises(InvalidParameterError, match="'activation'"):
        EnsembleRegressor(activation="relu").fit(X, Y)
    with pytest.raises(InvalidParameterError, match="mu_dec"):
        LMSettings(mu_dec=2.0)
    arrays = model.to_arrays()
    for division in (arrays["division"] * 1e300, arrays["division"] + 3, arrays["division"][:2]):
        # a float (whose cast to an integer is undefined), a label no role has, a row short
        with pytest.raises(InvalidParameterError, match="'division' array"):
            EnsembleRegressor.from_arrays({**arrays, "division": division}, "tansig", 2)
