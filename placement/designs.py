"""Training data designs: which operating conditions the force estimator learns from.

Two designs are shipped, selected by name through :data:`DESIGNS` /
:func:`make_design`; both return a DataFrame with the columns of
``names.CONDITION_COLUMNS`` (one row per condition) that
``TireModel().simulate`` or an FE batch run takes.

``paper`` (:func:`paper_design`)
    The reference paper's data set (Zhang et al. 2025, §4.3): 100 conditions, half
    pure longitudinal slip with the slip ratio over (0, 25 %], half pure slip
    angle over (0, 15°], everything else at the rated point (4821 N, 0.24 MPa,
    70 km/h, μ = 0.8).  The paper does not list the individual points; an FE
    study is normally run on an evenly spaced grid, so by default the points are
    ``max · k / n_half`` for ``k = 1 … n_half`` (deterministic, no seed).  Exact
    zero slip is *excluded* by default: it would appear in both halves (two
    identical free-rolling runs) and its zero forces make a relative error
    undefined.  ``include_zero=True`` adds the free-rolling point once, as the
    first row of the longitudinal half.  With a ``seed`` every grid point is
    instead drawn uniformly inside its grid cell (stratified, "jittered"
    sampling), which keeps the coverage but breaks the grid's aliasing with
    periodic features.

``extended`` (:func:`extended_design`)
    Combined slip and varying load, pressure, speed and friction, from a
    scrambled Sobol' sequence (default) or a Latin hypercube (``scipy.stats.qmc``),
    scaled to :data:`EXTENDED_RANGES`.  The default ranges and why:

    ==================  ================  ==================================================
    column              range             reason
    ==================  ================  ==================================================
    ``slip_ratio``      [-0.15, 0.15]     braking and driving, past the brush-model peak of
                                          ``Fx`` (≈ 0.12 at the rated point) into sliding
    ``slip_angle_deg``  [-10, 10]         both cornering directions (the left/right
                                          asymmetry must be learnt both ways), up to near
                                          saturation (≈ 13° at rated load, μ = 0.8)
    ``load_N``          [2500, 7000]      ≈ 0.5–1.45 × rated 4821 N: unladen corner to a
                                          laden car under load transfer
    ``pressure_MPa``    [0.20, 0.28]      ±0.04 MPa around rated 0.24 MPa: the span a
                                          TPMS warning threshold allows
    ``speed_kmh``       [30, 120]         urban to motorway (a ±500 g crown
                                          accelerometer clips above ≈ 95 km/h; the
                                          measurement step counts it)
    ``friction``        [0.4, 1.0]        wet to dry asphalt
    ==================  ================  ==================================================

    A Sobol' sequence keeps its balance properties only for sizes that are powers
    of two; other sizes take the first ``n`` points of the next power of two
    (still low-discrepancy, no warning).

Splits (:func:`splits`) are repeated random hold-out splits (the paper's 80/20) or
k-fold cross-validation, all from one seeded generator.
"""

from __future__ import annotations

import inspect
import math
from typing import Callable, Mapping

import numpy as np
import pandas as pd
from scipy.stats import qmc

from .errors import ConfigError
from .names import CONDITION_COLUMNS, RATED_CONDITIONS

__all__ = [
    "PAPER_MAX_SLIP_RATIO",
    "PAPER_MAX_SLIP_ANGLE_DEG",
    "EXTENDED_RANGES",
    "paper_design",
    "extended_design",
    "splits",
    "validation_block",
    "DESIGNS",
    "make_design",
]

#: Largest slip ratio of the paper's training data (§4.3: "a maximum slip ratio of 25 %").
PAPER_MAX_SLIP_RATIO = 0.25
#: Largest slip angle of the paper's training data, degrees (§4.3).
PAPER_MAX_SLIP_ANGLE_DEG = 15.0

