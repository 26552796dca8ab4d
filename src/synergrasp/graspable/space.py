"""The graspable space (paper 2, section III): a GMM density over grasp features, K chosen by BIC, and a threshold.

The model works in scaled coordinates ``x_model = (x - feature_offset_) / feature_scale_``; the mixture, its
log-likelihoods and ``threshold_`` all live there. A grasp ``x`` is *graspable* when
``ln p(x_model) >= threshold_``, the threshold being the training log-likelihood at the 1 % quantile.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.mixture import GaussianMixture

from synergrasp._validation import as_batch, check_choice, check_int, check_positive
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.graspable.mixture import GaussianMixtureDensity, paper_bic
from synergrasp.parallel import run_tasks
from synergrasp.progress import ProgressCallback

CRITERIA = ("standard", "paper")
SEARCHES = ("grid", "coarse-to-fine")
SCALINGS = ("standard", "none")
GMM_ARRAY_NAMES = ("weights", "means", "covariances")


def _fit_mixture(shared: tuple[np.ndarray, dict], count: int) -> tuple[GaussianMixture, float, float]:
    """A full-covariance mixture of ``count`` Gaussians fitted to ``model_x`` with ``options`` (``shared``), and its
    standard and paper BIC. One BLAS/OpenMP thread, so that the fit is the same in any process."""
    from threadpoolctl import threadpool_limits

    model_x, options = shared
    with threadpool_limits(1):
        mixture = GaussianMixture(n_components=count, **options).fit(model_x)
        log_likelihood = float(mixture.score(model_x)) * len(model_x)
        return mixture, float(mixture.bic(model_x)), paper_bic(log_likelihood, count, len(model_x))


class GraspableSpace(BaseEstimator):
    """Full-covariance GMM density over grasp features with BIC selection of K and a likelihood threshold.

    Parameters
    ----------
    n_components:
        ``"auto"`` to choose K by BIC over ``component_range``, or a fixed K.
    component_range:
        Inclusive (K_min, K_max) of the BIC sweep (paper 2 selects 19); K_max is lowered to the number of samples
        when there are fewer (a small dataset, such as an imported one), K_min must not exceed it.
    criterion:
        ``"standard"``: BIC counting every free parameter (scikit-learn's ``GaussianMixture.bic``);
        ``"paper"``: paper 2's ``-2 ln L + K ln n``. Both curves are always computed and kept.
    search:
        ``"grid"`` fits every K of the range (the whole BIC curve, paper 2's Fig. 3); ``"coarse-to-fine"`` fits
        every ``coarse_step``-th K and the range's ends, then every K next to the best coarse one. EM cost grows
        with K, so it fits half the models but saves less than half the time (measured on the synthetic
        2674 x 12 set of :mod:`.toy`, K 1..30: grid 4.8 s, coarse-to-fine 1.9 s on 2 shared cores).
    coarse_step:
        Spacing of the coarse sweep.
    scaling:
        ``"standard"``: offset = feature mean, scale = feature standard deviation; ``"none"``: offset 0, scale 1.
    threshold_quantile:
        Fraction of training points whose log-likelihood lies below ``threshold_`` (paper 2: 1 %).
    tol, max_iter, reg_covar:
        EM settings passed to :class:`sklearn.mixture.GaussianMixture` (full covariances, k-means init, one init).
    random_state:
        Seed of the k-means initialization.
    workers:
        Processes the sweep's mixtures are fitted in (None: all cores; 1: here); each fit runs on one BLAS thread,
        so the result does not depend on it (:func:`synergrasp.parallel.run_tasks`).

    Attributes
    ----------
    feature_names_: (D,) names of the feature columns.
    feature_offset_, feature_scale_: (D,) the affine map to model coordinates (feature units).
    weights_: (K,); means_: (K, D); covariances_: (K, D, D) the mixture, in model coordinates.
    threshold_: natural-log likelihood (model coordinates) at the ``threshold_quantile`` of the training data.
    n_components_: the selected K.
    bic_n_components_: (n_fits,) the K values fitted, ascending; bic_standard_, bic_paper_: (n_fits,) their BICs.
    n_components_by_criterion_: the K each criterion selects among those fitted, e.g. {"standard": 19, "paper": 30}.
    density_: :class:`GaussianMixtureDensity` for batched evaluation (model coordinates).
    """

    def __init__(
        self,
        n_components: int | str = "auto",
        component_range: tuple[int, int] = (1, 30),
        criterion: str = "standard",
        search: str = "grid",
        coarse_step: int = 4,
        scaling: str = "standard",
        threshold_quantile: float = 0.01,
        tol: float = 1e-3,
        max_iter: int = 200,
        reg_covar: float = 1e-6,
        random_state: int | None = 0,
        workers: int | None = None,
    ):
        self.n_components = n_components
        self.component_range = component_range
        self.criterion = criterion
        self.search = search
        self.coarse_step = coarse_step
        self.scaling = scaling
        self.threshold_quantile = threshold_quantile
        self.tol = tol
        self.max_iter = max_iter
        self.reg_covar = reg_covar
        self.random_state = random_state
        self.workers = workers

    # ------------------------------------------------------------------ fitting
    def fit(
        self,
        x: np.ndarray,
        *,
        feature_names: Sequence[str] | None = None,
        scale_groups: Sequence[Sequence[int]] = (),
        progress: ProgressCallback | None = None,
    ) -> GraspableSpace:
        """Fit the mixture to features x (n_samples, D) (feature units); returns ``self``.

        feature_names: (D,) column names (default ``x_0 .. x_{D-1}``).
        scale_groups: groups of column indices that share one scale under standard scaling (their pooled standard
        deviation, the root mean square of theirs), e.g. the six rotation columns; other columns are scaled alone.
        progress: called as ``progress(done, total)`` after each mixture fitted (the coarse-to-fine search's total
        grows when it refines).
        """
        if np.ndim(x) != 2:
            raise InvalidParameterError(
                f"The 'x' parameter must be an array of shape (n_samples, D). Got shape {np.shape(x)} instead."
            )
        features, _ = as_batch("x", x, (np.shape(x)[1],))
        n_samples, n_features = features.shape
        check_choice("criterion", self.criterion, CRITERIA)
        check_choice("scaling", self.scaling, SCALINGS)
        quantile = check_positive("threshold_quantile", self.threshold_quantile)
        if quantile >= 1:
            raise InvalidParameterError(
                f"The 'threshold_quantile' parameter must be in (0, 1). Got {quantile} instead."
            )
        check_positive("tol", self.tol)
        check_int("max_iter", self.max_iter, minimum=1)
        check_positive("reg_covar", self.reg_covar, allow_zero=True)
        candidates = self._candidate_counts(n_samples)

        names = tuple(feature_names) if feature_names is not None else tuple(f"x_{i}" for i in range(n_features))
        if len(names) != n_features:
            raise InvalidParameterError(
                f"The 'feature_names' parameter must have {n_features} names. Got {len(names)} instead."
            )
        if self.scaling == "standard":
            offset = features.mean(axis=0)
            scale = features.std(axis=0)
            for group in scale_groups:
                columns = np.asarray(group, dtype=int)
                if columns.size == 0 or columns.min() < 0 or columns.max() >= n_features:
                    raise InvalidParameterError(
                        f"The 'scale_groups' parameter must hold column indices in [0, {n_features - 1}]. "
                        f"Got {list(group)} instead."
                    )
                scale[columns] = np.sqrt(np.mean(scale[columns] ** 2))
            scale[scale <= 1e-12 * max(1.0, float(np.abs(offset).max()))] = 1.0
        else:
            offset, scale = np.zeros(n_features), np.ones(n_features)
        model_x = (features - offset) / scale

        fits: dict[int, tuple[GaussianMixture, float, float]] = {}
        if len(candidates) == 1 or self.search == "grid":
            self._fit_counts(model_x, candidates, fits, progress, len(candidates))
        else:
            step = check_int("coarse_step", self.coarse_step, minimum=2)
            coarse = sorted(set(candidates[::step]) | {candidates[0], candidates[-1]})
            self._fit_counts(model_x, coarse, fits, progress, len(coarse))
            best = self._best(fits, self.criterion)
            fine = [k for k in candidates if abs(k - best) < step]
            self._fit_counts(model_x, fine, fits, progress, len(set(coarse) | set(fine)))

        counts = np.array(sorted(fits))
        self.bic_n_components_ = counts
        self.bic_standard_ = np.array([fits[k][1] for k in counts])
        self.bic_paper_ = np.array([fits[k][2] for k in counts])
        self.n_components_by_criterion_ = {name: self._best(fits, name) for name in CRITERIA}
        chosen = fits[self.n_components_by_criterion_[self.criterion]][0]
        self._set_learned(
            names, offset, scale, chosen.weights_, chosen.means_, chosen.covariances_, threshold=None
        )
        self.threshold_ = training_threshold(self.density_.log_likelihood(model_x), quantile)
        return self

    def _candidate_counts(self, n_samples: int) -> list[int]:
        if isinstance(self.n_components, str):
            check_choice("n_components", self.n_components, ("auto",))
            check_choice("search", self.search, SEARCHES)
            if len(self.component_range) != 2:
                raise InvalidParameterError(
                    f"The 'component_range' parameter must be (K_min, K_max). Got {self.component_range!r} instead."
                )
            low = check_int("component_range[0]", self.component_range[0], minimum=1, maximum=n_samples)
            high = check_int("component_range[1]", self.component_range[1], minimum=low)
            return list(range(low, min(high, n_samples) + 1))  # no more Gaussians than samples
        return [check_int("n_components", self.n_components, minimum=1, maximum=n_samples)]

    def _fit_counts(self, model_x: np.ndarray, counts: Sequence[int], fits: dict,
                    progress: ProgressCallback | None, total: int) -> None:
        """Fit a mixture of each K in ``counts`` not in ``fits`` yet, over ``workers`` processes (largest K first,
        the longest fits); ``progress(len(fits), total)`` after each."""
        todo = sorted((count for count in counts if count not in fits), reverse=True)
        options = {"covariance_type": "full", "init_params": "kmeans", "n_init": 1, "tol": self.tol,
                   "max_iter": self.max_iter, "reg_covar": self.reg_covar, "random_state": self.random_state}
        done = len(fits)

        def count(index: int, fit: tuple) -> None:
            nonlocal done
            done += 1
            if progress is not None:
                progress(done, total)

        results = run_tasks(_fit_mixture, [(k,) for k in todo], workers=self.workers, setup_args=(model_x, options),
                            on_result=count)
        fits.update(zip(todo, results))

    @staticmethod
    def _best(fits: dict, criterion: str) -> int:
        column = 1 if criterion == "standard" else 2
        return min(fits, key=lambda count: (fits[count][column], count))

    # ------------------------------------------------------------------ evaluation
    def to_model(self, x: np.ndarray) -> np.ndarray:
        """Model coordinates (batch, D) of features x (batch, D) (feature units)."""
        return (x - self.feature_offset_) / self.feature_scale_

    def from_model(self, x_model: np.ndarray) -> np.ndarray:
        """Features (batch, D) (feature units) of model coordinates (batch, D)."""
        return x_model * self.feature_scale_ + self.feature_offset_

    def score_samples(self, x: np.ndarray) -> np.ndarray:
        """Natural-log likelihood (batch,) of features x (batch, D) or (D,), evaluated in model coordinates."""
        features, single = as_batch("x", x, (self._n_features(),))
        log_p = self.density_.log_likelihood(self.to_model(features))
        return log_p[0] if single else log_p

    def is_graspable(self, x: np.ndarray) -> np.ndarray:
        """Whether each of features x (batch, D) reaches the likelihood threshold, (batch,) bool."""
        return self.score_samples(x) >= self.threshold_

    def component_means(self) -> np.ndarray:
        """Centres of the components (K, D) in feature units (unscaled)."""
        return self.from_model(self.means_)

    def sample(self, n_samples: int = 1, random_state: int | None = None) -> np.ndarray:
        """Features (n_samples, D) (feature units) drawn from the mixture."""
        self._n_features()
        count = check_int("n_samples", n_samples, minimum=1)
        return self.from_model(self.density_.sample(count, np.random.default_rng(random_state)))

    # ------------------------------------------------------------------ storage
    def to_arrays(self) -> dict:
        """The learned state as plain arrays: ``gmm`` (weights, means, covariances), ``threshold``,
        ``feature_offset``, ``feature_scale``, ``feature_names``, and the ``bic`` curves (n_components, standard,
        paper) with ``criterion``. Means and covariances are in model coordinates."""
        self._n_features()
        arrays = {
            "gmm": {name: np.array(getattr(self, name + "_")) for name in GMM_ARRAY_NAMES},
            "threshold": np.float64(self.threshold_),
            "feature_offset": self.feature_offset_.copy(),
            "feature_scale": self.feature_scale_.copy(),
            "feature_names": np.array(self.feature_names_, dtype=str),
        }
        if hasattr(self, "bic_n_components_"):
            arrays["bic"] = {
                "n_components": self.bic_n_components_.copy(),
                "standard": self.bic_standard_.copy(),
                "paper": self.bic_paper_.copy(),
                "criterion": np.str_(self.criterion),
            }
        return arrays

    @classmethod
    def from_arrays(cls, arrays: Mapping) -> GraspableSpace:
        """Rebuild a fitted space from :meth:`to_arrays`' dictionary (``bic`` and the scaling are optional)."""
        if "gmm" not in arrays or "threshold" not in arrays:
            raise FileFormatError("graspable-space arrays need a 'gmm' group and a 'threshold'")
        gmm = arrays["gmm"]
        missing = [name for name in GMM_ARRAY_NAMES if name not in gmm]
        if missing:
            raise FileFormatError(f"the 'gmm' group lacks {', '.join(missing)}")
        means = np.asarray(gmm["means"], dtype=np.float64)
        if means.ndim != 2:
            raise FileFormatError(f"gmm means must be 2-D, got shape {means.shape}")
        n_features = means.shape[1]
        offset = np.asarray(arrays.get("feature_offset", np.zeros(n_features)), dtype=np.float64)
        scale = np.asarray(arrays.get("feature_scale", np.ones(n_features)), dtype=np.float64)
        names = arrays.get("feature_names")
        names = tuple(str(name) for name in names) if names is not None else tuple(f"x_{i}" for i in range(n_features))
        if offset.shape != (n_features,) or scale.shape != (n_features,) or len(names) != n_features:
            raise FileFormatError(f"feature offset, scale and names must each have {n_features} entries")
        bic = arrays.get("bic")
        space = cls(
            n_components=len(means),
            criterion=str(bic["criterion"]) if bic is not None and "criterion" in bic else "standard",
            scaling="standard" if np.any(scale != 1.0) or np.any(offset != 0.0) else "none",
        )
        try:
            space._set_learned(names, offset, scale, gmm["weights"], means, gmm["covariances"], arrays["threshold"])
        except InvalidParameterError as error:
            raise FileFormatError(f"invalid gmm arrays: {error}") from None
        if bic is not None:
            try:
                tables = [np.asarray(bic[name], dtype=np.float64) for name in ("n_components", "standard", "paper")]
            except (KeyError, TypeError, ValueError):
                raise FileFormatError("the bic group must hold n_components, standard and paper numbers") from None
            if not (tables[0].ndim == 1 and len(tables[0]) and all(t.shape == tables[0].shape for t in tables)
                    and np.all(tables[0] >= 1) and np.all(tables[0] == np.round(tables[0]))):
                raise FileFormatError("the bic group's n_components, standard and paper must be one number per "
                                      "component count tried (counts of at least 1)")
            space.bic_n_components_ = tables[0].astype(int)
            space.bic_standard_, space.bic_paper_ = tables[1], tables[2]
            space.n_components_by_criterion_ = {
                "standard": int(space.bic_n_components_[np.argmin(space.bic_standard_)]),
                "paper": int(space.bic_n_components_[np.argmin(space.bic_paper_)]),
            }
        return space

    def _set_learned(self, names, offset, scale, weights, means, covariances, threshold) -> None:
        self.density_ = GaussianMixtureDensity(weights, means, covariances)
        self.feature_names_ = tuple(names)
        self.feature_offset_ = np.array(offset, dtype=np.float64)
        self.feature_scale_ = np.array(scale, dtype=np.float64)
        self.weights_ = self.density_.weights
        self.means_ = self.density_.means
        self.covariances_ = self.density_.covariances
        self.n_components_ = self.density_.n_components
        if threshold is not None:
            self.threshold_ = float(threshold)

    def _n_features(self) -> int:
        if not hasattr(self, "density_"):
            raise InvalidParameterError("This GraspableSpace is not fitted yet; call fit(x) first.")
        return self.density_.n_features


def training_threshold(log_likelihoods: np.ndarray, quantile: float) -> float:
    """The paper's threshold: sort the training log-likelihoods ascending and take the one at the quantile.

    Exactly ``floor(quantile * n)`` training values lie strictly below it (when there are no ties).
    """
    ordered = np.sort(np.asarray(log_likelihoods, dtype=np.float64))
    return float(ordered[min(int(np.floor(quantile * len(ordered))), len(ordered) - 1)])
