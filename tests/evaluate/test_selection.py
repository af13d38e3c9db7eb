"""Tests of placement.evaluate.selection: feature indices and the selection by them."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from placement import tire
from placement.errors import ConfigError, SensitivityWarning
from placement.evaluate import Evaluator, EvaluatorSettings, feature_indices
from placement.sensors import default_catalog

from ._common import M3, N_SAMPLES, _indices, _none


def test_mdrm_selection_needs_indices_with_the_driving_inputs(signals):
    with pytest.raises(ConfigError, match="needs indices"):
        Evaluator(signals, default_catalog(), EvaluatorSettings())
    idx = pd.DataFrame({"slip_ratio": [0.9]}, index=["crown.U2.h0"])
    with pytest.raises(ConfigError, match="slip_angle_deg"):
        Evaluator(signals, default_catalog(), EvaluatorSettings(), indices=idx)
    with pytest.raises(ConfigError, match="estimator"):
        Evaluator(signals, default_catalog(), _none(estimator={"sprad": 1.0}))


def test_selection_none_keeps_every_usable_feature(signals, clean_names):
    ev = Evaluator(signals, default_catalog(), _none(noise=False))
    r = ev.evaluate(M3)
    table = ev.feature_table(M3)
    usable = [c for c in table.columns if np.isfinite(table[c]).all() and np.ptp(table[c]) > 0]
    assert list(r.features["Fx"]) == usable == list(r.features["Fy"])
    assert r.metrics["n_dropped_features"] == table.shape[1] - len(usable)
    # Clean features are the extractor's, in channel order.
    expected = [n for ch in [("sidewall_r", "A1"), ("sidewall_r", "A3"), ("sidewall_l", "U3"), ("crown", "U2")] for n in clean_names[ch]]
    assert sorted(table.columns) == sorted(expected)


def test_mdrm_selection_threshold_and_fallback(signals):
    base = Evaluator(signals, default_catalog(), _none(noise=False))
    r0 = base.evaluate(M3)
    usable = list(r0.features["Fx"])
    assert len(usable) >= 6
    fx = {usable[0]: 0.9, usable[2]: 0.61, usable[3]: 0.6}
    # Fy: none reaches 0.6, so the best 3 by score are used.
    fy = {usable[1]: 0.5, usable[4]: 0.55, usable[5]: 0.3, usable[0]: 0.2}
    idx = _indices(usable, fx, fy)
    s = EvaluatorSettings(noise=False, fallback_k=3)
    r = Evaluator(signals, default_catalog(), s, indices=idx).evaluate(M3)
    assert set(r.features["Fx"]) == {usable[0], usable[2], usable[3]} and not r.fallback["Fx"]
    assert set(r.features["Fy"]) == {usable[4], usable[1], usable[5]} and r.fallback["Fy"]
    assert r.warnings["SensitivityWarning"] == 0
    # Several driving inputs: the score is the sum of their first-order indices.
    s2 = EvaluatorSettings(noise=False, driving_inputs={"Fx": ("slip_ratio", "slip_angle_deg")}, threshold=0.58)
    r2 = Evaluator(signals, default_catalog(), s2, indices=idx).evaluate(M3)
    # Sums 1.1, 0.66, 0.65 and 0.6 reach 0.58; usable[1] (0.55) and the rest (0.1) do not.
    assert set(r2.features["Fx"]) == {usable[0], usable[2], usable[3], usable[4]} and not r2.fallback["Fx"]


def test_undefined_indices_are_counted_and_fall_back(signals):
    base = Evaluator(signals, default_catalog(), _none(noise=False))
    usable = list(base.evaluate(M3).features["Fx"])
    idx = _indices(usable, {}, {})
    idx.loc[:, "slip_angle_deg"] = np.nan
    idx = idx.drop(index=usable[0])  # a feature the indices do not cover
    r = Evaluator(signals, default_catalog(), EvaluatorSettings(noise=False, fallback_k=2), indices=idx).evaluate(M3)
    # Fy: no defined score anywhere, so every usable feature, flagged as fallback.
    assert r.fallback["Fy"] and list(r.features["Fy"]) == usable
    # Fx: scores 0.05 everywhere but the missing one: best 2 of the defined.
    assert r.fallback["Fx"] and len(r.features["Fx"]) == 2 and usable[0] not in r.features["Fx"]
    assert r.warnings["SensitivityWarning"] == len(usable) + 1


def test_feature_indices_shape_and_checks(signals):
    from placement.sensitivity import Uniform, design

    inputs = {"slip_ratio": Uniform(0.0, 0.10), "slip_angle_deg": Uniform(0.0, 8.0)}
    runs = design(inputs, n_nodes=3)
    model = tire.TireModel()
    sig = model.simulate(runs.conditions, n_samples=N_SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensitivityWarning)  # zero-mean features are expected to be undefined
        S = feature_indices(None, inputs, n_nodes=3, signals=sig)
    assert list(S.columns) == ["slip_ratio", "slip_angle_deg"]
    assert S.index.is_unique and all(name.count(".") == 2 for name in S.index)
    finite = S.to_numpy()[np.isfinite(S.to_numpy())]
    assert finite.size and np.all(finite >= -1e-12) and np.all(finite <= 1 + 1e-12)
    # First-order indices of one output sum to at most one.
    assert np.all(S.sum(axis=1, min_count=2).dropna() <= 1 + 1e-9)
    with pytest.raises(ConfigError, match="design runs"):
        feature_indices(None, inputs, n_nodes=5, signals=sig)
    with pytest.raises(ConfigError, match="unknown input 'camber'"):
        feature_indices(model, {"camber": Uniform(0, 1)})


def test_feature_kinds_restrict_the_candidates(signals):
    from placement.paper import PAPER_FEATURE_KINDS

    ev = Evaluator(signals, default_catalog(), _none(noise=False, feature_kinds=PAPER_FEATURE_KINDS))
    r = ev.evaluate(M3)
    kinds = {n.split(".", 2)[2] for n in r.features["Fx"]}
    assert kinds and kinds <= set(PAPER_FEATURE_KINDS)
    # Table 4 counts at most 29 values for Model 3 (7 + 9 + 7 + 6); NaN ones are dropped.
    assert len(r.features["Fx"]) <= 4 * len(PAPER_FEATURE_KINDS)
    with pytest.raises(ConfigError, match="feature_kinds"):
        EvaluatorSettings(feature_kinds=("crown.U2.h0",))