#: Default ranges (low, high) of :func:`extended_design`; see the module docstring.
EXTENDED_RANGES: dict[str, tuple[float, float]] = {
    "slip_ratio": (-0.15, 0.15),
    "slip_angle_deg": (-10.0, 10.0),
    "load_N": (2500.0, 7000.0),
    "pressure_MPa": (0.20, 0.28),
    "speed_kmh": (30.0, 120.0),
    "friction": (0.4, 1.0),
}

Split = tuple[np.ndarray, np.ndarray]


def _check_int(value: object, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < minimum:
        raise ConfigError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def _grid(n: int, maximum: float, *, rng: np.random.Generator | None) -> np.ndarray:
    """``n`` points on (0, maximum]: cell right edges, or one uniform draw per cell."""
    k = np.arange(1, n + 1, dtype=float)
    if rng is None:
        return maximum * k / n
    return maximum * (k - rng.uniform(0.0, 1.0, n)) / n


def paper_design(
    n: int = 100,
    *,
    max_slip_ratio: float = PAPER_MAX_SLIP_RATIO,
    max_slip_angle_deg: float = PAPER_MAX_SLIP_ANGLE_DEG,
    include_zero: bool = False,
    seed: int | None = None,
) -> pd.DataFrame:
    """The paper's training conditions: pure longitudinal slip, then pure slip angle.

    Parameters
    ----------
    n : int
        Number of conditions, >= 2; ``ceil(n / 2)`` pure longitudinal slip rows
        first, then ``floor(n / 2)`` pure slip angle rows.
    max_slip_ratio : float
        Largest slip ratio (driving), dimensionless; the paper's 0.25.
    max_slip_angle_deg : float
        Largest slip angle in degrees; the paper's 15.
    include_zero : bool
        Put the free-rolling point (zero slip) once, as the first row; the
        longitudinal half then spans [0, max] evenly and the angle half (0, max].
    seed : int or None
        None: evenly spaced, deterministic.  An integer: one uniform draw per grid
        cell (stratified random), reproducible from the seed.

    Returns
    -------
    DataFrame, shape (n, 6)
        Columns ``names.CONDITION_COLUMNS``; load, pressure, speed and friction at
        ``names.RATED_CONDITIONS``.

    Raises
    ------
    ConfigError
        ``n < 2`` or a non-positive maximum.
    """
    n = _check_int(n, "paper_design.n", 2)
    for name, value in (("max_slip_ratio", max_slip_ratio), ("max_slip_angle_deg", max_slip_angle_deg)):
        if not (np.isfinite(value) and value > 0):
            raise ConfigError(f"paper_design.{name}: expected a positive number, got {value!r}")
    rng = None if seed is None else np.random.default_rng(seed)
    n_long = (n + 1) // 2
    n_lat = n - n_long
    if include_zero:
        # Zero plus n_long - 1 points on (0, max]: the grid spacing becomes max/(n_long-1).
        slip = np.concatenate([[0.0], _grid(n_long - 1, max_slip_ratio, rng=rng)]) if n_long > 1 else np.zeros(1)
    else:
        slip = _grid(n_long, max_slip_ratio, rng=rng)
    angle = _grid(n_lat, max_slip_angle_deg, rng=rng)
    rows = pd.DataFrame({c: np.full(n, RATED_CONDITIONS[c]) for c in CONDITION_COLUMNS})
    rows.loc[: n_long - 1, "slip_ratio"] = slip
    rows.loc[n_long:, "slip_angle_deg"] = angle
    return rows


def _ranges(ranges: Mapping[str, tuple[float, float] | float] | None) -> dict[str, tuple[float, float]]:
    out = dict(EXTENDED_RANGES)
    for column, spec in (ranges or {}).items():
        if column not in CONDITION_COLUMNS:
            raise ConfigError(f"extended_design.ranges: unknown column {column!r}; valid: {list(CONDITION_COLUMNS)}")
        try:
            if np.ndim(spec) == 0:
                low = high = float(spec)  # type: ignore[arg-type]
            else:
                low, high = (float(v) for v in spec)  # type: ignore[union-attr]
        except (TypeError, ValueError):
            raise ConfigError(
                f"extended_design.ranges.{column}: expected (low, high) or one fixed value, got {spec!r}"
            ) from None
        if not (np.isfinite(low) and np.isfinite(high)) or low > high:
            raise ConfigError(f"extended_design.ranges.{column}: need finite low <= high, got ({low}, {high})")
        out[column] = (low, high)
    for column in ("load_N", "pressure_MPa", "speed_kmh", "friction"):
        if out[column][0] <= 0:
            raise ConfigError(f"extended_design.ranges.{column}: must stay positive, got low = {out[column][0]}")
    if max(abs(v) for v in out["slip_angle_deg"]) >= 90:
        raise ConfigError("extended_design.ranges.slip_angle_deg: must lie inside (-90, 90) degrees")
    if out["slip_ratio"][0] <= -1:
        raise ConfigError("extended_design.ranges.slip_ratio: must stay above -1 (a locked wheel)")
    return out


def extended_design(
    n: int = 200,
    *,
    ranges: Mapping[str, tuple[float, float] | float] | None = None,
    method: str = "sobol",
    seed: int = 0,
) -> pd.DataFrame:
    """Combined-slip conditions with varying load, pressure, speed and friction.

    Parameters
    ----------
    n : int
        Number of conditions, >= 2.
    ranges : mapping, optional
        Overrides of :data:`EXTENDED_RANGES`, ``{column: (low, high)}``; a single
        number fixes that column.  Units as in the column names (slip ratio –,
        slip angle °, load N, pressure MPa, speed km/h, friction –).
    method : {"sobol", "lhs"}
        Scrambled Sobol' sequence or Latin hypercube.
    seed : int
        Seed of the scrambling / permutation.

    Returns
    -------
    DataFrame, shape (n, 6)
        Columns ``names.CONDITION_COLUMNS``.

    Raises
    ------
    ConfigError
        Bad size, method, or range (names the key).
    """
    n = _check_int(n, "extended_design.n", 2)
    bounds = _ranges(ranges)
    rng = np.random.default_rng(seed)
    d = len(CONDITION_COLUMNS)
    if method == "sobol":
        sampler = qmc.Sobol(d, scramble=True, rng=rng)
        unit = sampler.random_base2(max(1, math.ceil(math.log2(n))))[:n]
    elif method == "lhs":
        unit = qmc.LatinHypercube(d, scramble=True, rng=rng).random(n)
    else:
        raise ConfigError(f"extended_design.method: unknown {method!r}; use 'sobol' or 'lhs'")
    low = np.array([bounds[c][0] for c in CONDITION_COLUMNS])
    high = np.array([bounds[c][1] for c in CONDITION_COLUMNS])
    return pd.DataFrame(low + unit * (high - low), columns=list(CONDITION_COLUMNS))


def splits(
    n: int,
    *,
    kind: str = "holdout",
    test_fraction: float = 0.2,
    n_repeats: int = 1,
    n_folds: int = 5,
    seed: int = 0,
) -> list[Split]:
    """Train/test index pairs over ``n`` conditions.

    Parameters
    ----------
    n : int
        Number of conditions, >= 2.
    kind : {"holdout", "kfold"}
        ``holdout``: ``n_repeats`` independent random splits with
        ``round(test_fraction · n)`` test rows (at least 1, leaving at least 1 to
        train).  ``kfold``: ``n_repeats`` shuffles, each cut into ``n_folds``
        folds of near-equal size; every row is tested once per repeat.
    test_fraction : float
        In (0, 1); holdout only.
    n_repeats : int
        >= 1.
    n_folds : int
        In [2, n]; kfold only.
    seed : int
        Seed of the one generator that draws every permutation.

    Notes
    -----
    A study across the tire line (``data.tires``) simulates every condition on its own
    tire, so a fold that holds out conditions holds out their tires: the pool score is
    already the error on tires the network never saw, which is what a new tire of the
    line gets.  The nominal study's conditions all lie on one tire.

    Returns
    -------
    list of (train_idx, test_idx)
        Sorted int64 index arrays, disjoint, covering ``range(n)`` together;
        ``n_repeats`` pairs (holdout) or ``n_repeats · n_folds`` pairs (kfold).
    """
    n = _check_int(n, "splits.n", 2)
    n_repeats = _check_int(n_repeats, "splits.n_repeats", 1)
    rng = np.random.default_rng(seed)
    out: list[Split] = []
    if kind == "holdout":
        if not (0.0 < float(test_fraction) < 1.0):
            raise ConfigError(f"splits.test_fraction: expected a number in (0, 1), got {test_fraction!r}")
        n_test = min(max(1, int(round(float(test_fraction) * n))), n - 1)
        for _ in range(n_repeats):
            perm = rng.permutation(n)
            out.append((np.sort(perm[n_test:]), np.sort(perm[:n_test])))
    elif kind == "kfold":
        n_folds = _check_int(n_folds, "splits.n_folds", 2)
        if n_folds > n:
            raise ConfigError(f"splits.n_folds: {n_folds} folds for {n} conditions; use at most {n}")
        for _ in range(n_repeats):
            perm = rng.permutation(n)
            for fold in np.array_split(perm, n_folds):
                mask = np.ones(n, dtype=bool)
                mask[fold] = False
                out.append((np.flatnonzero(mask), np.sort(fold)))
    else:
        raise ConfigError(f"splits.kind: unknown {kind!r}; use 'holdout' or 'kfold'")
    return out


def validation_block(n: int, fraction: float, *, seed: int | np.random.SeedSequence) -> tuple[np.ndarray, np.ndarray]:
    """Split ``n`` conditions once into a search pool and a validation block.

    Parameters
    ----------
    n : int
        Number of conditions.
    fraction : float
        Share held out for validation, in [0, 1); 0 gives an empty block.  The
        block has ``round(fraction · n)`` conditions, at least one when
        ``fraction > 0``.
    seed : int or SeedSequence
        The study's validation stream (never the one of the search's splits).
        With one tire per condition (``data.tires``) the block's tires are tires the
        pool never saw.

    Returns
    -------
    pool, validation : ndarray of int64
        Sorted, disjoint row indices covering ``range(n)``.
    """
    n = _check_int(n, "validation_block.n", 1)
    if not (0.0 <= float(fraction) < 1.0):
        raise ConfigError(f"evaluation.validation_fraction: expected a fraction in [0, 1), got {fraction!r}")
    n_val = 0 if fraction == 0 else min(max(1, int(round(float(fraction) * n))), n - 1)
    perm = np.random.default_rng(seed).permutation(n)
    return np.sort(perm[n_val:]).astype(np.int64), np.sort(perm[:n_val]).astype(np.int64)


#: Registry of training designs by name (the study file's ``design.name``).
DESIGNS: dict[str, Callable[..., pd.DataFrame]] = {
    "paper": paper_design,
    "extended": extended_design,
}


def make_design(name: str, **kwargs: object) -> pd.DataFrame:
    """The conditions of the design registered as ``name``, with its keyword options.

    Raises
    ------
    ConfigError
        Unknown name, or an option the design does not take.
    """
    try:
        factory = DESIGNS[name]
    except KeyError:
        raise ConfigError(f"design: unknown name {name!r}; valid: {sorted(DESIGNS)}") from None
    accepted = [k for k, v in inspect.signature(factory).parameters.items() if v.kind is not v.VAR_KEYWORD]
    unknown = [k for k in kwargs if k not in accepted]
    if unknown:
        raise ConfigError(f"design.{name}: unknown option {unknown[0]!r}; valid: {accepted}")
    return factory(**kwargs)
