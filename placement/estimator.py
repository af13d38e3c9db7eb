"""Gaussian RBF network force estimator with MATLAB ``newrb``/``newrbe`` semantics.

:class:`RBFNetworkRegressor` is a scikit-learn regressor (multi-output, works in
``Pipeline`` and ``GridSearchCV``).  The network is

    ŷ(x) = b + Σ_j w_j · exp(−ln 2 · ‖x̃ − c̃_j‖² / spread²),

with ``x̃`` the input scaled to [−1, 1] per feature (MATLAB ``mapminmax``), centres
``c̃_j`` chosen among the scaled training inputs, and a linear output layer with a
bias.  A basis function is 0.5 at distance ``spread`` (MATLAB's convention:
``radbas(n) = exp(−n²)`` with first-layer bias ``√ln 2 / spread = 0.8326/spread``);
with ``sigma`` the same Gaussian reads ``exp(−d²/(2σ²))``, ``spread = σ·√(2 ln 2)``.

Methods
-------
``"newrb"``
    MATLAB's ``newrb`` (``designrb``): forward selection, one neuron per step, at
    the candidate (a training input) whose basis column, Gram–Schmidt
    orthogonalised against the chosen ones, has the largest error-reduction ratio
    ``err_o = (pᵀd_o)² / (d_oᵀd_o · pᵀp)`` on the *uncentred* targets, scored as
    ``Σ_o err_o²`` over outputs (MATLAB's ``findLargeColumn`` squares, then sums;
    ties go to the first candidate).  The output layer ``[W b]`` is the least
    squares solution over the chosen neurons *with* the bias, re-solved each step;
    the training MSE after each step is ``mse_path_``.  As in MATLAB the goal is
    first checked after the second neuron (``k = 2 … min(max_centers, Q)``) and the
    loop stops when ``MSE < goal``.
``"ols"``
    Chen, Cowan & Grant (1991) orthogonal least squares, with the bias as the first,
    always-present regressor: candidates and targets are centred (orthogonalised
    against the bias), and the candidate with the largest actual decrease of the
    training sum of squares ``Σ_o (pᵀd_o)² / pᵀp`` is added (the multi-output
    trace criterion of Chen et al. 1992).  Each step is therefore the greedy best
    step for the training MSE; ``newrb`` instead spends neurons on the mean level
    when the targets are far from zero, and weighs outputs by their squared ratios.
    The goal is checked after every neuron.
``"exact"``
    MATLAB's ``newrbe``: a neuron at every training input.

Output layer (all methods): least squares with an unpenalised bias, plus
``ridge · ‖W‖²`` when ``ridge > 0`` (identical to :class:`sklearn.linear_model.Ridge`
with ``alpha=ridge`` on the basis features).  When it is underdetermined or rank
deficient (e.g. ``"exact"`` with ``ridge = 0``: Q neurons plus a bias for Q
samples), the minimum-``‖W‖`` solution is used, the limit ``ridge → 0+``; MATLAB's
``mrdivide`` returns a "basic" solution instead, which interpolates the same
training data but depends on the column order.  That dense solve is a truncated
SVD of the centred basis: singular values below 1e-10 of the largest are dropped,
because a wide spread makes the Gaussian basis numerically singular and the
rounding noise would otherwise become weights (MATLAB warns "nearly singular"
and keeps them; its off-sample predictions are then noise).  The selection of
``"newrb"`` and ``"ols"`` does not depend on ``ridge``; only the output layer does.

Numerical deviation from MATLAB (stated so results can be compared): a candidate
whose orthogonalised column has lost all but 1e-10 of its squared norm is
numerically in the span of the chosen neurons; MATLAB would still pick it on
rounding noise and solve an ill-conditioned layer, here it is skipped, and when no
candidate is left the selection stops (``stop_reason_ = "exhausted"``).

The implementation never refits per candidate: the selection keeps every
candidate's residual norm and target projections and downdates them with one
matrix–vector product per step (classical Gram–Schmidt with one
reorthogonalisation pass); the training MSE of the layer with the bias follows
from scalar downdates on the same orthogonal directions, and with ``ridge > 0``
from an incremental QR of the row-augmented layer.  A fit costs about
``O(Q² (n + k))`` for ``Q`` samples, ``n`` features and ``k`` neurons (see
``benchmarks/bench_estimator.py``: ~2 ms for 80 samples × 30 features, against
~40 ms for a literal transcription of ``designrb``).

Spread selection
----------------
``spread="auto"`` fits the network for every spread of a grid and keeps the one
with the smallest closed-form leave-one-out (PRESS) MSE of the *linear output
layer* with the chosen centres fixed: ``e_i / (1 − h_ii)`` with ``h_ii`` the
diagonal of the output layer's hat matrix (free from the incremental QR).  When
the layer interpolates (``ridge = 0`` and the neurons plus bias span all Q
samples), ``1 − h_ii = 0`` and the limit ``ridge → 0+`` is used: the left-out
sample is predicted by the minimum-norm layer fitted to the others with all
centres kept (an SVD of the centred basis).  This is a LOO of the output layer
only (the centres were selected with all samples), so it is optimistic, but cheap.
Default grid: ``median pairwise distance of the scaled training inputs × 2^(m/2)``
for ``m = −6 … 4`` (11 spreads from 1/8 to 4 times the median distance); or pass
``spread_grid`` (spreads in scaled-input units), or ``spread_factors`` (multiples
of the median distance).  The PRESS is computed on the scaled targets, averaged
over outputs.

Ridge selection
---------------
``ridge="auto"`` picks the ridge from ``ridge_factors × ‖Φ‖²_F`` (``Φ`` the basis of
the chosen neurons at the training inputs; default 1e-24 … 1, one per decade) by
the same closed-form PRESS, jointly with the spread when ``spread="auto"`` (the
smallest PRESS over all pairs).  For ``"exact"`` one symmetric eigendecomposition
``K = U diag(λ) Uᵀ`` of the Q × Q basis per spread gives the PRESS of every ridge
at once (the unpenalised bias enters as a rank-one partial regression, see
``_eig_layer``), ~2.5 ms at Q = 200 against ~5 ms for one SVD of the centred basis;
``"exact"`` with a fixed ``ridge > 0`` uses the same route.  For ``"newrb"`` and
``"ols"`` the selection (and the goal) is unpenalised and the ridge is chosen
afterwards on the selected basis, from one SVD.  A ridge of 1e-17 ‖Φ‖²_F is not a
typo: a wide Gaussian basis has eigenvalues falling to rounding level, and the
ridge acts as a spectral cut-off ``λ² ≳ r`` that sets how many smooth directions
the layer may use, which is what makes a wide spread generalise.

Speed and the study default
---------------------------
The inner loop of a search fits two networks (Fx, Fy) per sensor set on ~200
training samples and 20–120 selected features; 100 evaluations/s leave ~4 ms per
fit.  ``"newrb"`` to its goal runs to (nearly) interpolation, ``O(Q²K)`` with
``K ≈ Q`` neurons, ~7 ms per spread at Q = 200 (one BLAS thread), so ``spread="auto"``
over 11 spreads costs ~55 ms.  The study default
(:data:`STUDY_DEFAULT`, used by ``placement.evaluate.EvaluatorSettings``) is
``method="exact", spread="auto", spread_factors=(16,), ridge="auto"``: all
centres, a spread of 16 × the median pairwise distance and the ridge by LOO,
i.e. one eigendecomposition per fit (~4–5 ms including prediction).  On the
extended design (250 conditions, 200 training, measured signals, MDRM selection;
600 fits over 100 random sensor sets, two forces and 3 splits,
``benchmarks/bench_evaluate.py --n-sets 100 --n-cold 10 --sweep``) its median
test MRE is 0.97 % (geometric mean 1.31 %) against 1.79 % (2.59 %) for
``newrb`` with ``spread="auto"`` at ~54 ms per fit, and 62.5 % for the paper's
spread 0.85; the evaluator runs ~90 new sets/s in one process against ~9/s.
Once the ridge is chosen the spread matters little on these data (fixed factors
8–32 give a median MRE of 0.88–1.11 %): a wider spread with a smaller ridge is a
similar smoother.  A LOO search over nine spreads
(``spread_factors=2 ** (np.arange(2, 11) / 2)``) reaches 0.88 % (1.17 %) at ~7
times the cost; the default gives that up for speed.  The fixed factor was tuned
on the embedded tire model: on other data, and always in few features with
plentiful samples (a wide spread then underfits local detail, e.g. 2–3 inputs
with 200 samples), use the LOO search, and check with ``--sweep``.
Scoring a network by k-fold cross-validation need not refit it:
:meth:`RBFNetworkRegressor.fit_folds` fits once and predicts each fold from the
same network's layer with that fold's targets withheld, in closed form from the
fit's eigendecomposition (see ``_eig_layer``); the fold's inputs stay centres
of the basis (they carry no target) and the hyperparameters are the fit's own.
The paper's network stays available literally:
``RBFNetworkRegressor(method="newrb", spread=0.85)`` (the class defaults).

What the paper's settings mean here
-----------------------------------
Zhang et al. (2025) used MATLAB with spread 0.85, MSE goal 1e-5, "1000
iterations", 80 training samples, one network per force.  MATLAB's ``newrb``
builds a bare ``network`` with no input or output processing, so its goal is on
the raw targets, in N².  The neuron limit is ``min(1000, Q) = 80`` ("1000
iterations" cannot all run), and an MSE below 1e-5 N² is reached only when the
network interpolates, i.e. at 79 neurons plus the bias for 80 samples, where the
MSE drops to rounding level: the paper's network is in effect an interpolating
one, like ``newrbe``.  Whether the paper scaled its features is not stated; with
raw characteristic values in mixed units a spread of 0.85 would be meaningless,
so we assume ``mapminmax``-scaled inputs.  To reproduce
the paper's setting: ``RBFNetworkRegressor(method="newrb", spread=0.85, goal=1e-5,
scale_targets=False)`` and one estimator per force.  With the default
``scale_targets=True`` the goal is on targets scaled to [−1, 1] (dimensionless):
1e-5 means an RMS training error of 0.32 % of the half-range, the same for Fx,
Fy and Fz.  Spread 0.85 in a space of ~20–60 scaled features, where typical
distances are 3–5, makes the basis nearly diagonal and the network generalise
poorly (benchmark, 30 features: test NRMSE ≈ 31–35 % at 0.85 against ≈ 9–11 % with
``spread="auto"``); ``spread="auto"`` addresses that.

References
----------
S. An, W. Liu, S. Venkatesh, "Fast cross-validation algorithms for least squares
support vector machine and kernel ridge regression", Pattern Recognit. 40(8),
2154–2162, 2007.
S. Chen, C. F. N. Cowan, P. M. Grant, "Orthogonal least squares learning algorithm
for radial basis function networks", IEEE Trans. Neural Netw. 2(2), 302–309, 1991.
S. Chen, P. M. Grant, C. F. N. Cowan, "Orthogonal least-squares algorithm for
training multioutput radial basis function networks", IEE Proc. F 139(6), 1992.
MATLAB Deep Learning Toolbox, ``newrb``, ``newrbe``, ``radbas``, ``mapminmax``.
"""

