"""Tests of placement.evaluate: the inner loop (measurement, selection, fit, cache).

The fast tests run on a small paper design simulated once per module (40
conditions, 256 samples per revolution).  The reproduction of the paper's
Table 5 ordering runs on the full paper design and is marked slow.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from placement.data import Signals
from placement.designs import paper_design
from placement.errors import ConfigError, DataError, SensitivityWarning
from placement.metrics import METRIC_NAMES
from placement.paper import PAPER_MODELS, PAPER_TABLE5_MRE_PCT
from placement.evaluate import (
    EvaluationResult,
    Evaluator,
    EvaluatorSettings,
    feature_indices,
)
from placement.names import FORCES
from placement.sensors import Placement, SensorSet, default_catalog

# Plain imports: a missing module of the project is a failure, never a skip.
from placement import estimator, features, metrics, tire  # noqa: F401

N_SAMPLES = 256
M3 = PAPER_MODELS["Model 3"]


@pytest.fixture(scope="module")
def signals() -> Signals:
    return tire.TireModel().simulate(paper_design(40), n_samples=N_SAMPLES)


@pytest.fixture(scope="module")
def clean_names(signals: Signals) -> dict[tuple[str, str], tuple[str, ...]]:
    out = {}
    for p, r in [("sidewall_r", "A1"), ("sidewall_r", "A3"), ("sidewall_l", "U3"), ("crown", "U2")]:
        names, _, _ = features.extract_channel(
            signals.sel(p, r), position=p, response=r, angle=signals.angle, derived=signals.derived, warn=False
        )
        out[(p, r)] = tuple(names)
    return out


def _none(**kw) -> EvaluatorSettings:
    return EvaluatorSettings(selection="none", **kw)


# -------------------------------------------------------------------- settings
@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"targets": ("Fx", "Mz")}, "targets"),
        ({"targets": ()}, "targets"),
        ({"targets": ("Fx", "Fx")}, "targets"),
        ({"selection": "lasso"}, "selection"),
        ({"threshold": math.nan}, "threshold"),
        ({"fallback_k": 0}, "fallback_k"),
        ({"split": "loo"}, "split"),
        ({"test_fraction": 1.0}, "test_fraction"),
        ({"n_repeats": 0}, "n_repeats"),
        ({"n_folds": 1}, "n_folds"),
        ({"mre_threshold": -0.1}, "mre_threshold"),
        ({"driving_inputs": {"Fx": ("slip",)}}, r"driving_inputs\.Fx"),
        ({"driving_inputs": {"Mz": ("slip_ratio",)}}, "driving_inputs"),
        ({"estimator": 0.85}, "estimator"),
        ({"fold_models": "loo"}, "fold_models"),
    ],
)
def test_settings_reject_bad_values_naming_the_key(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        EvaluatorSettings(**kwargs)


def test_settings_defaults_follow_the_contract():
    s = EvaluatorSettings(driving_inputs={"Fy": ["slip_angle_deg", "load_N"]})
    assert s.targets == ("Fx", "Fy") and s.threshold == 0.6 and s.fallback_k == 8
    # Unnamed forces keep their defaults; lists become tuples; the mapping is read-only.
    assert dict(s.driving_inputs) == {"Fx": ("slip_ratio",), "Fy": ("slip_angle_deg", "load_N"), "Fz": ("load_N",)}
    with pytest.raises(TypeError):
        s.driving_inputs["Fx"] = ("load_N",)  # type: ignore[index]


def test_paper_models_are_table_4():
    cat = default_catalog()
    chans = {k: [(p, r) for p, r, _ in v.channels(cat)] for k, v in PAPER_MODELS.items()}
    assert chans["Model 1"] == [("sidewall_r", "A1"), ("sidewall_r", "A3")]
    assert sorted(chans["Model 2"]) == sorted(chans["Model 1"] + [("sidewall_l", "U3")])
    assert sorted(chans["Model 3"]) == sorted(chans["Model 2"] + [("crown", "U2")])
    # One sensor per position, as in Table 4's sensor counts 1, 2, 3.
    assert [len(v) for v in PAPER_MODELS.values()] == [1, 2, 3]
    assert PAPER_TABLE5_MRE_PCT["Model 3"] == {"Fx": 1.42, "Fy": 1.10}


# ------------------------------------------------------------------ evaluator
def test_bad_sensor_sets_raise_config_error(signals):
    ev = Evaluator(signals, default_catalog(), _none())
    with pytest.raises(ConfigError, match="empty sensor set"):
        ev.evaluate(SensorSet(()))
    partial = Signals(
        values=signals.values[:, :3],
        angle=signals.angle,
        conditions=signals.conditions,
        forces=signals.forces,
        derived=signals.derived,
        positions=signals.positions[:3],
    )
    ev2 = Evaluator(partial, default_catalog(), _none())
    assert ("crown", "U2") not in ev2.available_channels and ("rim_l", "A1") in ev2.available_channels
    with pytest.raises(ConfigError, match="channel crown U2 is not in the data"):
        ev2.evaluate(M3)


def test_mdrm_selection_needs_indices_with_the_driving_inputs(signals):
    with pytest.raises(ConfigError, match="needs indices"):
        Evaluator(signals, default_catalog(), EvaluatorSettings())
    idx = pd.DataFrame({"slip_ratio": [0.9]}, index=["crown.U2.h0"])
    with pytest.raises(ConfigError, match="slip_angle_deg"):
        Evaluator(signals, default_catalog(), EvaluatorSettings(), indices=idx)
    with pytest.raises(ConfigError, match="estimator"):
        Evaluator(signals, default_catalog(), _none(estimator={"sprad": 1.0}))


def test_nonfinite_forces_are_a_data_error(signals):
    forces = signals.forces.copy()
    forces.loc[3, "Fy"] = np.nan
    bad = Signals(signals.values, signals.angle, signals.conditions, forces, signals.derived)
    with pytest.raises(DataError, match="Fy .* row 3"):
        Evaluator(bad, default_catalog(), _none())


def test_result_contract_and_cache(signals):
    before = signals.values.copy()
    ev = Evaluator(signals, default_catalog(), _none(estimator={"spread": "auto"}))
    r = ev.evaluate(M3)
    assert isinstance(r, EvaluationResult) and not r.cached
    assert r.key == M3.key and r.cost == pytest.approx(M3.cost(default_catalog()))
    for t in ("Fx", "Fy"):
        for m in METRIC_NAMES:
            assert f"{m}_{t}" in r.metrics
        assert r.fallback[t] is False
        assert r.metrics[f"n_features_{t}"] == len(r.features[t]) > 0
    assert r.metrics["mre"] == pytest.approx((r.metrics["mre_Fx"] + r.metrics["mre_Fy"]) / 2)
    assert set(r.timings) == {"gather", "select", "fit", "total"}
    assert r.timings["total"] >= r.timings["fit"] >= 0
    assert set(r.warnings) == {"FeatureWarning", "SensitivityWarning", "MeasurementWarning"}
    flat = r.to_dict()
    json.dumps(flat)
    assert flat["mre_Fx"] == r.metrics["mre_Fx"] and flat["features_Fy"] == list(r.features["Fy"])
    assert not any(isinstance(v, dict) for v in flat.values())
    again = ev.evaluate(SensorSet.from_responses({"crown": ["U2"], "sidewall_l": ["U3"], "sidewall_r": ["A3", "A1"]}))
    assert again.cached and again.metrics == r.metrics and again.features == r.features
    assert ev.n_cached == 1
    np.testing.assert_array_equal(signals.values, before)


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


def _indices(names: list[str], fx: dict[str, float], fy: dict[str, float]) -> pd.DataFrame:
    return pd.DataFrame(
        {"slip_ratio": [fx.get(n, 0.05) for n in names], "slip_angle_deg": [fy.get(n, 0.05) for n in names]}, index=names
    )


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


def test_a_target_without_usable_features_gives_nan_not_a_crash(signals):
    values = signals.values.copy()
    k = signals.positions.index("crown")
    values[:, k, signals.responses.index("U2")] = 0.0
    flat = Signals(values, signals.angle, signals.conditions, signals.forces, signals.derived)
    ev = Evaluator(flat, default_catalog(), _none(noise=False))
    r = ev.evaluate(SensorSet((Placement("crown", "displacement", (2,)),)))
    assert r.features == {"Fx": (), "Fy": ()}
    assert all(math.isnan(r.metrics[f"{m}_{t}"]) for m in METRIC_NAMES for t in ("Fx", "Fy"))
    assert math.isnan(r.metrics["mre"])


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


def _set(count: int) -> SensorSet:
    return SensorSet((Placement("sidewall_r", "accelerometer", (1,), count),))


def test_count_averages_the_passages(signals):
    ev = Evaluator(signals, default_catalog(), _none())
    one, two, four = (ev.feature_table(_set(c)).to_numpy() for c in (1, 2, 4))
    # count = 2 shares passage 0 with count = 1: passage 1 = 2·mean − passage 0 where both are found.
    p0 = ev._passage("sidewall_r", "A1", 0).values
    p1 = ev._passage("sidewall_r", "A1", 1).values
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


# -------------------------------------------------------------- indices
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


# ------------------------------------------------------------ paper models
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
    assert len(ev._fits) == 2
    b = ev.evaluate(extra)
    assert len(ev._fits) == 3  # Fx reused, Fy refitted on the extra columns
    assert b.features["Fx"] == a.features["Fx"] and b.features["Fy"] != a.features["Fy"]
    assert all(b.metrics[f"{m}_Fx"] == a.metrics[f"{m}_Fx"] or math.isnan(a.metrics[f"{m}_Fx"]) for m in METRIC_NAMES)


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


# ------------------------------------------------------------ study default and speed settings
def test_default_estimator_is_the_study_default_and_an_explicit_one_is_kept():
    from placement.estimator import STUDY_DEFAULT

    assert dict(EvaluatorSettings().estimator) == STUDY_DEFAULT
    assert dict(EvaluatorSettings(estimator={}).estimator) == STUDY_DEFAULT
    paper = {"method": "newrb", "spread": 0.85}
    assert dict(EvaluatorSettings(estimator=paper).estimator) == paper  # not merged with the default
    with pytest.raises(ConfigError, match="blas_threads"):
        EvaluatorSettings(blas_threads=0)
    with pytest.raises(ConfigError, match="blas_threads"):
        EvaluatorSettings(blas_threads=True)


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


def test_pool_and_refit_folds_share_the_validated_error_not_the_pool_score(signals):
    """Both schemes validate the same pool network; only the search's pool score differs."""
    kw = dict(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200)
    a = Evaluator(signals, default_catalog(), _none(**kw)).evaluate(M3).metrics
    b = Evaluator(signals, default_catalog(), _none(**kw, fold_models="refit")).evaluate(M3).metrics
    validated = [k for k in a if "validation" in k]
    assert validated and all(a[k] == pytest.approx(b[k], rel=1e-9, nan_ok=True) for k in validated)
    assert a["mre"] != b["mre"] and 0.5 < a["mre"] / b["mre"] < 2.0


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


