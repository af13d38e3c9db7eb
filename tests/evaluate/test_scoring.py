"""Tests of placement.evaluate.scoring: the cross-validated pool score and its fit cache.

The reproduction of the paper's Table 5 ordering runs on the full paper design and is
marked slow.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from placement import tire
from placement.evaluate import Evaluator, EvaluatorSettings, feature_indices
from placement.metrics import METRIC_NAMES
from placement.paper import PAPER_MODELS
from placement.sensors import SensorSet, default_catalog

from ._common import M3, _indices, _none


def test_seeded_results_reproduce_and_kfold_uses_every_row(signals):
    s = _none(estimator={"spread": "auto"}, split="kfold", n_folds=4)
    a = Evaluator(signals, default_catalog(), s)
    r1 = a.evaluate(PAPER_MODELS["Model 1"])
    r2 = Evaluator(signals, default_catalog(), s).evaluate(PAPER_MODELS["Model 1"])
    assert r1.metrics == pytest.approx(r2.metrics, nan_ok=True)
    tested = np.sort(np.concatenate([t for _, t in a.splits]))
    np.testing.assert_array_equal(tested, np.arange(len(signals)))


def test_other_estimators_plug_in(signals):
    from sklearn.linear_model import Ridge
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    ev = Evaluator(signals, default_catalog(), _none(noise=False), estimator=make_pipeline(StandardScaler(), Ridge(1e-3)))
    r = ev.evaluate(M3)
    # On clean data a linear map of the characteristic values explains most of each force.
    assert r.metrics["r2_Fx"] > 0.5 and r.metrics["r2_Fy"] > 0.5


def test_fits_are_shared_between_sets_that_differ_in_unused_channels(signals):
    base = Evaluator(signals, default_catalog(), _none(noise=False))
    usable = list(base.evaluate(M3).features["Fx"])
    extra = SensorSet.from_responses({"sidewall_r": ["A1", "A3"], "sidewall_l": ["U3"], "crown": ["U2", "U1"]})
    extra_names = list(base.feature_table(extra).columns)
    # Fx: only Model 3's first features; Fy: everything, including crown U1's.
    fx = {n: 0.9 for n in usable[:5]}
    fy = {n: 0.9 for n in extra_names}
    idx = _indices(extra_names, fx, fy)
    ev = Evaluator(signals, default_catalog(), EvaluatorSettings(noise=False), indices=idx)
    a = ev.evaluate(M3)
    assert len(ev._scorer.fits) == 2
    b = ev.evaluate(extra)
    assert len(ev._scorer.fits) == 3  # Fx reused, Fy refitted on the extra columns
    assert b.features["Fx"] == a.features["Fx"] and b.features["Fy"] != a.features["Fy"]
    assert all(b.metrics[f"{m}_Fx"] == a.metrics[f"{m}_Fx"] or math.isnan(a.metrics[f"{m}_Fx"]) for m in METRIC_NAMES)


def test_one_clone_per_target_equals_fresh_fits_per_split(signals):
    """``fold_models="refit"``: the scores equal fresh networks per split."""
    from sklearn.base import clone as sk_clone

    from placement.estimator import RBFNetworkRegressor, STUDY_DEFAULT
    from placement.metrics import force_metrics

    s = _none(noise=False, n_repeats=3, fold_models="refit")
    ev = Evaluator(signals, default_catalog(), s)
    assert not ev.closed_form
    r = ev.evaluate(M3)
    X = ev.feature_table(M3)[list(r.features["Fx"])].to_numpy()
    y = signals.forces["Fx"].to_numpy(dtype=float)
    proto = RBFNetworkRegressor(**STUDY_DEFAULT)
    mre = []
    for train, test in ev.splits:
        pred = sk_clone(proto).fit(X[train], y[train]).predict(X[test])
        mre.append(float(force_metrics(y[test], pred, reference=y[train], threshold=s.mre_threshold)["mre"]))
    assert r.metrics["mre_Fx"] == pytest.approx(float(np.mean(mre)), rel=1e-9)


def test_pool_folds_are_the_pool_network_with_each_split_withheld(signals):
    """``fold_models="pool"`` (the default): the splits' predictions come from the one pool fit.

    Repeated hold-out splits overlap, which the closed form allows.
    """
    from placement.estimator import RBFNetworkRegressor, STUDY_DEFAULT
    from placement.metrics import force_metrics

    s = _none(noise=False, n_repeats=3)
    ev = Evaluator(signals, default_catalog(), s)
    assert ev.closed_form
    r = ev.evaluate(M3)
    X = ev.feature_table(M3)[list(r.features["Fy"])].to_numpy()
    y = signals.forces["Fy"].to_numpy(dtype=float)
    pool = ev.pool
    preds = RBFNetworkRegressor(**STUDY_DEFAULT).fit_folds(X[pool], y[pool], [np.searchsorted(pool, test) for _, test in ev.splits])
    mre = [
        float(force_metrics(y[test], p, reference=y[train], threshold=s.mre_threshold)["mre"])
        for p, (train, test) in zip(preds, ev.splits)
    ]
    assert r.metrics["mre_Fy"] == pytest.approx(float(np.mean(mre)), rel=1e-9)


def test_an_estimator_without_a_closed_form_refits_per_split(signals):
    ev = Evaluator(signals, default_catalog(), _none(noise=False, estimator={"method": "newrb", "spread": "auto"}))
    assert not ev.closed_form
    assert math.isfinite(ev.evaluate(M3).metrics["mre"])


def test_blas_threads_none_gives_the_same_scores(signals):
    a = Evaluator(signals, default_catalog(), _none(noise=False)).evaluate(M3)
    b = Evaluator(signals, default_catalog(), _none(noise=False, blas_threads=None)).evaluate(M3)
    # Threaded BLAS may sum in another order: equal to rounding, not bit for bit.
    assert a.metrics == pytest.approx(b.metrics, rel=1e-6, nan_ok=True)


def test_study_default_beats_the_papers_network_on_measured_signals(signals):
    """Model 3 on the small paper design with sensor noise: the default must be far better than spread 0.85."""
    default = Evaluator(signals, default_catalog(), _none()).evaluate(M3).metrics["mre"]
    paper = Evaluator(signals, default_catalog(), _none(estimator={"method": "newrb", "spread": 0.85})).evaluate(M3).metrics["mre"]
    assert default < 0.5 * paper, (default, paper)


@pytest.mark.slow
def test_paper_models_ordering_on_the_embedded_tire():
    """Table 5's ordering Model 3 < Model 2 < Model 1 (mean MRE of Fx and Fy).

    Reproduced on the extended design with measured signals and MDRM selection
    (benchmarks/paper_models.py); on the noise-free paper design every model is
    already below ~2 % and the ordering does not hold (see the report).
    """
    from placement.designs import extended_design
    from placement.sensitivity import Uniform

    model = tire.TireModel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        idx = feature_indices(model, {"slip_ratio": Uniform(0.0, 0.10), "slip_angle_deg": Uniform(0.0, 8.0)})
        sig = model.simulate(extended_design(200, seed=0), n_samples=512)
        s = EvaluatorSettings(estimator={"spread": "auto"}, n_repeats=10)
        ev = Evaluator(sig, default_catalog(), s, indices=idx)
        mre = {k: ev.evaluate(v).metrics["mre"] for k, v in PAPER_MODELS.items()}
    assert mre["Model 3"] < mre["Model 2"] < mre["Model 1"], mre
