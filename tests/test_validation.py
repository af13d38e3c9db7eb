"""The validation block: split once, never seen by the search, scored with an interval."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from placement.data import Signals
from placement.designs import make_design, validation_block
from placement.errors import ConfigError
from placement.evaluate import Evaluator, EvaluatorSettings
from placement.metrics import bootstrap_mre, bootstrap_weights, predictive_weights, relative_errors
from placement.sensors import SensorSet
from placement.tire import TireModel

SETS = [
    SensorSet.from_responses({"sidewall_r": ["A1", "A3"]}),
    SensorSet.from_responses({"crown": ["LE2"]}),
    SensorSet.from_responses({"sidewall_l": ["U3"], "crown": ["U2"]}),
]


@pytest.fixture(scope="module")
def signals() -> Signals:
    return TireModel().simulate(make_design("extended", n=60, seed=3), n_samples=256)


def _settings(**kw) -> EvaluatorSettings:
    base = dict(selection="none", validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=500, seed=11)
    base.update(kw)
    return EvaluatorSettings(**base)


def test_validation_block_is_a_disjoint_cover_and_reproducible():
    pool, val = validation_block(101, 0.2, seed=5)
    assert val.size == 20 and pool.size == 81
    assert np.intersect1d(pool, val).size == 0
    assert np.array_equal(np.sort(np.concatenate([pool, val])), np.arange(101))
    again = validation_block(101, 0.2, seed=5)
    assert np.array_equal(again[1], val)
    assert not np.array_equal(validation_block(101, 0.2, seed=6)[1], val)
    assert validation_block(10, 0.0, seed=1)[1].size == 0
    with pytest.raises(ConfigError, match="validation_fraction"):
        validation_block(10, 1.0, seed=1)


def test_splits_stay_inside_the_pool(signals):
    ev = Evaluator(signals, settings=_settings())
    val = set(ev.validation.tolist())
    assert val and len(val) == 15
    for train, test in ev.splits:
        assert not val & set(train.tolist())
        assert not val & set(test.tolist())
    tested = np.sort(np.concatenate([test for _, test in ev.splits]))
    assert np.array_equal(tested, ev.pool)  # k-fold: each pool row tested once


def _with_forces(signals: Signals, forces: pd.DataFrame) -> Signals:
    return dataclasses.replace(signals, forces=forces)


def test_permuting_validation_forces_changes_no_pool_score(signals):
    ev = Evaluator(signals, settings=_settings())
    val = ev.validation
    forces = signals.forces.copy()
    perm = np.random.default_rng(0).permutation(val)
    forces.iloc[val] = signals.forces.iloc[perm].to_numpy()
    shuffled = Evaluator(_with_forces(signals, forces), settings=_settings())
    pool_keys = ("mre", "mre_Fx", "mre_Fy", "nrmse_Fx", "nrmse_Fy", "r2_Fx", "mre_pool_sd", "n_dropped_features")
    changed_validation = 0
    for s in SETS:
        a, b = ev.evaluate(s).metrics, shuffled.evaluate(s).metrics
        for k in pool_keys:
            assert a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])), (s.key, k)
        changed_validation += a["mre_validation"] != b["mre_validation"]
    # the permutation is visible where it should be: on the validation block
    assert changed_validation == len(SETS)


def test_validated_metrics_and_interval_are_consistent(signals):
    r = Evaluator(signals, settings=_settings()).evaluate(SETS[0]).metrics
    for key in ("", "_Fx", "_Fy"):
        lo, mid, hi = r[f"mre_validation{key}_lo"], r[f"mre_validation{key}"], r[f"mre_validation{key}_hi"]
        assert 0 < lo <= mid <= hi, key
    assert r["mre_validation"] == pytest.approx(0.5 * (r["mre_validation_Fx"] + r["mre_validation_Fy"]))
    assert np.isfinite(r["mre_pool_sd"]) and r["mre_pool_sd"] > 0
    assert 0 <= r["mre_pool_lo"] < r["mre"] < r["mre_pool_hi"]
    # the interval holds the fold spread at least (added in quadrature to the bootstrap part)
    assert r["mre_pool_hi"] - r["mre"] >= 1.959 * r["mre_pool_sd"]


def test_pool_interval_reads_the_pool_alone(signals):
    """Like the pool score, its interval does not move when the validation forces do."""
    ev = Evaluator(signals, settings=_settings())
    forces = signals.forces.copy()
    forces.iloc[ev.validation] = signals.forces.iloc[ev.validation].to_numpy() * 1.5
    other = Evaluator(_with_forces(signals, forces), settings=_settings())
    for s in SETS:
        a, b = ev.evaluate(s).metrics, other.evaluate(s).metrics
        assert (a["mre_pool_lo"], a["mre_pool_hi"]) == (b["mre_pool_lo"], b["mre_pool_hi"]), s.key
        assert a["mre_validation"] != b["mre_validation"]


def test_no_validation_block_reports_no_validated_error(signals):
    r = Evaluator(signals, settings=_settings(validation_fraction=0.0)).evaluate(SETS[0]).metrics
    assert "mre_validation" not in r


def test_validation_noise_is_its_own_stream(signals):
    """The validation readings come from the validation stream alone."""
    a = Evaluator(signals, settings=_settings(validation_seed=1))
    b = Evaluator(signals, settings=_settings(validation_seed=2))
    assert a.evaluate(SETS[0]).metrics["mre_validation"] != b.evaluate(SETS[0]).metrics["mre_validation"]
    # another pool seed, same block: the validation curves are measured identically,
    # every pool curve differently
    c = Evaluator(signals, settings=_settings(validation_seed=1, seed=12))
    assert np.array_equal(a.validation, c.validation)
    fa, fc = a.feature_table(SETS[0]).to_numpy(), c.feature_table(SETS[0]).to_numpy()
    val, pool = a.validation, a.pool
    np.testing.assert_array_equal(fa[val], fc[val])
    finite = np.isfinite(fa[pool]) & np.isfinite(fc[pool])
    assert np.mean(fa[pool][finite] != fc[pool][finite]) > 0.5


def test_relative_errors_mean_is_the_mre():
    y = np.array([[100.0, 0.0], [-200.0, 50.0], [1.0, -80.0]])
    p = np.array([[110.0, 1.0], [-180.0, 45.0], [3.0, -80.0]])
    rel = relative_errors(y, p, reference=y, threshold=0.05)
    assert np.isnan(rel[2, 0]) and np.isnan(rel[0, 1])  # |F| ≤ 5 % of the largest
    assert np.nanmean(rel[:, 0]) == pytest.approx(100 * (0.1 + 0.1) / 2)
    assert np.nanmean(rel[:, 1]) == pytest.approx(100 * (0.1 + 0.0) / 2)


def test_bootstrap_interval_covers_a_known_error_at_the_stated_rate():
    """Relative errors |e| with e ~ N(0, s): the true MRE is 100·s·√(2/π).

    400 simulated validation blocks of 50 conditions; the 95 % percentile interval
    covers the truth in 90–98 % of them (binomial sd at 95 % is 1.1 %; the
    percentile interval of a skewed mean undercovers a little at n = 50).
    """
    rng = np.random.default_rng(2024)
    s, n, reps = 0.05, 50, 400
    truth = 100 * s * np.sqrt(2 / np.pi)
    weights = bootstrap_weights(n, 1000, 9)
    covered = 0
    widths = []
    for _ in range(reps):
        y = rng.uniform(500, 3000, n) * rng.choice([-1.0, 1.0], n)
        pred = y * (1 + rng.normal(0, s, n))
        b = bootstrap_mre(relative_errors(y, pred, reference=y, threshold=0.0), weights)
        covered += b.lo[0] <= truth <= b.hi[0]
        widths.append(b.hi[0] - b.lo[0])
    rate = covered / reps
    assert 0.90 <= rate <= 0.98, rate
    # and the interval is informative, not the whole axis
    assert np.median(widths) < 0.5 * truth


def test_predictive_weights_draw_blocks_of_the_asked_size():
    w = predictive_weights(30, 12, 500, 4)
    assert w.shape == (500, 30)
    assert np.all(w.sum(axis=1) == 12) and np.all(w >= 0)
    assert np.array_equal(w, predictive_weights(30, 12, 500, 4))  # seeded


def test_predictive_interval_covers_a_new_block_at_the_stated_rate():
    """A block of 50 new conditions, predicted from 200 seen ones of the same errors.

    |e| with e ~ N(0, s), heavy enough to be skewed.  The predictive interval must
    hold the new block's MRE in 90–98 % of 400 simulated studies; the plain
    bootstrap of the seen conditions' mean (what the interval would be without
    the block's own luck) holds it far less often, so the test can fail.
    """
    rng = np.random.default_rng(7)
    s, n, n_block, reps = 0.05, 200, 50, 400
    predictive = predictive_weights(n, n_block, 1000, 1)
    plain = bootstrap_weights(n, 1000, 1)
    hits = {"predictive": 0, "plain": 0}
    for _ in range(reps):
        seen = 100 * np.abs(rng.standard_t(4, n) * s)[:, None]
        block = float(np.mean(100 * np.abs(rng.standard_t(4, n_block) * s)))
        for name, w in (("predictive", predictive), ("plain", plain)):
            b = bootstrap_mre(seen, w)
            hits[name] += b.mean_lo <= block <= b.mean_hi
    assert 0.90 <= hits["predictive"] / reps <= 0.98, hits
    assert hits["plain"] / reps < 0.85, hits


def test_bootstrap_mean_interval_uses_common_resamples():
    rng = np.random.default_rng(1)
    rel = np.abs(rng.normal(0, 5, (40, 2)))
    w = bootstrap_weights(40, 2000, 3)
    b = bootstrap_mre(rel, w)
    assert b.mean_mre == pytest.approx(rel.mean())
    assert b.mean_lo < b.mean_mre < b.mean_hi
    assert np.all(b.lo < b.mre) and np.all(b.mre < b.hi)


def test_bootstrap_undefined_output_is_nan():
    rel = np.full((10, 1), np.nan)
    b = bootstrap_mre(rel, bootstrap_weights(10, 200, 0))
    assert np.isnan(b.mre[0]) and np.isnan(b.lo[0]) and np.isnan(b.hi[0])


def test_settings_reject_bad_validation_options():
    with pytest.raises(ConfigError, match="validation_fraction"):
        EvaluatorSettings(validation_fraction=0.95)
    with pytest.raises(ConfigError, match="n_bootstrap"):
        EvaluatorSettings(n_bootstrap=10)
    with pytest.raises(ConfigError, match="confidence"):
        EvaluatorSettings(confidence=1.5)