from __future__ import annotations

import functools
import math
import numbers
import warnings
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import Tags
from sklearn.utils.validation import check_is_fitted, validate_data

from .errors import ConfigError, PlacementWarning

__all__ = [
    "RBFNetworkRegressor",
    "EstimatorWarning",
    "SPREAD_PER_SIGMA",
    "DEFAULT_GRID_FACTORS",
    "DEFAULT_RIDGE_FACTORS",
    "STUDY_DEFAULT",
    "minmax_scaling",
    "gaussian_basis",
]

#: spread = SPREAD_PER_SIGMA · sigma, since exp(−ln2·d²/spread²) = exp(−d²/(2σ²)).
SPREAD_PER_SIGMA: float = math.sqrt(2.0 * math.log(2.0))

#: Default ``spread="auto"`` grid, as multiples of the median pairwise distance of the scaled inputs.
DEFAULT_GRID_FACTORS: NDArray[np.float64] = 2.0 ** (np.arange(-6, 5) / 2.0)

#: Default ``ridge="auto"`` grid, as multiples of ``‖Φ‖²_F`` (sum of squared basis values at the
#: training inputs): 1e-24 … 1, one per decade.  The LOO optimum of a wide exact network is
#: typically 1e-19 … 1e-15 (benchmarks/bench_evaluate.py), well inside.
DEFAULT_RIDGE_FACTORS: NDArray[np.float64] = 10.0 ** np.arange(-24.0, 1.0)

#: The inner loop's default network (``EvaluatorSettings.estimator``): ``newrbe`` with the
#: ridge by LOO and the spread 16 × the median pairwise distance (see "Speed and the study default").
STUDY_DEFAULT: dict[str, object] = {"method": "exact", "spread": "auto", "spread_factors": (16.0,), "ridge": "auto"}

_LN2 = math.log(2.0)
_METHODS = ("newrb", "exact", "ols")
# A candidate whose orthogonalised squared norm fell below this fraction of its own is in the span.
_SPAN_TOL2 = 1e-10
# The same test on the output-layer QR, on norms (not squared): sqrt of the above.
_SPAN_TOL = 1e-5
# Singular values of the centred basis below this fraction of the largest are dropped (dense layer).
_DENSE_RCOND = 1e-10


class EstimatorWarning(PlacementWarning):
    """The estimator met a method limit (e.g. no spread of the grid had a defined LOO error)."""


# ----------------------------------------------------------------------------------------------
# building blocks


