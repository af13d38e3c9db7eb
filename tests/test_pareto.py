"""The one non-dominated filter (placement.pareto), against its definition."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement import pareto


def _brute(p: np.ndarray, *, keep_ties: bool) -> list[bool]:
    """O(n²) by the definition: no row dominates it (and, unless ties are kept, no earlier row equals it)."""
    n = len(p)
    return [
        not any(bool(np.all(p[j] <= p[i]) and np.any(p[j] < p[i])) for j in range(n))
        and (keep_ties or not any(bool(np.all(p[j] == p[i])) for j in range(i)))
        for i in range(n)
    ]


def _front_by_definition(p: np.ndarray) -> list[bool]:
    """Row by row: no row dominates it, and no earlier row is identical to it."""
    return _brute(p, keep_ties=False)


# few distinct values, so ties in one objective and whole duplicate rows are common;
# -0.0 equals 0.0, and ±inf are finite enough to compare
_OBJECTIVE_VALUES = st.sampled_from([0.0, -0.0, 1.0, 2.0, 2.5, 3.0, math.inf, -math.inf])


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_OBJECTIVE_VALUES, _OBJECTIVE_VALUES), max_size=30))
def test_two_objective_front_by_sorting_equals_the_pairwise_one(rows: list[tuple[float, float]]) -> None:
    p = np.array(rows, dtype=float).reshape(-1, 2)
    fast = pareto.non_dominated_mask(p)
    np.testing.assert_array_equal(fast, pareto._pairwise(p, keep_ties=False))
    np.testing.assert_array_equal(fast, _front_by_definition(p))


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(_OBJECTIVE_VALUES, _OBJECTIVE_VALUES, _OBJECTIVE_VALUES, st.sampled_from([0.0, 1.0, math.nan])), max_size=20), st.sampled_from([1, 2, 3]))
def test_front_of_three_objectives_or_with_nan_is_the_pairwise_one(rows: list[tuple[float, ...]], m: int) -> None:
    # the last column carries NaN into 1, 2 or 3 objectives; a NaN row neither dominates nor is dominated
    p = np.array(rows, dtype=float).reshape(-1, 4)[:, 4 - m :]
    np.testing.assert_array_equal(pareto.non_dominated_mask(p), _front_by_definition(p))


# small integers: ties in one objective and whole duplicate rows are common
_FINITE = st.integers(0, 5).map(float)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_FINITE, _FINITE, _FINITE), max_size=30), st.sampled_from([1, 2, 3]))
def test_all_ties_rule_is_the_definition(rows: list[tuple[float, ...]], m: int) -> None:
    p = np.array(rows, dtype=float).reshape(-1, 3)[:, :m]
    np.testing.assert_array_equal(pareto.non_dominated_mask(p, duplicates="all"), _brute(p, keep_ties=True))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_FINITE, _FINITE, _FINITE), max_size=30), st.sampled_from([1, 2, 3]))
def test_the_two_rules_differ_only_in_repeated_rows(rows: list[tuple[float, ...]], m: int) -> None:
    p = np.array(rows, dtype=float).reshape(-1, 3)[:, :m]
    first = pareto.non_dominated_mask(p, duplicates="first")
    every = pareto.non_dominated_mask(p, duplicates="all")
    assert not (first & ~every).any()
    kept = {tuple(r) for r in p[every]}
    assert kept == {tuple(r) for r in p[first]} and int(first.sum()) == len(kept)


def test_duplicate_rules_on_a_small_front() -> None:
    p = np.array([[1.0, 5.0], [1.0, 5.0], [2.0, 5.0], [2.0, 3.0], [0.0, 9.0]])
    assert list(pareto.non_dominated_mask(p, duplicates="all")) == [True, True, False, True, True]
    assert list(pareto.non_dominated_mask(p, duplicates="first")) == [True, False, False, True, True]


def test_empty_and_bad_input() -> None:
    assert pareto.non_dominated_mask(np.zeros((0, 2))).shape == (0,)
    assert pareto.non_dominated_mask(np.zeros((0, 2)), duplicates="all").shape == (0,)
    with pytest.raises(ValueError, match="duplicates"):
        pareto.non_dominated_mask(np.zeros((1, 2)), duplicates="none")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shape"):
        pareto.non_dominated_mask(np.zeros(3), duplicates="all")
    assert math.isfinite(float(pareto.non_dominated_mask(np.ones((1, 1))).sum()))
