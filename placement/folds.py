"""Folds that can score every target: checked before the search, stratified only where needed.

The MRE of a force counts only the test conditions whose ``|F|`` exceeds
``mre_threshold · max|F|`` of the training rows (``placement.metrics``).  A fold
(or a validation block) without such a condition leaves that force's MRE
undefined, so every trial fails ("no usable feature for a target") and the
front comes out empty.  :func:`checked_splits` finds this before the search:

1. the folds the study seed gives (``placement.designs.splits``) are kept as
   they are when every fold holds at least :data:`MIN_SCORED` such conditions
   per target — so every study that ran before keeps its numbers exactly;
2. otherwise the folds are drawn again, stratified on the force magnitude
   (scikit-learn ``StratifiedKFold`` / ``StratifiedShuffleSplit`` on ``|F|``
   binned at the threshold and above it, seeded from the same study seed);
3. if that fails too, the study is refused in one line naming the fix.

The validation block is drawn once from its own stream and is only checked
(:func:`check_validation`).

With several tires of one's own (``Signals.tires`` grouping the conditions), the
validation block holds out whole tires (:func:`tire_block`, scikit-learn
``GroupShuffleSplit``) and the pool's splits never cut a tire
(:func:`group_splits`: ``GroupKFold`` with shuffled tire order, or
``GroupShuffleSplit``); step 2 is then ``StratifiedGroupKFold``.  The pool score
is thereby the error on tires the fit never saw.
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np

from .errors import ConfigError

__all__ = ["MIN_SCORED", "scored_counts", "checked_splits", "check_validation", "tire_block", "group_splits"]

#: Test conditions above the MRE threshold a fold needs per target for a defined MRE.
MIN_SCORED = 1

Split = tuple[np.ndarray, np.ndarray]


def _above(y: np.ndarray, reference: np.ndarray, threshold: float) -> np.ndarray:
    """Boolean ``[rows, targets]``: ``|y| > threshold · max|reference|`` (the MRE's own test)."""
    ref = np.max(np.abs(reference), axis=0) if reference.size else np.zeros(y.shape[1])
    return np.abs(y) > threshold * ref


def scored_counts(y: np.ndarray, splits: Sequence[Split], threshold: float) -> np.ndarray:
    """Conditions each split's test rows score per target, ``[n_splits, n_targets]`` int.

    Parameters
    ----------
    y : ndarray, shape (n, n_targets)
        The targets of the rows the split indices refer to (N).
    splits : sequence of (train, test)
    threshold : float
        ``mre_threshold`` (fraction of the largest training ``|F|``).
    """
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    return np.array([_above(y[test], y[train], threshold).sum(axis=0) for train, test in splits], dtype=int).reshape(len(splits), y.shape[1])


def _ok(counts: np.ndarray) -> bool:
    return bool(counts.size == 0 or counts.min() >= MIN_SCORED)


def _labels(y: np.ndarray, threshold: float, n_folds: int) -> np.ndarray:
    """Stratification labels: the scarcest target's ``|F|`` binned at the threshold and, above it, by quantile."""
    above = _above(y, y, threshold)
    j = int(np.argmin(above.sum(axis=0)))
    mag = np.abs(y[:, j])
    labels = np.zeros(len(y), dtype=int)
    up = above[:, j]
    n_up = int(up.sum())
    n_bins = max(1, min(3, n_up // max(1, n_folds)))
    if n_up:
        edges = np.quantile(mag[up], np.linspace(0, 1, n_bins + 1)[1:-1]) if n_bins > 1 else np.array([])
        labels[up] = 1 + np.searchsorted(edges, mag[up], side="right")
    return labels


def tire_block(groups: np.ndarray, fraction: float, *, seed: int, hold_out: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Split conditions once into a search pool and a validation block of whole tires.

    Parameters
    ----------
    groups : ndarray of str, shape (n,)
        Each condition's tire label.
    fraction : float
        Share of the *tires* held out, in [0, 1): ``round(fraction · n_tires)``,
        at least one when ``fraction > 0``, at most ``n_tires − 1``; 0 holds out none.
    seed : int
        The study's validation stream (``GroupShuffleSplit``'s ``random_state``).
    hold_out : sequence of str, optional
        The tires to hold out, instead of a seeded choice.

    Returns
    -------
    pool, validation : ndarray of int64
        Sorted, disjoint row indices covering ``range(n)``; no tire in both.

    Raises
    ------
    ConfigError
        An unknown tire in ``hold_out`` (naming the known ones), or every tire held out.
    """
    from sklearn.model_selection import GroupShuffleSplit

    groups = np.asarray(groups).astype(str)
    labels = list(dict.fromkeys(groups.tolist()))
    rows = np.arange(len(groups), dtype=np.int64)
    if hold_out is not None:
        unknown = [t for t in hold_out if t not in labels]
        if unknown:
            raise ConfigError(f"evaluation.validation.hold_out: unknown tire {unknown[0]!r}; the tires are {labels}")
        val = np.isin(groups, list(hold_out))
        if val.all():
            raise ConfigError(f"evaluation.validation.hold_out: holds out every tire ({labels}); leave at least one to search on")
        return rows[~val], rows[val]
    if fraction == 0:
        return rows, rows[:0]
    n_val = min(max(1, int(round(float(fraction) * len(labels)))), len(labels) - 1)
    pool, val = next(GroupShuffleSplit(n_splits=1, test_size=n_val, random_state=int(seed) % 2**32).split(rows, groups=groups))
    return np.sort(pool).astype(np.int64), np.sort(val).astype(np.int64)


def group_splits(groups: np.ndarray, *, kind: str, n_folds: int, n_repeats: int, test_fraction: float, seed: int) -> list[Split]:
    """The pool's (train, test) splits, every tire wholly on one side.

    ``kfold``: per repeat, scikit-learn ``GroupKFold(shuffle=True)`` (the tires in
    a seeded order, cut into ``n_folds`` near-equal numbers of tires; the
    deterministic size-balanced ``GroupKFold`` would repeat itself); ``holdout``:
    ``GroupShuffleSplit`` with ``test_fraction`` of the tires.  Seeds come from
    ``seed`` (the evaluation stream), one per repeat.

    Raises
    ------
    ConfigError
        More folds than the pool has tires, or a hold-out of fewer than two tires.
    """
    from sklearn.model_selection import GroupKFold, GroupShuffleSplit

    groups = np.asarray(groups).astype(str)
    n_tires = len(np.unique(groups))
    x = np.zeros((len(groups), 1))
    rng = np.random.default_rng([int(seed), 23])  # the study seed, a stream of its own
    if kind == "kfold":
        if n_folds > n_tires:
            raise ConfigError(
                f"evaluation.n_folds: {n_folds} folds for {n_tires} tires in the search pool (a fold holds out whole tires); "
                f"use n_folds: {n_tires} or fewer, add tires, or use evaluation.validation.by: condition"
            )
        out: list[Split] = []
        for _ in range(n_repeats):
            cv = GroupKFold(n_splits=n_folds, shuffle=True, random_state=int(rng.integers(2**31 - 1)))
            out += [(np.sort(tr).astype(np.intp), np.sort(te).astype(np.intp)) for tr, te in cv.split(x, groups=groups)]
        return out
    if n_tires < 2:
        raise ConfigError(
            f"evaluation.split: a hold-out inside the search pool needs two tires there, got {n_tires}; "
            "add tires, or use evaluation.validation.by: condition"
        )
    n_test = min(max(1, int(round(float(test_fraction) * n_tires))), n_tires - 1)
    cv = GroupShuffleSplit(n_splits=n_repeats, test_size=n_test, random_state=int(rng.integers(2**31 - 1)))
    return [(np.sort(tr).astype(np.intp), np.sort(te).astype(np.intp)) for tr, te in cv.split(x, groups=groups)]


def _stratified(
    y: np.ndarray, *, kind: str, n_folds: int, n_repeats: int, test_fraction: float, seed: int, threshold: float, groups: np.ndarray | None = None
) -> list[Split]:
    from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold, StratifiedShuffleSplit

    n = len(y)
    labels = _labels(y, threshold, n_folds)
    rng = np.random.default_rng([int(seed), 22])  # the same study seed, a stream of its own
    out: list[Split] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "the least populated class has only k members": expected here
        for _ in range(n_repeats):
            state = int(rng.integers(2**31 - 1))
            if groups is not None:
                # Whole tires per fold, balanced on |F|; a hold-out takes the first of 1/test_fraction folds.
                k = n_folds if kind == "kfold" else max(2, int(round(1.0 / float(test_fraction))))
                try:
                    parts = list(StratifiedGroupKFold(n_splits=k, shuffle=True, random_state=state).split(np.zeros((n, 1)), labels, groups))
                except ValueError:
                    return []
                parts = parts if kind == "kfold" else parts[:1]
                out += [(np.sort(train).astype(np.intp), np.sort(test).astype(np.intp)) for train, test in parts]
                continue
            if kind == "kfold":
                cv = StratifiedKFold(n_splits=n_folds, shuffle=True, random_state=state)
            else:
                n_test = min(max(1, int(round(float(test_fraction) * n))), n - 1)
                cv = StratifiedShuffleSplit(n_splits=1, test_size=n_test, random_state=state)
            try:
                parts = list(cv.split(np.zeros((n, 1)), labels))
            except ValueError:
                return []
            out += [(np.sort(train).astype(np.intp), np.sort(test).astype(np.intp)) for train, test in parts]
    return out


def checked_splits(
    y: np.ndarray,
    splits: list[Split],
    *,
    targets: Sequence[str],
    kind: str,
    n_folds: int,
    n_repeats: int,
    test_fraction: float,
    seed: int,
    threshold: float,
    groups: np.ndarray | None = None,
) -> tuple[list[Split], bool]:
    """The pool's splits, unchanged when each scores every target; else stratified; else refused.

    Parameters
    ----------
    y : ndarray, shape (n_pool, n_targets)
        The pool's targets, in pool order (the indices of ``splits``).
    splits : list of (train, test)
        ``placement.designs.splits`` of the pool.
    targets : sequence of str
        The targets' names, for the message.
    kind, n_folds, n_repeats, test_fraction, seed
        As given to ``placement.designs.splits``.
    threshold : float
        ``evaluation.mre_threshold``.
    groups : ndarray of str, optional
        The pool's tire labels when its splits group by tire: the stratified
        folds then keep every tire whole (``StratifiedGroupKFold``).

    Returns
    -------
    splits, stratified : list of (train, test), bool
        ``stratified`` is True when the study seed's plain folds were replaced.

    Raises
    ------
    ConfigError
        Not even stratified folds give every fold a condition above the threshold
        for every target; the message names the fix.
    """
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    counts = scored_counts(y, splits, threshold)
    if _ok(counts):
        return splits, False
    again = _stratified(y, kind=kind, n_folds=n_folds, n_repeats=n_repeats, test_fraction=test_fraction, seed=seed, threshold=threshold, groups=groups)
    if again and _ok(scored_counts(y, again, threshold)):
        return again, True
    i, j = np.unravel_index(int(np.argmin(counts)), counts.shape)
    force = targets[j] if j < len(targets) else f"target {j}"
    n_up = int(_above(y, y, threshold)[:, j].sum())
    if n_up == 0:
        raise ConfigError(
            f"evaluation: none of the {len(y)} search-pool conditions has |{force}| above mre_threshold ({threshold:g} × the largest |{force}|), "
            f"so no fold can score {force}; add conditions that load {force}, or drop it from the study's targets"
        )
    where = f"fold {i % max(1, n_folds) + 1} of {n_folds}" if kind == "kfold" else "the hold-out test rows"
    fewer = f"evaluation.n_folds: {max(2, min(n_up, n_folds - 1))} (at least 2), " if kind == "kfold" and n_up >= 2 and n_folds > 2 else ""
    raise ConfigError(
        f"evaluation: {where} of the search pool holds no condition with |{force}| above mre_threshold "
        f"({threshold:g} × the largest |{force}|), even stratified on |{force}| ({n_up} of {len(y)} pool conditions are above it); "
        f"use {fewer}more conditions, or a lower evaluation.mre_threshold"
    )


def check_validation(y_pool: np.ndarray, y_val: np.ndarray, *, targets: Sequence[str], threshold: float) -> None:
    """Refuse a validation block without a condition above the MRE threshold for some target.

    Raises
    ------
    ConfigError
        The validated MRE of that target would be undefined for every set.
    """
    if not len(y_val):
        return
    y_pool = np.asarray(y_pool, dtype=float).reshape(len(y_pool), -1)
    y_val = np.asarray(y_val, dtype=float).reshape(len(y_val), -1)
    counts = _above(y_val, y_pool, threshold).sum(axis=0)
    for j, c in enumerate(counts):
        if c < MIN_SCORED:
            force = targets[j] if j < len(targets) else f"target {j}"
            raise ConfigError(
                f"evaluation: the validation block ({len(y_val)} conditions) holds no condition with |{force}| above mre_threshold "
                f"({threshold:g} × the largest |{force}| of the pool); use more conditions, a larger evaluation.validation_fraction, "
                "or a lower evaluation.mre_threshold"
            )
