"""The ensemble of fitnet-like networks (paper 1, section 3): a scikit-learn-style regressor averaging N networks.

Each network ``i`` draws its own data division (dividerand) and Nguyen-Widrow initial weights from the random
stream ``SeedSequence(random_state, spawn_key=(i,))``, so network ``i`` is the same whatever ``n_networks`` is and
whether the networks train batched (all at once) or one at a time.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from synergrasp._validation import as_batch, check_choice, check_int
from synergrasp.ensemble.division import DIVISION, check_ratios, divide_rand
from synergrasp.ensemble.levenberg_marquardt import LMResult, LMSettings, train_lm
from synergrasp.ensemble.network import ACTIVATIONS, Architecture, forward, nguyen_widrow
from synergrasp.ensemble.scaling import MinMaxScaling
from synergrasp.errors import InvalidParameterError

TRAIN, VALIDATION, TEST = 0, 1, 2
"""Row labels of ``EnsembleRegressor.division_``."""

_RESULT_FIELDS = ("epochs", "best_epoch", "stop_reason", "train_mse", "validation_mse")


def network_rng(random_state: int, index: int) -> np.random.Generator:
    """The random stream of network ``index`` of an ensemble seeded with ``random_state``."""
    return np.random.default_rng(np.random.SeedSequence(random_state, spawn_key=(index,)))


class EnsembleRegressor(RegressorMixin, BaseEstimator):
    """An average of ``n_networks`` feedforward networks trained like MATLAB's ``fitnet`` + ``trainlm``.

    Parameters:
        n_networks: networks in the ensemble (paper 1: 50).
        hidden: neurons of each hidden layer (paper 1: two layers of 10).
        activation: hidden transfer function, "tansig" (fitnet's default) or "logsig".
        random_state: seed of every network's division and initialization (int >= 0).
        training: Levenberg-Marquardt parameters (:class:`LMSettings`, MATLAB's defaults).
        division: train / validation / test ratios of dividerand, drawn per network.
        batched: train all networks together (True) or one at a time with the same code (the reference path).

    Attributes:
        input_scaling_, output_scaling_: :class:`MinMaxScaling` (removeconstantrows + mapminmax), fitted on all rows.
        architecture_: the :class:`Architecture` (kept inputs -> hidden -> kept outputs).
        params_: (n_networks, n_parameters) trained weights and biases (network units).
        division_: (n_networks, n_samples) int, each row's role per network: TRAIN, VALIDATION or TEST.
        epochs_, best_epoch_, stop_reason_: (n_networks,) int (stop reasons: ``STOP_REASONS``).
        train_mse_, validation_mse_: (n_networks,) [output units^2].
    """

    def __init__(self, n_networks: int = 50, hidden: Sequence[int] = (10, 10), activation: str = "tansig",
                 random_state: int = 0, training: LMSettings = LMSettings(), division: Sequence[float] = DIVISION,
                 batched: bool = True):
        self.n_networks = n_networks
        self.hidden = hidden
        self.activation = activation
        self.random_state = random_state
        self.training = training
        self.division = division
        self.batched = batched

    def fit(self, X: np.ndarray, y: np.ndarray) -> EnsembleRegressor:
        """Train on inputs ``X`` (n_samples, n_inputs) and targets ``y`` (n_samples, n_outputs) or (n_samples,)."""
        n_networks = check_int("n_networks", self.n_networks, minimum=1)
        seed = check_int("random_state", self.random_state, minimum=0)
        check_choice("activation", self.activation, ACTIVATIONS)
        if not isinstance(self.training, LMSettings):
            raise InvalidParameterError(f"The 'training' parameter must be an LMSettings. "
                                        f"Got {type(self.training).__name__} instead.")
        ratios = check_ratios(self.division)
        X, Y = _check_data(X, y)
        self.input_scaling_ = MinMaxScaling.fit(X)
        self.output_scaling_ = MinMaxScaling.fit(Y)
        if self.input_scaling_.n_kept == 0:
            raise InvalidParameterError("The 'X' parameter must have at least one non-constant column. Got only "
                                        "constant columns instead.")
        architecture = Architecture.from_hidden(self.input_scaling_.n_kept, tuple(self.hidden),
                                                max(self.output_scaling_.n_kept, 1), self.activation)
        x, t = self.input_scaling_.transform(X), self.output_scaling_.transform(Y)
        if self.output_scaling_.n_kept == 0:  # constant targets: a network of one dummy output, predictions constant
            t = np.zeros((len(Y), 1))
        division = np.empty((n_networks, len(X)), dtype=np.int64)
        params = np.empty((n_networks, architecture.n_parameters))
        for i in range(n_networks):  # the random draws only: n_networks small draws, before any training
            rng = network_rng(seed, i)
            for label, rows in zip((TRAIN, VALIDATION, TEST), divide_rand(len(X), ratios, rng)):
                division[i, rows] = label
            params[i] = nguyen_widrow(architecture, rng)
        scale = self.output_scaling_.half_range if self.output_scaling_.n_kept else np.ones(1)
        order = np.argsort(division, axis=1, kind="stable")  # each network's training rows, then validation rows
        n_train, n_validation = (int(np.count_nonzero(division[0] == label)) for label in (TRAIN, VALIDATION))
        train_rows, validation_rows = order[:, :n_train], order[:, n_train:n_train + n_validation]
        data = (x[train_rows], t[train_rows], x[validation_rows], t[validation_rows])
        if self.batched:
            result = train_lm(architecture, params, *data, scale, self.training)
        else:
            results = [train_lm(architecture, params[i:i + 1], *(d[i:i + 1] for d in data), scale, self.training)
                       for i in range(n_networks)]
            result = LMResult(*(np.concatenate([getattr(r, f) for r in results])
                                for f in LMResult.__dataclass_fields__))
        self.architecture_ = architecture
        self.params_ = result.params
        self.division_ = division
        for name in _RESULT_FIELDS:
            setattr(self, name + "_", getattr(result, name))
        return self

    def predict_networks(self, X: np.ndarray) -> np.ndarray:
        """Every network's predictions (n_networks, n_samples, n_outputs) for ``X`` (n_samples, n_inputs)."""
        self._check_fitted()
        X, _ = as_batch("X", X, (self.input_scaling_.n_columns,))
        x = np.broadcast_to(self.input_scaling_.transform(X), (len(self.params_), len(X), self.input_scaling_.n_kept))
        scaled = forward(self.architecture_, self.params_, x)
        if self.output_scaling_.n_kept == 0:
            scaled = scaled[..., :0]
        return self.output_scaling_.inverse_transform(scaled)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The ensemble's prediction (n_samples, n_outputs): the average of the networks' outputs."""
        return self.predict_networks(X).mean(axis=0)

    def mse_networks(self, X: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(n_networks,) each network's mean squared error on ``X``, ``y`` (over rows and outputs)."""
        X, Y = _check_data(X, y)
        return np.mean((self.predict_networks(X) - Y) ** 2, axis=(1, 2))

    def mse(self, X: np.ndarray, y: np.ndarray) -> float:
        """The ensemble's (averaged prediction's) mean squared error on ``X``, ``y``."""
        X, Y = _check_data(X, y)
        return float(np.mean((self.predict(X) - Y) ** 2))

    # ------------------------------------------------------------------------------------------ serialization
    def to_arrays(self) -> dict[str, np.ndarray]:
        """The fitted state as plain arrays (model file)."""
        self._check_fitted()
        arrays = {"sizes": np.array(self.architecture_.sizes), "params": self.params_, "division": self.division_,
                  **{f"input_{k}": v for k, v in self.input_scaling_.to_arrays().items()},
                  **{f"output_{k}": v for k, v in self.output_scaling_.to_arrays().items()}}
        arrays.update({name: getattr(self, name + "_") for name in _RESULT_FIELDS})
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict, activation: str, random_state: int, training: LMSettings = LMSettings(),
                    division: Sequence[float] = DIVISION) -> EnsembleRegressor:
        """Rebuild a fitted ensemble from :meth:`to_arrays` (shapes checked)."""
        sizes = tuple(int(s) for s in np.asarray(arrays["sizes"]).ravel())
        params = np.asarray(arrays["params"], dtype=np.float64)
        architecture = Architecture(sizes, activation)
        if params.ndim != 2 or params.shape[1] != architecture.n_parameters or not np.all(np.isfinite(params)):
            raise InvalidParameterError(f"The 'params' array must be finite of shape (n_networks, "
                                        f"{architecture.n_parameters}). Got shape {params.shape} instead.")
        model = cls(len(params), sizes[1:-1], activation, random_state, training, division)
        model.architecture_ = architecture
        model.params_ = params
        model.input_scaling_ = MinMaxScaling.from_arrays({k: arrays[f"input_{k}"] for k in ("kept", "minimum",
                                                                                              "maximum")})
        model.output_scaling_ = MinMaxScaling.from_arrays({k: arrays[f"output_{k}"] for k in ("kept", "minimum",
                                                                                                "maximum")})
        if model.input_scaling_.n_kept != sizes[0] or max(model.output_scaling_.n_kept, 1) != sizes[-1]:
            raise InvalidParameterError(f"The scalings keep {model.input_scaling_.n_kept} inputs and "
                                        f"{model.output_scaling_.n_kept} outputs, but the layer sizes are {sizes}.")
        division = np.asarray(arrays["division"])
        if (division.dtype.kind not in "iu" or division.ndim != 2 or len(division) != len(params)
                or not np.isin(division, (TRAIN, VALIDATION, TEST)).all()):
            raise InvalidParameterError(f"The 'division' array must hold a row of labels {TRAIN}, {VALIDATION} or "
                                        f"{TEST} (integers) per network. Got dtype {division.dtype}, shape "
                                        f"{division.shape} instead.")
        model.division_ = division.astype(np.int64)
        for name in _RESULT_FIELDS:
            value = np.asarray(arrays[name])
            if value.shape != (len(params),):
                raise InvalidParameterError(f"The {name!r} array must have shape ({len(params)},). "
                                            f"Got {value.shape} instead.")
            setattr(model, name + "_", value)
        return model

    def _check_fitted(self) -> None:
        if not hasattr(self, "params_"):
            raise InvalidParameterError("This EnsembleRegressor is not fitted yet; call fit(X, y) first.")


def _check_data(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if np.ndim(X) != 2:
        raise InvalidParameterError(f"The 'X' parameter must be an array of shape (n_samples, n_inputs). "
                                    f"Got shape {np.shape(X)} instead.")
    X, _ = as_batch("X", X, (np.shape(X)[1],))
    Y = np.asarray(y, dtype=np.float64)
    Y = Y[:, None] if Y.ndim == 1 else Y
    if Y.ndim != 2 or len(Y) != len(X):
        raise InvalidParameterError(f"The 'y' parameter must be an array of shape ({len(X)}, n_outputs). "
                                    f"Got shape {np.shape(y)} instead.")
    Y, _ = as_batch("y", Y, (Y.shape[1],))
    return X, Y