def test_an_evicted_pool_fit_is_refitted_exactly(signals, monkeypatch):
    """Only the latest pool fits are kept (memory); score_on of an older set refits the same network."""
    import placement.evaluate as evaluate_module

    monkeypatch.setattr(evaluate_module, "_POOL_MODELS_KEPT", 2)
    ev = Evaluator(signals, default_catalog(), _none(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=200))
    first = ev.evaluate(M3)
    source = ev.with_signals(signals)
    before = ev.score_on(M3, source)
    for s in (PAPER_MODELS["Model 1"], PAPER_MODELS["Model 2"], SensorSet.from_responses({"crown": ["U2"]})):
        ev.evaluate(s)
    assert len(ev._pool_models) == 2
    again = ev.score_on(M3, source)
    for t in ev.settings.targets:
        assert again[f"mre_{t}"] == pytest.approx(before[f"mre_{t}"], rel=1e-12)
        # With this evaluator's own signals as the source, score_on is the validated error
        # (to rounding: the source extracts the validation rows on their own).
        assert again[f"mre_{t}"] == pytest.approx(first.metrics[f"mre_validation_{t}"], rel=1e-9)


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
            a, b = ahead._passages[(p, r, k)], lazy._passage(p, r, k)
            assert a.names == b.names and a.warnings == b.warnings
            assert np.array_equal(a.values, b.values, equal_nan=True) and not a.values.flags.writeable
    s = SensorSet((Placement("sidewall_r", "accelerometer", (1,), 2), Placement("crown", "displacement", (2,), 1)))
    got, want = ahead.evaluate(s).metrics, lazy.evaluate(s).metrics
    assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True)