def minmax_scaling(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-column affine map of ``X`` onto [−1, 1], MATLAB ``mapminmax`` style.

    Parameters
    ----------
    X : ndarray, shape (n_samples, n_columns)

    Returns
    -------
    scale, offset : ndarray, shape (n_columns,)
        ``X * scale + offset`` maps each column's minimum to −1 and maximum to +1.
        A constant column (range within a few ulps of its magnitude, so rounding
        noise is not blown up to a full-scale feature) is left unchanged: scale 1,
        offset 0, as ``mapminmax`` does.
    """
    lo = X.min(axis=0)
    hi = X.max(axis=0)
    span = hi - lo
    constant = span <= 8.0 * np.finfo(np.float64).eps * np.maximum(np.abs(lo), np.abs(hi))
    safe = np.where(constant, 1.0, span)
    scale = np.where(constant, 1.0, 2.0 / safe)
    offset = np.where(constant, 0.0, -1.0 - lo * scale)
    return scale, offset


def _squared_distances(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """Squared Euclidean distances, shape (len(A), len(B)), via one GEMM.

    Both sets are shifted by the mean of ``B`` first: ``‖a‖² + ‖b‖² − 2a·b`` cancels
    badly for raw features far from the origin (``scale_inputs=False``).
    """
    mu = B.mean(axis=0) if len(B) else np.zeros(B.shape[1])
    A = A - mu
    B = B - mu
    d2 = np.einsum("ij,ij->i", A, A)[:, None] + np.einsum("ij,ij->i", B, B)[None, :] - 2.0 * (A @ B.T)
    np.maximum(d2, 0.0, out=d2)  # rounding can make tiny distances negative
    return d2


def gaussian_basis(
    X: NDArray[np.float64], centers: NDArray[np.float64], spread: float
) -> NDArray[np.float64]:
    """MATLAB ``radbas`` layer: ``exp(−ln 2 · ‖x − c‖² / spread²)``, 0.5 at distance ``spread``.

    Parameters
    ----------
    X : ndarray, shape (n_samples, n_features)
    centers : ndarray, shape (n_centers, n_features)
    spread : float
        Distance at which a basis function is 0.5, in the units of ``X``.

    Returns
    -------
    ndarray, shape (n_samples, n_centers)
    """
    return np.exp(_squared_distances(X, centers) * (-_LN2 / spread**2))


def _plain(a: object, ndims: tuple[int, ...]) -> bool:
    """Whether ``a`` is a finite float64 ndarray of one of ``ndims`` with at least one row and column.

    For such arrays scikit-learn's ``validate_data`` changes nothing and only
    costs time, paid on every fit and prediction of the inner loop; anything
    else goes through it, for its conversions and its error messages.
    """
    return (
        type(a) is np.ndarray
        and a.dtype == np.float64
        and a.ndim in ndims
        and a.shape[0] > 0
        and (a.ndim == 1 or a.shape[1] > 0)
        and bool(np.isfinite(a).all())
    )


@functools.lru_cache(maxsize=8)
def _upper_triangle(q: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``np.triu_indices(q, k=1)``, cached: the inner loop fits many networks of one size."""
    rows, cols = np.triu_indices(q, k=1)
    rows.setflags(write=False)
    cols.setflags(write=False)
    return rows, cols


def _median_distance(d2: NDArray[np.float64]) -> float:
    """Median of the non-zero pairwise distances from squared distances (Q, Q); 1 when there are none.

    Equal to ``np.median(np.sqrt(upper))`` (sqrt is monotone, so the middle elements
    are the same), with one partial sort and two square roots instead of a full
    ``np.median``: it runs once per fit in the inner loop.
    """
    upper = d2[_upper_triangle(d2.shape[0])]
    upper = upper[upper > 0]
    n = upper.size
    if n == 0:
        return 1.0
    k = n // 2
    if n % 2:
        return float(math.sqrt(np.partition(upper, k)[k]))
    part = np.partition(upper, (k - 1, k))
    return 0.5 * (math.sqrt(part[k - 1]) + math.sqrt(part[k]))


@dataclass
class _Network:
    """One fitted output layer for one spread, in scaled-target units."""

    spread: float
    centers: NDArray[np.intp]  # training-sample indices, selection order
    bias: NDArray[np.float64]  # (m,)
    weights: NDArray[np.float64]  # (k, m)
    mse_path: NDArray[np.float64]  # (k + 1,) or (2,) for "exact"
    stop_reason: str
    loo_mse: float = math.nan
    ridge: float = 0.0
    ridge_grid: NDArray[np.float64] | None = None  # ridges tried ("auto")
    ridge_loo: NDArray[np.float64] | None = None  # their LOO MSE
    fold_resid: list[NDArray[np.float64]] | None = None  # per held-out fold (|B|, m), scaled units


@dataclass(frozen=True)
class _Params:
    """Validated parameters: a fixed spread or None ("auto"), the grid, the ridge or NaN ("auto")."""

    spread: float | None
    spread_grid: NDArray[np.float64] | None
    spread_factors: NDArray[np.float64]
    ridge: float
    ridge_factors: NDArray[np.float64] | None


class _OutputLayerQR:
    """Incremental QR of the output-layer design ``[1, a_1, a_2, …]`` with the targets.

    With ``ridge > 0`` each neuron column is augmented by ``√ridge`` in a row of its
    own (and the targets by zeros), so the least-squares residual of the augmented
    system is the ridge residual; the bias row is not augmented (unpenalised).
    """

    def __init__(self, T: NDArray[np.float64], max_neurons: int, ridge: float) -> None:
        q, m = T.shape
        self.q = q
        self.ridge = ridge
        self.rows = q + (max_neurons if ridge > 0 else 0)
        self.Ut = np.zeros((max_neurons + 1, self.rows))  # orthonormal basis, one row per vector
        self.R = np.zeros((max_neurons + 1, max_neurons + 1))
        self.z = np.zeros((max_neurons + 1, m))  # Uᵀ t̃
        self.resid = np.zeros((self.rows, m))
        self.resid[:q] = T
        self.Ut[0, :q] = 1.0 / math.sqrt(q)
        self.R[0, 0] = math.sqrt(q)
        self.z[0] = self.Ut[0, :q] @ T
        self.resid[:q] -= T.mean(axis=0)
        self.rank = 1  # independent columns so far
        self.n_neurons = 0
        self.deficient = False
        self.mse0 = self.mse

    @property
    def mse(self) -> float:
        r = self.resid[: self.q]
        return float(np.einsum("ij,ij->", r, r)) / r.size

    def add(self, a: NDArray[np.float64]) -> None:
        x = np.zeros(self.rows)
        x[: self.q] = a
        if self.ridge > 0:
            x[self.q + self.n_neurons] = math.sqrt(self.ridge)
        norm0 = float(np.sqrt(x @ x))
        U = self.Ut[: self.rank]
        c = U @ x
        x -= c @ U
        c2 = U @ x  # second pass: classical Gram-Schmidt alone loses orthogonality
        x -= c2 @ U
        c += c2
        rho = float(np.sqrt(x @ x))
        col = self.n_neurons + 1
        self.n_neurons += 1
        if not rho > _SPAN_TOL * norm0:
            # In the span of the columns so far: the fit and the residual do not change.
            self.deficient = True
            return
        j = self.rank
        u = x / rho
        self.Ut[j] = u
        self.R[:j, col] = c
        self.R[j, col] = rho
        self.z[j] = u @ self.resid
        self.resid -= np.outer(u, self.z[j])
        self.rank += 1

    def solve(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Bias (m,) and weights (k, m), or None when rank deficient (caller solves densely)."""
        if self.deficient:
            return None
        k = self.rank
        beta = scipy.linalg.solve_triangular(self.R[:k, :k], self.z[:k], check_finite=False)
        return beta[0], beta[1:]

    def loo_mse(self) -> float | None:
        """Closed-form LOO MSE (PRESS / (Q m)), or None when the layer interpolates (use the SVD)."""
        if self.ridge == 0 and self.rank >= self.q:
            return None
        U = self.Ut[: self.rank, : self.q]
        h = np.einsum("ij,ij->j", U, U)
        with np.errstate(divide="ignore", invalid="ignore"):
            loo = self.resid[: self.q] / (1.0 - h)[:, None]
        return float(np.mean(loo**2))


def _centred_svd(
    A: NDArray[np.float64], T: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Truncated SVD of the centred basis (the unpenalised bias is the centring).

    Returns ``a_mean (k,), t_mean (m,), Tc (Q, m), U (Q, r), s (r,), Vt (r, k), UtT (r, m)``.
    """
    a_mean = A.mean(axis=0)
    t_mean = T.mean(axis=0)
    Ac = A - a_mean
    Tc = T - t_mean
    U, s, Vt = np.linalg.svd(Ac, full_matrices=False)
    # Truncated SVD: directions below _DENSE_RCOND of the largest would turn rounding noise into
    # weights (a wide spread makes the Gaussian basis numerically singular).
    keep = s > (s[0] * _DENSE_RCOND if s.size else 0.0)
    keep &= s > 0
    U, s, Vt = U[:, keep], s[keep], Vt[keep]
    return a_mean, t_mean, Tc, U, s, Vt, U.T @ Tc


def _dense_layer(
    A: NDArray[np.float64], T: NDArray[np.float64], ridge: float, *, want_loo: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """Output layer by an SVD of the centred basis: minimum-‖W‖ (ridge 0) or ridge solution.

    Parameters
    ----------
    A : ndarray, shape (Q, k)
        Basis values of the chosen neurons at the training inputs.
    T : ndarray, shape (Q, m)
        Targets (scaled).
    ridge : float
    want_loo : bool
        Also return the closed-form LOO MSE (NaN where undefined).

    Returns
    -------
    bias : ndarray, shape (m,)
    weights : ndarray, shape (k, m)
    mse : float
        Training MSE.
    loo_mse : float
    """
    q, k = A.shape
    a_mean, t_mean, Tc, U, s, Vt, UtT = _centred_svd(A, T)
    f = s / (s**2 + ridge) if ridge > 0 else 1.0 / s
    W = Vt.T @ (f[:, None] * UtT)
    bias = t_mean - a_mean @ W
    fit_resid = Tc - (A - a_mean) @ W
    mse = float(np.mean(fit_resid**2))
    loo = math.nan
    if want_loo and q > 1:
        null_dim = q - 1 - s.size
        if ridge > 0 or null_dim > 0:
            # I − H = C − U diag(1 − g) Uᵀ with C the centring projector, g = λ/(s² + λ)
            keep_frac = s**2 / (s**2 + ridge) if ridge > 0 else np.ones_like(s)
            resid = Tc - U @ (keep_frac[:, None] * UtT)
            diag = (1.0 - 1.0 / q) - (U**2) @ keep_frac
        else:
            # Interpolating layer: (I − H)/λ → U diag(1/s²) Uᵀ as λ → 0+; the ratio is the limit LOO.
            inv = 1.0 / s**2
            resid = U @ (inv[:, None] * UtT)
            diag = (U**2) @ inv
        with np.errstate(divide="ignore", invalid="ignore"):
            loo = float(np.mean((resid / diag[:, None]) ** 2))
    return bias, W, mse, loo


def _press_columns(resid2: NDArray[np.float64], diag: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mean squared LOO residual per ridge from residuals² summed over outputs and ``1 − h_ii``.

    ``resid2`` and ``diag`` have shape (Q, n_ridges); a ridge whose ``1 − h_ii`` is not
    positive for some sample (interpolation, rounding) has no defined LOO error: NaN.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        press = np.mean(resid2 / (diag * diag), axis=0)
    bad = ~(np.all(diag > 0.0, axis=0) & np.isfinite(press))
    press[bad] = math.nan
    return press


def _best_ridge(press: NDArray[np.float64], ridges: NDArray[np.float64]) -> int:
    """Index of the smallest finite PRESS; the largest (safest) ridge when none is defined."""
    finite = np.isfinite(press)
    if finite.any():
        return int(np.flatnonzero(finite)[np.argmin(press[finite])])
    return int(np.argmax(ridges))


def _dense_press(A: NDArray[np.float64], T: NDArray[np.float64], ridges: NDArray[np.float64]) -> NDArray[np.float64]:
    """Closed-form LOO MSE of the ridge layer on the basis ``A`` (Q, k) for every ridge (> 0).

    One truncated SVD of the centred basis serves the whole grid:
    ``I − H = C − U diag(s²/(s² + r)) Uᵀ`` with ``C`` the centring projector.

    Returns
    -------
    ndarray, shape (n_ridges,)
        Mean over samples and outputs of the squared LOO residual (NaN where undefined).
    """
    q, m = T.shape
    if q < 2:
        return np.full(ridges.size, math.nan)
    _, _, Tc, U, s, _, UtT = _centred_svd(A, T)
    keep = (s**2)[:, None] / ((s**2)[:, None] + ridges[None, :])  # (r, n_ridges)
    diag = (1.0 - 1.0 / q) - (U * U) @ keep
    resid2 = np.zeros((q, ridges.size))
    for o in range(m):
        e = Tc[:, o, None] - U @ (keep * UtT[:, o, None])
        resid2 += e * e
    return _press_columns(resid2 / m, diag)


def _eig_layer(
    K: NDArray[np.float64],
    T: NDArray[np.float64],
    ridges: NDArray[np.float64],
    *,
    want_loo: bool,
    folds: Sequence[NDArray[np.intp]] | None = None,
) -> tuple[int, NDArray[np.float64], NDArray[np.float64], float, NDArray[np.float64], list[NDArray[np.float64]] | None]:
    """Ridge output layer of the exact network (a neuron at every sample) by one eigendecomposition.

    Parameters
    ----------
    K : ndarray, shape (Q, Q)
        Symmetric basis at the training inputs, ``K[i, j] = φ_j(x_i)``.
    T : ndarray, shape (Q, m)
        Targets (scaled).
    ridges : ndarray, shape (n_ridges,)
        Penalties (> 0) on the squared output weights; the bias is not penalised.
    want_loo : bool
        Compute the closed-form LOO MSE of every ridge and solve at the smallest.
    folds : sequence of int arrays, optional
        Blocks of training rows, each withheld on its own: also return, at the
        solved ridge, the residual of each block when its targets are withheld
        from the layer (the same centres, spread and ridge), without refitting.

    Returns
    -------
    best : int
        Index of the ridge solved for: the smallest finite LOO MSE; the largest
        ridge when none is defined; 0 without ``want_loo``.
    bias : ndarray, shape (m,)
    weights : ndarray, shape (Q, m)
    mse : float
        Training MSE of the solved layer.
    loo_mse : ndarray, shape (n_ridges,)
        NaN without ``want_loo``.
    fold_resid : list of ndarray or None
        Per block ``B`` of ``folds``, shape (|B|, m): ``t_B`` minus the prediction
        of the layer fitted on the other rows; NaN where the block's system is
        singular.  None without ``folds``.

    Notes
    -----
    With ``K = U diag(λ) Uᵀ`` the ridge residual maker without the bias is
    ``S = I − K (K² + rI)⁻¹ K = U diag(g) Uᵀ``, ``g = r / (λ² + r)``.  The unpenalised
    bias is a partial regression on the column ``1``: ``b = 1ᵀS t / 1ᵀS 1``,
    ``I − H = S − S1 1ᵀS / 1ᵀS1``, so the LOO residual
    ``(t − Ht)_i / (1 − h_ii)`` of every ridge costs a few (Q × Q) × (Q × n_ridges)
    products after the one ``O(Q³)`` eigendecomposition, which a Cholesky or SVD
    per ridge would cost each time.  The weights are ``U diag(λ/(λ² + r)) Uᵀ (t − b1)``.

    The layer is a penalised least-squares fit with a fixed design ``[1, K]`` and
    penalty, so withholding the targets of a block ``B`` of rows changes its
    residuals exactly to ``(M_BB)⁻¹ (M t)_B`` with ``M = I − H`` (the
    leave-block-out form of the PRESS identity; An, Liu & Venkatesh 2007).
    ``M_BB = U_B diag(g) U_Bᵀ − (S1)_B (S1)_Bᵀ / 1ᵀS1`` costs
    ``O(|B|² Q)``, so k-fold residuals come from the same decomposition.
    """
    q, m = T.shape
    # numpy's eigh is LAPACK's divide-and-conquer driver (syevd) too, and unlike scipy's
    # wrapper it releases the GIL, so the inner loop's fits can run in threads side by side.
    lam, U = np.linalg.eigh(K)
    l2 = lam * lam
    u1 = U.sum(axis=0)  # Uᵀ 1
    ut = U.T @ T  # (Q, m)
    press = np.full(ridges.size, math.nan)
    best = 0
    if want_loo and q > 1:
        nr = ridges.size
        G = ridges[None, :] / (l2[:, None] + ridges[None, :])  # (Q, n_ridges)
        # One product for S1 and every output's S t: columns [G∘Uᵀ1, G∘Uᵀt_1, …].
        coeffs = np.concatenate([u1[:, None], ut], axis=1)  # (Q, 1 + m)
        SV = U @ (G[:, None, :] * coeffs[:, :, None]).reshape(q, (1 + m) * nr)
        SV = SV.reshape(q, 1 + m, nr)
        S1 = SV[:, 0]
        c1 = (u1[:, None] * coeffs).T @ G  # (1 + m, n_ridges): 1ᵀS1, 1ᵀS t_o
        with np.errstate(divide="ignore", invalid="ignore"):
            diag = (U * U) @ G - S1 * S1 / c1[0]
            e = SV[:, 1:] - S1[:, None, :] * (c1[1:] / c1[0])[None]
        press = _press_columns(np.einsum("iok,iok->ik", e, e) / m, diag)
    if want_loo:
        best = _best_ridge(press, ridges)
    r = float(ridges[best])
    g = r / (l2 + r)
    bias = ((u1 * g) @ ut) / float((u1 * u1) @ g)
    coef = ut - np.outer(u1, bias)
    W = U @ ((lam / (l2 + r))[:, None] * coef)
    resid = U @ (g[:, None] * coef)
    fold_resid = None if folds is None else _block_residuals(U, g, u1, resid, folds)
    return best, bias, W, float(np.mean(resid * resid)), press, fold_resid


def _block_residuals(
    U: NDArray[np.float64],
    g: NDArray[np.float64],
    u1: NDArray[np.float64],
    resid: NDArray[np.float64],
    folds: Sequence[NDArray[np.intp]],
) -> list[NDArray[np.float64]]:
    """Held-out residuals ``(M_BB)⁻¹ (M t)_B`` of each block (see :func:`_eig_layer`)."""
    S1 = U @ (g * u1)
    c = float((u1 * u1) @ g)
    out = []
    for i, B in enumerate(folds):
        UB = U[B]
        MBB = (UB * g) @ UB.T - np.outer(S1[B] / c, S1[B])
        try:
            e = np.linalg.solve(MBB, resid[B])
        except np.linalg.LinAlgError:
            # With a ridge > 0, M_BB is positive definite unless B holds every row; only rounding gets here.
            warnings.warn(f"fit_folds: fold {i}'s held-out system is singular; its predictions are NaN", EstimatorWarning, stacklevel=2)
            e = np.full((B.size, resid.shape[1]), math.nan)
        out.append(e)
    return out


def _forward_select(
    Phi: NDArray[np.float64],
    T: NDArray[np.float64],
    *,
    ols: bool,
    max_neurons: int,
    goal: float,
    ridge: float,
    want_loo: bool,
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float, str]:
    """newrb / OLS forward selection over the columns of ``Phi`` (candidate j = training sample j).

    Parameters
    ----------
    Phi : ndarray, shape (Q, Q)
        Basis value of candidate ``j`` at sample ``i``.
    T : ndarray, shape (Q, m)
        Targets (scaled).
    ols : bool
        Chen–Cowan–Grant with the bias first (centred), else MATLAB newrb (uncentred).
    max_neurons, goal, ridge : see :class:`RBFNetworkRegressor`.
    want_loo : bool
        Also compute the closed-form LOO MSE of the final output layer.

    Returns
    -------
    centers : ndarray of int, shape (k,)
    mse_path : ndarray, shape (k + 1,)
    bias : ndarray, shape (m,)
    weights : ndarray, shape (k, m)
    loo_mse : float
    stop_reason : str

    Notes
    -----
    With orthonormal directions ``q_1 … q_k`` of the chosen (shifted) columns
    ``S = Phi − shift``, every candidate's residual norm and target projections are
    downdated with ``c = Sᵀ q_k`` only (one matrix–vector product per step).  The
    ridge-free output layer with the bias follows from scalars: with ``r_A`` the
    target residual off ``span(A)`` and ``w = 1 − P_A 1``,
    ``SSE = ‖r_A‖² − (1ᵀ r_A)² / ‖w‖²``.  With ``ridge > 0`` a separate incremental
    QR of the augmented layer (:class:`_OutputLayerQR`) gives the ridge MSE.
    """
    q_count, m = T.shape
    if ols:
        shift = Phi.mean(axis=0)
        t0 = T.mean(axis=0)
        S = Phi - shift
        D = T - t0
    else:
        shift = np.zeros(Phi.shape[1])
        t0 = np.zeros(m)
        S = Phi
        D = T
    pp0 = np.einsum("ij,ij->j", S, S)
    pp = pp0.copy()
    pd = S.T @ D  # (C, m): projections of the orthogonalised candidates on the targets
    dd = np.einsum("ij,ij->j", D, D)
    inv_dd = np.divide(1.0, dd, out=np.zeros_like(dd), where=dd > 0)  # MATLAB: 0/0 ratio -> 0
    floor = np.where(pp0 > 0, _SPAN_TOL2 * pp0, np.inf)
    single = m == 1
    K = max_neurons
    Qb = np.empty((K, q_count))  # orthonormal directions, one per row
    C = np.empty((K, S.shape[1]))  # C[i, j] = q_i · S_j (classical Gram-Schmidt coefficients)
    R = np.zeros((K, K))
    alpha = np.empty((K, m))  # q_i · D
    beta = np.empty(K)  # q_i · 1
    ra = dd.copy()  # ‖r_A‖² per output
    s1 = D.sum(axis=0)  # 1ᵀ r_A
    ww = float(q_count)  # ‖1 − P_A 1‖²
    ww_floor = _SPAN_TOL2 * q_count
    D1, pd1 = D[:, 0], pd[:, 0]  # views, used when single
    ra1, s11 = float(ra[0]), float(s1[0])
    layer = _OutputLayerQR(T, K, ridge) if ridge > 0 else None
    total = float(q_count * m)
    path = [float(np.einsum("ij,ij->", T - T.mean(axis=0), T - T.mean(axis=0))) / total]
    first_check = 1 if ols else 2  # MATLAB checks the goal from the 2nd neuron on
    reason = "max_centers"
    chosen: list[int] = []
    k = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(K):
            if single or ols:
                score = np.einsum("ij,ij->i", pd, pd) / pp
            else:
                err = pd * pd * inv_dd
                score = np.einsum("ij,ij->i", err, err) / (pp * pp)
            score[pp <= floor] = -1.0
            pick = int(np.argmax(score))  # first maximum, as MATLAB's find(m == max(m)); i(1)
            if not score[pick] >= 0.0:
                reason = "exhausted"
                break
            if k:
                B = Qb[:k]
                coeff = C[:k, pick]
                v = S[:, pick] - coeff @ B
                corr = B @ v  # one reorthogonalisation pass keeps the directions orthonormal
                v -= corr @ B
                R[:k, k] = coeff + corr
            else:
                v = S[:, pick].copy()
            nv = math.sqrt(float(v @ v))
            R[k, k] = nv
            qk = v / nv
            Qb[k] = qk
            c = qk @ S
            C[k] = c
            pp -= c * c
            b = float(qk.sum())
            beta[k] = b
            ww -= b * b
            if single:  # Python floats: the per-step overhead of tiny numpy arrays dominates
                a0 = float(qk @ D1)
                pd1 -= c * a0
                alpha[k, 0] = a0
                ra1 -= a0 * a0
                s11 -= b * a0
            else:
                a = qk @ D
                pd -= np.outer(c, a)
                alpha[k] = a
                ra -= a * a
                s1 -= b * a
            floor[pick] = np.inf
            chosen.append(pick)
            if layer is not None:
                layer.add(Phi[:, pick])
                mse = layer.mse
            elif single:
                # (1ᵀr_A)² ≤ ‖w‖²‖r_A‖² (Cauchy–Schwarz): the clamp keeps rounding near interpolation
                # (‖w‖² at its floor) from dropping the bias term, which once overstated the MSE there.
                sse1 = ra1 - min(s11 * s11 / ww, ra1) if ww > 0.0 else ra1
                mse = max(sse1, 0.0) / total
            else:
                sse = ra - np.minimum(s1 * s1 / ww, ra) if ww > 0.0 else ra
                mse = max(float(sse.sum()), 0.0) / total
            path.append(mse)
            if k + 1 >= first_check and mse < goal:
                reason = "goal"
                break
    if single:
        s1 = np.array([s11])
    idx = np.asarray(chosen, dtype=np.intp)
    n = idx.size
    mse_path = np.asarray(path)
    if n == 0:
        return idx, mse_path, T.mean(axis=0), np.zeros((0, m)), math.nan, reason
    loo = math.nan
    if layer is not None:
        solved = layer.solve()
        assert solved is not None  # ridge > 0 is never rank deficient
        bias, W = solved
        if want_loo:
            fast = layer.loo_mse()
            loo = math.nan if fast is None else fast
        return idx, mse_path, bias, W, loo, reason
    if ww <= ww_floor:
        # The constant is (numerically) in the span of the neurons: [1 A] is rank deficient.
        bias, W, _, loo = _dense_layer(Phi[:, idx], T, 0.0, want_loo=want_loo)
        return idx, mse_path, bias, W, loo, reason
    theta = s1 / ww  # bias coefficient on w = 1 − P_A 1
    gamma = alpha[:n] - np.outer(beta[:n], theta)  # coordinates on q_1..q_n
    W = scipy.linalg.solve_triangular(R[:n, :n], gamma, check_finite=False)
    bias = t0 + theta - shift[idx] @ W
    if want_loo:
        if n + 1 >= q_count:
            loo = _dense_layer(Phi[:, idx], T, 0.0, want_loo=True)[3]  # interpolating: limit formula
        else:
            B = Qb[:n]
            w = 1.0 - beta[:n] @ B
            h = np.einsum("ij,ij->j", B, B) + w * w / ww
            resid = D - theta - B.T @ gamma
            with np.errstate(divide="ignore", invalid="ignore"):
                loo = float(np.mean((resid / (1.0 - h)[:, None]) ** 2))
    return idx, mse_path, bias, W, loo, reason


# ----------------------------------------------------------------------------------------------
# the estimator


class RBFNetworkRegressor(RegressorMixin, BaseEstimator):
    """Gaussian RBF network (MATLAB ``newrb``/``newrbe``, or OLS), multi-output.

    See the module docstring for the algorithms, the LOO spread selection and what
    the paper's settings (spread 0.85, goal 1e-5, 1000 iterations) mean here.

    Parameters
    ----------
    method : {"newrb", "exact", "ols"}, default "newrb"
        Centre selection: MATLAB ``newrb`` forward selection, ``newrbe`` (a centre at
        every training input), or Chen–Cowan–Grant OLS with the bias first.
    spread : float or "auto", default 0.85
        Distance (in scaled-input units when ``scale_inputs``) at which a basis
        function is 0.5; ``"auto"`` picks it from a grid by LOO error.
    sigma : float, optional
        Alternative width: ``exp(−d²/(2σ²))``, i.e. ``spread = σ·√(2 ln 2)``.  When
        given it replaces ``spread`` (which must then not be ``"auto"``).
    goal : float, default 1e-5
        Stop adding neurons when the training MSE falls below this (``newrb``,
        ``ols``).  On the targets as the network sees them: scaled to [−1, 1] when
        ``scale_targets`` (dimensionless), raw (e.g. N²) otherwise, which is
        MATLAB's convention.
    max_centers : int, optional
        Largest number of neurons (MATLAB ``MN``); default all training samples.
    ridge : float or "auto", default 0.0
        Penalty on the squared output weights (the bias is not penalised), in the
        units of the scaled targets and the basis values; ``"auto"`` picks it from
        ``ridge_factors`` by the closed-form LOO error of the output layer (jointly
        with the spread when ``spread="auto"``).
    scale_inputs : bool, default True
        Map every feature to [−1, 1] on the training data (``mapminmax``); a
        constant feature is left unchanged.
    scale_targets : bool, default True
        Map every output to [−1, 1] for the fit (predictions are mapped back).  Sets
        the units of ``goal`` and the PRESS; for ``newrb`` it also changes the
        selection (its error ratio is on uncentred targets).
    spread_grid : sequence of float, optional
        Spreads to try with ``spread="auto"``; default
        ``spread_factors × median pairwise distance`` of the scaled inputs.
    spread_factors : sequence of float, optional
        With ``spread="auto"`` and no ``spread_grid``: the candidate spreads as
        multiples of the median pairwise distance of the scaled training inputs;
        default :data:`DEFAULT_GRID_FACTORS`.  One factor means one spread, scaled to
        the data, with no search (see "Speed and the study default").
    ridge_factors : sequence of float, optional
        With ``ridge="auto"``: the candidate ridges as multiples of ``‖Φ‖²_F``, the
        sum of the squared basis values of the neurons at the training inputs (so a
        factor means the same for any number of samples and neurons); default
        :data:`DEFAULT_RIDGE_FACTORS`.

    Attributes
    ----------
    centers_ : ndarray, shape (n_centers_, n_features_in_)
        Neuron centres in input units, in selection order.
    center_indices_ : ndarray of int, shape (n_centers_,)
        Training-sample index of each centre.
    n_centers_ : int
    spread_ : float
        The spread used (resolved from ``sigma`` or ``"auto"``), scaled-input units.
    sigma_ : float
        ``spread_ / √(2 ln 2)``.
    coef_ : ndarray, shape (n_centers_,) or (n_outputs, n_centers_)
        Output weights in target units (1-D for a 1-D ``y``).
    intercept_ : float or ndarray, shape (n_outputs,)
        Output bias in target units.
    input_scale_, input_offset_ : ndarray, shape (n_features_in_,)
        Scaled input = ``X * input_scale_ + input_offset_`` (1 and 0 when not scaling).
    target_scale_, target_offset_ : ndarray, shape (n_outputs,)
        Scaled target = ``y * target_scale_ + target_offset_``.
    mse_path_ : ndarray, shape (n_steps + 1,)
        Training MSE (in the units of ``goal``) with the bias only, then after each
        neuron; for ``"exact"`` the bias-only and the final MSE.
    stop_reason_ : str
        ``"goal"``, ``"max_centers"``, ``"exhausted"`` (no candidate outside the span
        of the chosen ones) or ``"exact"``.
    spread_grid_, loo_mse_grid_ : ndarray, shape (n_grid,)
        Only with ``spread="auto"``: the spreads tried and their LOO MSE (scaled
        targets; with ``ridge="auto"`` the smallest over the ridges).
    ridge_ : float
        The ridge used (resolved from ``"auto"``).
    ridge_grid_, loo_mse_ridge_grid_ : ndarray, shape (n_ridges,)
        Only with ``ridge="auto"``: the ridges tried at the chosen spread and their LOO MSE.
    loo_mse_ : float
        Only with ``spread="auto"`` or ``ridge="auto"``: the LOO MSE of the chosen network.
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Only when ``X`` had string column names.

    Examples
    --------
    >>> import numpy as np
    >>> from placement.estimator import RBFNetworkRegressor
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(80, 3))
    >>> y = np.sin(2 * X[:, 0]) + X[:, 1] * X[:, 2]
    >>> net = RBFNetworkRegressor(spread="auto").fit(X, y)
    >>> net.predict(X[:2]).shape
    (2,)
    """

    def __init__(
        self,
        *,
        method: Literal["newrb", "exact", "ols"] = "newrb",
        spread: float | Literal["auto"] = 0.85,
        sigma: float | None = None,
        goal: float = 1e-5,
        max_centers: int | None = None,
        ridge: float | Literal["auto"] = 0.0,
        scale_inputs: bool = True,
        scale_targets: bool = True,
        spread_grid: Sequence[float] | None = None,
        spread_factors: Sequence[float] | None = None,
        ridge_factors: Sequence[float] | None = None,
    ) -> None:
        self.method = method
        self.spread = spread
        self.sigma = sigma
        self.goal = goal
        self.max_centers = max_centers
        self.ridge = ridge
        self.scale_inputs = scale_inputs
        self.scale_targets = scale_targets
        self.spread_grid = spread_grid
        self.spread_factors = spread_factors
        self.ridge_factors = ridge_factors

    # -- parameters ------------------------------------------------------------------------------

    def _check_params(self) -> _Params:
        """Validate the parameters and resolve what ``fit`` needs."""

        def positive(name: str, value: object, *, allow_zero: bool = False) -> float:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ConfigError(f"{name}: expected a number, got {value!r}")
            v = float(value)
            ok = v >= 0 if allow_zero else v > 0
            if not (math.isfinite(v) and ok):
                bound = ">= 0" if allow_zero else "> 0"
                raise ConfigError(f"{name}: {value!r} must be finite and {bound}")
            return v

        def positive_list(name: str, value: object, what: str) -> NDArray[np.float64]:
            if isinstance(value, str):
                raise ConfigError(f"{name}: expected a sequence of positive numbers, got {value!r}")
            try:
                arr = np.asarray(value, dtype=np.float64).reshape(-1)
            except (TypeError, ValueError):
                raise ConfigError(f"{name}: expected a sequence of positive numbers, got {value!r}") from None
            if arr.size == 0 or not np.all(np.isfinite(arr) & (arr > 0)):
                raise ConfigError(f"{name}: {value!r} must be a non-empty list of positive {what}")
            return arr

        if self.method not in _METHODS:
            raise ConfigError(f"method: {self.method!r} is not one of {', '.join(map(repr, _METHODS))}")
        positive("goal", self.goal, allow_zero=True)
        ridge_auto = isinstance(self.ridge, str)
        if ridge_auto and self.ridge != "auto":
            raise ConfigError(f"ridge: {self.ridge!r} is neither a number >= 0 nor 'auto'")
        ridge = math.nan if ridge_auto else positive("ridge", self.ridge, allow_zero=True)
        ridge_factors = None
        if self.ridge_factors is not None:
            if not ridge_auto:
                raise ConfigError("ridge_factors: only used with ridge='auto'; set ridge='auto' or drop ridge_factors")
            ridge_factors = positive_list("ridge_factors", self.ridge_factors, "multiples of the squared basis norm")
        elif ridge_auto:
            ridge_factors = DEFAULT_RIDGE_FACTORS
        if self.max_centers is not None:
            if isinstance(self.max_centers, bool) or not isinstance(self.max_centers, numbers.Integral):
                raise ConfigError(f"max_centers: expected a positive integer or None, got {self.max_centers!r}")
            if self.max_centers < 1:
                raise ConfigError(f"max_centers: {self.max_centers!r} must be >= 1 (or None for all samples)")
        for flag in ("scale_inputs", "scale_targets"):
            if not isinstance(getattr(self, flag), (bool, np.bool_)):
                raise ConfigError(f"{flag}: expected True or False, got {getattr(self, flag)!r}")
        auto = isinstance(self.spread, str)
        if auto and self.spread != "auto":
            raise ConfigError(f"spread: {self.spread!r} is neither a positive number nor 'auto'")
        if self.sigma is not None:
            if auto:
                raise ConfigError("sigma: given together with spread='auto'; pass one of them")
            fixed: float | None = positive("sigma", self.sigma) * SPREAD_PER_SIGMA
        elif auto:
            fixed = None
        else:
            fixed = positive("spread", self.spread)
        grid = None
        if self.spread_grid is not None:
            if fixed is not None:
                raise ConfigError("spread_grid: only used with spread='auto'; set spread='auto' or drop spread_grid")
            grid = positive_list("spread_grid", self.spread_grid, "spreads")
        factors = DEFAULT_GRID_FACTORS
        if self.spread_factors is not None:
            if fixed is not None:
                raise ConfigError("spread_factors: only used with spread='auto'; set spread='auto' or drop spread_factors")
            if grid is not None:
                raise ConfigError("spread_factors: given together with spread_grid; pass one of them")
            factors = positive_list("spread_factors", self.spread_factors, "multiples of the median distance")
        return _Params(fixed, grid, factors, ridge, ridge_factors)

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags

    # -- fit / predict -------------------------------------------------------------------------------

    def fit(self, X: ArrayLike, y: ArrayLike) -> "RBFNetworkRegressor":
        """Select the centres and solve the output layer.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features)
            Training inputs (e.g. characteristic values of sensor signals).
        y : array_like, shape (n_samples,) or (n_samples, n_outputs)
            Targets (forces in N).  Several outputs share one set of centres.

        Returns
        -------
        self
        """
        self._fit(X, y, None)
        return self

    @property
    def closed_form_folds(self) -> bool:
        """Whether :meth:`fit_folds` has a closed form: ``method="exact"`` with a ridge (fixed > 0 or ``"auto"``)."""
        return self.method == "exact" and (isinstance(self.ridge, str) or float(self.ridge) > 0)

    def fit_folds(self, X: ArrayLike, y: ArrayLike, folds: Sequence[ArrayLike]) -> list[NDArray[np.float64]]:
        """Fit on all rows, and predict each fold's rows from a layer that never saw their targets.

        The held-out predictions are those of *this* network (its input scaling,
        centres at every row, spread and ridge) with the fold's targets withheld
        from the output layer: exactly what refitting the layer on the other rows
        gives, computed from the one eigendecomposition of the fit
        (:func:`_eig_layer`).  The hyperparameters are the fit's own, chosen on
        all rows by LOO; the inputs of a fold are the centres of its own basis
        functions (they carry no target).  Only for :attr:`closed_form_folds`.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features)
        y : array_like, shape (n_samples,) or (n_samples, n_outputs)
        folds : sequence of int arrays
            Row indices into ``X``, each withheld on its own (folds of several
            k-fold repeats may overlap; together they need not cover ``X``).

        Returns
        -------
        list of ndarray
            Per fold, shape (len(fold),) or (len(fold), n_outputs) like ``y``: the
            held-out predictions in target units (NaN where a block is singular).

        Raises
        ------
        ConfigError
            The network has no closed form, or a fold is empty, all rows, repeats a row or leaves the rows.
        """
        if not self.closed_form_folds:
            raise ConfigError(
                f"fit_folds: needs method='exact' with a ridge > 0 or 'auto' (got method={self.method!r}, ridge={self.ridge!r}); "
                "refit per fold instead"
            )
        n = len(X)
        blocks = [np.asarray(f, dtype=np.intp).reshape(-1) for f in folds]
        for i, B in enumerate(blocks):
            if B.size == 0 or B.size >= n or B.min() < 0 or B.max() >= n or np.unique(B).size != B.size:
                raise ConfigError(f"fit_folds: fold {i} must hold distinct row indices in [0, {n}), at least one and not all; got {B.size}")
        return self._fit(X, y, blocks)

    def _fit(self, X: ArrayLike, y: ArrayLike, folds: list[NDArray[np.intp]] | None) -> list[NDArray[np.float64]]:
        """:meth:`fit`, and with ``folds`` the held-out predictions of :meth:`fit_folds`."""
        params = self._check_params()
        if _plain(X, (2,)) and _plain(y, (1, 2)) and len(X) == len(y):
            # What validate_data would record for such arrays (no feature names).
            self.n_features_in_ = X.shape[1]
            self.__dict__.pop("feature_names_in_", None)
        else:
            X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        one_d = y.ndim == 1
        T = y.reshape(len(y), -1)
        q = X.shape[0]

        if self.scale_inputs:
            in_scale, in_offset = minmax_scaling(X)
        else:
            in_scale, in_offset = np.ones(X.shape[1]), np.zeros(X.shape[1])
        if self.scale_targets:
            t_scale, t_offset = minmax_scaling(T)
        else:
            t_scale, t_offset = np.ones(T.shape[1]), np.zeros(T.shape[1])
        Xs = X * in_scale + in_offset
        Ts = T * t_scale + t_offset
        d2 = _squared_distances(Xs, Xs)
        np.fill_diagonal(d2, 0.0)

        auto = params.spread is None
        ridge_auto = params.ridge_factors is not None
        if auto:
            spreads = params.spread_grid
            if spreads is None:
                base = _median_distance(d2)
                spreads = base * params.spread_factors
        else:
            spreads = np.array([params.spread])

        max_neurons = q if self.max_centers is None else min(int(self.max_centers), q)
        nets = [self._fit_one(d2, Ts, float(s), max_neurons, params, want_loo=auto or ridge_auto, folds=folds) for s in spreads]
        if auto:
            loo = np.array([net.loo_mse for net in nets])
            finite = np.isfinite(loo)
            if finite.any():
                best = int(np.flatnonzero(finite)[np.argmin(loo[finite])])
            else:
                best = int(np.argmin(np.abs(np.log(spreads / np.median(spreads)))))
                warnings.warn(
                    f"spread='auto': no spread of the grid has a defined LOO error ({q} samples); "
                    f"using the middle spread {spreads[best]:.4g}",
                    EstimatorWarning,
                    stacklevel=2,
                )
            self.spread_grid_ = np.asarray(spreads, dtype=np.float64).copy()
            self.loo_mse_grid_ = loo
            net = nets[best]
        else:
            net = nets[0]
        if ridge_auto:
            if not auto and not math.isfinite(net.loo_mse):
                warnings.warn(
                    f"ridge='auto': no ridge of the grid has a defined LOO error ({q} samples); "
                    f"using the largest ridge {net.ridge:.4g}",
                    EstimatorWarning,
                    stacklevel=2,
                )
            self.ridge_grid_ = np.asarray(net.ridge_grid, dtype=np.float64)
            self.loo_mse_ridge_grid_ = np.asarray(net.ridge_loo, dtype=np.float64)
        if auto or ridge_auto:
            self.loo_mse_ = float(net.loo_mse)
        self.ridge_ = float(net.ridge)

        self.input_scale_ = in_scale
        self.input_offset_ = in_offset
        self.target_scale_ = t_scale
        self.target_offset_ = t_offset
        self.spread_ = net.spread
        self.sigma_ = net.spread / SPREAD_PER_SIGMA
        self.center_indices_ = np.asarray(net.centers, dtype=np.intp)
        self.n_centers_ = int(self.center_indices_.size)
        self.centers_ = X[self.center_indices_].copy()
        self._centers_scaled = Xs[self.center_indices_].copy()
        # Fold the target scaling into the output layer so that predict is one affine map.
        coef = (net.weights / t_scale).T  # (m, k)
        intercept = (net.bias - t_offset) / t_scale  # (m,)
        self.coef_ = coef[0].copy() if one_d else coef
        self.intercept_ = float(intercept[0]) if one_d else intercept
        self.mse_path_ = np.asarray(net.mse_path, dtype=np.float64)
        self.stop_reason_ = net.stop_reason
        if folds is None or net.fold_resid is None:
            return []
        # Held-out prediction = target − held-out residual, back in target units.
        preds = [T[B] - e / t_scale for B, e in zip(folds, net.fold_resid)]
        return [p[:, 0].copy() for p in preds] if one_d else preds

    def _fit_one(
        self,
        d2: NDArray[np.float64],
        T: NDArray[np.float64],
        spread: float,
        max_neurons: int,
        params: _Params,
        *,
        want_loo: bool,
        folds: Sequence[NDArray[np.intp]] | None = None,
    ) -> _Network:
        """Centres and output layer at one spread (the ridge resolved when ``"auto"``).

        With ``folds`` (only for :attr:`closed_form_folds` networks) the layer also
        carries each block's held-out residuals.
        """
        Phi = np.exp(d2 * (-_LN2 / spread**2))
        q = T.shape[0]
        factors = params.ridge_factors
        if self.method == "exact":
            mse0 = float(np.mean((T - T.mean(axis=0)) ** 2))
            centers = np.arange(q)
            if factors is None and params.ridge == 0.0:
                # The interpolating limit: truncated-SVD minimum-norm layer (see the module docstring).
                bias, W, mse, loo = _dense_layer(Phi, T, 0.0, want_loo=want_loo)
                return _Network(spread, centers, bias, W, np.array([mse0, mse]), "exact", loo, 0.0)
            ridges = np.array([params.ridge]) if factors is None else factors * float(np.einsum("ij,ij->", Phi, Phi))
            best, bias, W, mse, press, fold_resid = _eig_layer(Phi, T, ridges, want_loo=want_loo, folds=folds)
            grid = None if factors is None else ridges
            return _Network(
                spread, centers, bias, W, np.array([mse0, mse]), "exact", float(press[best]), float(ridges[best]),
                grid, None if factors is None else press, fold_resid,
            )
        # The selection does not depend on the ridge; with "auto" it (and the goal) is unpenalised.
        ridge = 0.0 if factors is not None else params.ridge
        idx, path, bias, W, loo, reason = _forward_select(
            Phi,
            T,
            ols=self.method == "ols",
            max_neurons=max_neurons,
            goal=float(self.goal),
            ridge=ridge,
            want_loo=want_loo and factors is None,
        )
        if factors is None:
            return _Network(spread, idx, bias, W, path, reason, loo, ridge)
        A = Phi[:, idx]
        ridges = factors * float(np.einsum("ij,ij->", A, A)) if idx.size else factors.copy()
        press = _dense_press(A, T, ridges) if idx.size else np.full(ridges.size, math.nan)
        best = _best_ridge(press, ridges)
        if idx.size:
            bias, W, _, _ = _dense_layer(A, T, float(ridges[best]), want_loo=False)
        return _Network(spread, idx, bias, W, path, reason, float(press[best]), float(ridges[best]), ridges, press)

    def _basis(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return gaussian_basis(X * self.input_scale_ + self.input_offset_, self._centers_scaled, self.spread_)

    def transform_basis(self, X: ArrayLike) -> NDArray[np.float64]:
        """Hidden-layer outputs of the fitted network.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features_in_)

        Returns
        -------
        ndarray, shape (n_samples, n_centers_)
            Basis values in [0, 1]; ``predict(X) == transform_basis(X) @ coef_.T + intercept_``.
        """
        return self._basis(self._check_X(X))

    def _check_X(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` checked against the fit (validate_data, skipped for a plain array of the fitted width)."""
        check_is_fitted(self)
        if _plain(X, (2,)) and X.shape[1] == self.n_features_in_ and not hasattr(self, "feature_names_in_"):  # type: ignore[union-attr]
            return X  # type: ignore[return-value]
        return validate_data(self, X, reset=False, dtype=np.float64)

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Estimate the targets.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features_in_)

        Returns
        -------
        ndarray, shape (n_samples,) or (n_samples, n_outputs)
            In target units; 1-D when the network was fitted on a 1-D ``y``.
        """
        return self._basis(self._check_X(X)) @ np.asarray(self.coef_).T + self.intercept_
