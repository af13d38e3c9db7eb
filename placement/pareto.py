"""The one non-dominated filter (all objectives minimised).

Row ``j`` dominates row ``i`` when it is no worse in every objective and
strictly better in one.  Two rules for identical rows, because two callers
need different ones:

``duplicates="first"``
    Of a group of identical non-dominated rows only the first (lowest index)
    is kept: the local-search sampler expands each point of its front once.
``duplicates="all"``
    Identical rows do not dominate each other, so all stay: the reports'
    front, whose rows are already distinct sets.

Two objectives without NaN take a sort (O(n log n)); any other input the
pairwise comparison (O(n²)), which gives the same answer where both apply.
NaN compares false, so a row with NaN never dominates and is never dominated.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

__all__ = ["non_dominated_mask"]

Duplicates = Literal["first", "all"]


def non_dominated_mask(points: np.ndarray, *, duplicates: Duplicates = "first") -> np.ndarray:
    """Rows of ``points`` that no other row dominates.

    Parameters
    ----------
    points : ndarray, shape (n, m)
        Objective vectors (±inf allowed), in the objectives' own units.
    duplicates : {"first", "all"}
        Of identical non-dominated rows keep the first only, or all.

    Returns
    -------
    ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        ``duplicates`` is neither rule; or, for ``"all"``, ``points`` is not two-dimensional.
    """
    if duplicates not in ("first", "all"):
        raise ValueError(f"duplicates: expected 'first' or 'all', got {duplicates!r}")
    p = np.asarray(points, dtype=float)
    if duplicates == "all":
        if p.ndim != 2:
            raise ValueError(f"points: expected shape (n, m), got {p.shape}")
        if len(p) == 0:
            return np.zeros(0, dtype=bool)
        if p.shape[1] == 2:
            return _sweep_keep_ties(p)
        return _pairwise(p, keep_ties=True)
    if len(p) == 0:  # no row: nothing to reshape (an empty row count has no column count)
        return np.zeros(0, dtype=bool)
    p = p.reshape(len(p), -1)
    if p.shape[1] == 2 and not np.isnan(p).any():
        return _sweep_first(p)
    return _pairwise(p, keep_ties=False)


def _sweep_first(p: np.ndarray) -> np.ndarray:
    """Two NaN-free objectives, first of identical rows kept, by one sort.

    Sorted by (first, second, index), every row before a row is no worse in the
    first objective; so a row is kept exactly when each row before it has a
    larger second objective.  One that does not either dominates it or is an
    identical row of lower index.
    """
    n = len(p)
    order = np.lexsort((np.arange(n), p[:, 1], p[:, 0]))
    b = p[order, 1]
    # the first sorted row has no row before it (an inf sentinel would drop it when its own value is inf)
    kept = np.ones(n, dtype=bool)
    kept[1:] = np.minimum.accumulate(b)[:-1] > b[1:]
    keep = np.zeros(n, dtype=bool)
    keep[order] = kept
    return keep


def _sweep_keep_ties(p: np.ndarray) -> np.ndarray:
    """Two objectives, identical rows all kept, by one sort (finite values).

    Sorted by the first objective, then the second: a row is dominated iff an
    earlier row has a strictly smaller second value, or an equal second value
    with a strictly smaller first value.
    """
    n = len(p)
    order = np.lexsort((p[:, 1], p[:, 0]))
    keep = np.zeros(n, dtype=bool)
    best = math.inf
    best_first = math.inf
    for i in order:
        c, e = p[i]
        if e < best:
            keep[i] = True
            best, best_first = e, c
        elif e == best and c == best_first:
            keep[i] = True
    return keep


def _pairwise(p: np.ndarray, *, keep_ties: bool) -> np.ndarray:
    """Any number of objectives by pairwise comparison; NaN never dominates."""
    if keep_ties:
        le = (p[None, :, :] <= p[:, None, :]).all(axis=2)
        lt = (p[None, :, :] < p[:, None, :]).any(axis=2)
        return ~(le & lt).any(axis=1)
    keep = np.ones(len(p), dtype=bool)
    for i in range(len(p)):
        if not keep[i]:
            continue
        dominated = np.all(p <= p[i], axis=1) & np.any(p < p[i], axis=1)
        if dominated.any():
            keep[i] = False
            continue
        # an exact duplicate of an earlier kept row adds nothing
        same = np.all(p == p[i], axis=1)
        same[: i + 1] = False
        keep[same] = False
    return keep
