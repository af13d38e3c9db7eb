"""Tests of placement.evaluate.validation: the validation block and score_on's refit."""

from __future__ import annotations

import pytest

from placement.evaluate import Evaluator
from placement.paper import PAPER_MODELS
from placement.sensors import SensorSet, default_catalog

from ._common import M3, _none


def test_pool_and_refit_folds_share_the_validated_error_not_the_pool_score(signals):
    """Both schemes validate the same pool network; only the search's pool score differs."""
    kw = dict(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200)
    a = Evaluator(signals, default_catalog(), _none(**kw)).evaluate(M3).metrics
    b = Evaluator(signals, default_catalog(), _none(**kw, fold_models="refit")).evaluate(M3).metrics
    validated = [k for k in a if "validation" in k]
    assert validated and all(a[k] == pytest.approx(b[k], rel=1e-9, nan_ok=True) for k in validated)
    assert a["mre"] != b["mre"] and 0.5 < a["mre"] / b["mre"] < 2.0


def test_an_evicted_pool_fit_is_refitted_exactly(signals, monkeypatch):
    """Only the latest pool fits are kept (memory); score_on of an older set refits the same network."""
    import placement.evaluate.scoring as scoring_module

    monkeypatch.setattr(scoring_module, "_POOL_MODELS_KEPT", 2)
    ev = Evaluator(signals, default_catalog(), _none(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200))
    first = ev.evaluate(M3)
    source = ev.with_signals(signals)
    before = ev.score_on(M3, source)
    for s in (PAPER_MODELS["Model 1"], PAPER_MODELS["Model 2"], SensorSet.from_responses({"crown": ["U2"]})):
        ev.evaluate(s)
    assert len(ev._scorer.pool_models) == 2
    again = ev.score_on(M3, source)
    for t in ev.settings.targets:
        assert again[f"mre_{t}"] == pytest.approx(before[f"mre_{t}"], rel=1e-12)
        # With this evaluator's own signals as the source, score_on is the validated error
        # (to rounding: the source extracts the validation rows on their own).
        assert again[f"mre_{t}"] == pytest.approx(first.metrics[f"mre_validation_{t}"], rel=1e-9)
