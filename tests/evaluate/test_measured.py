"""Tests of placement.evaluate.measured: the sensor measurement, the passages and the feature cache."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from placement.evaluate import Evaluator
from placement.sensors import Placement, SensorSet, default_catalog

from ._common import M3, _none, _set


def test_common_random_numbers_across_sets(signals):
    ev = Evaluator(signals, default_catalog(), _none())
    a = ev.feature_table(M3)
    b = ev.feature_table(SensorSet.from_responses({"crown": ["U2", "U1"]}))
    cols = [c for c in a.columns if c.startswith("crown.U2.")]
    pd.testing.assert_frame_equal(a[cols], b[cols])
    # A fresh evaluator with the same seed realises the same noise, another seed does not.
    c = Evaluator(signals, default_catalog(), _none()).feature_table(M3)
    pd.testing.assert_frame_equal(a, c)
    d = Evaluator(signals, default_catalog(), _none(seed=1)).feature_table(M3)
    assert not np.allclose(a.to_numpy(), d.to_numpy(), equal_nan=True)
    # Noise is applied: measured features differ from clean ones.
    clean = Evaluator(signals, default_catalog(), _none(noise=False)).feature_table(M3)
    assert not np.allclose(a.to_numpy(), clean.to_numpy(), equal_nan=True)


def test_count_averages_the_passages(signals):
    ev = Evaluator(signals, default_catalog(), _none())
    one, two, four = (ev.feature_table(_set(c)).to_numpy() for c in (1, 2, 4))
    # count = 2 shares passage 0 with count = 1: passage 1 = 2·mean − passage 0 where both are found.
    p0 = ev._measured.passage("sidewall_r", "A1", 0).values
    p1 = ev._measured.passage("sidewall_r", "A1", 1).values
    np.testing.assert_array_equal(one, p0)
    both = np.isfinite(p0) & np.isfinite(p1)
    np.testing.assert_allclose(two[both], 0.5 * (p0 + p1)[both], rtol=1e-12)
    only0 = np.isfinite(p0) & ~np.isfinite(p1)
    np.testing.assert_array_equal(two[only0], p0[only0])
    # Averaging 4 independent passages divides the noise variance by ≈ 4.
    clean = Evaluator(signals, default_catalog(), _none(noise=False)).feature_table(_set(1)).to_numpy()
    e1, e4 = one - clean, four - clean
    ok = np.isfinite(e1).all(axis=0) & np.isfinite(e4).all(axis=0) & (np.nanstd(e1, axis=0) > 0)
    ratio = np.median(np.var(e4[:, ok], axis=0) / np.var(e1[:, ok], axis=0))
    assert 0.1 < ratio < 0.5, ratio


def test_noise_off_ignores_count(signals):
    ev = Evaluator(signals, default_catalog(), _none(noise=False))
    pd.testing.assert_frame_equal(ev.feature_table(_set(1)), ev.feature_table(_set(3)))


def test_a_feature_source_reads_the_validation_block_only(signals):
    """with_signals extracts the validation rows alone, as the full evaluator does (noise draws included)."""
    ev = Evaluator(signals, default_catalog(), _none(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200))
    noisy = SensorSet((Placement("sidewall_r", "accelerometer", (1, 3), 2), Placement("crown", "displacement", (2,), 1)))
    full = ev.feature_table(noisy).to_numpy()
    part = ev.with_signals(signals).feature_table(noisy).to_numpy()
    assert np.isnan(part[ev.pool]).all()
    val = ev.validation
    assert np.array_equal(np.isnan(part[val]), np.isnan(full[val]))
    ok = np.isfinite(full[val])
    np.testing.assert_allclose(part[val][ok], full[val][ok], rtol=1e-9, atol=0.0)


def test_passages_extracted_ahead_in_processes_equal_those_made_on_first_use(signals):
    """extract_passages forks processes for the features; the search must find the very same arrays."""
    settings = _none(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200)
    lazy = Evaluator(signals, default_catalog(), settings)
    ahead = Evaluator(signals, default_catalog(), settings)
    channels = [("sidewall_r", "A1", 2), ("crown", "U2", 1), ("sidewall_l", "LE1", 2)]
    assert ahead.extract_passages(channels, processes=2) == 5
    assert ahead.extract_passages(channels, processes=2) == 0  # all cached now
    for p, r, c in channels:
        for k in range(c):
            a, b = ahead._measured.passages[(p, r, k)], lazy._measured.passage(p, r, k)
            assert a.names == b.names and a.warnings == b.warnings
            assert np.array_equal(a.values, b.values, equal_nan=True) and not a.values.flags.writeable
    s = SensorSet((Placement("sidewall_r", "accelerometer", (1,), 2), Placement("crown", "displacement", (2,), 1)))
    got, want = ahead.evaluate(s).metrics, lazy.evaluate(s).metrics
    assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True)
