"""Tests of placement.evaluate.evaluator: the facade's contract, its checks and its result cache."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from placement.data import Signals
from placement.errors import ConfigError, DataError
from placement.evaluate import EvaluationResult, Evaluator
from placement.metrics import METRIC_NAMES
from placement.sensors import Placement, SensorSet, default_catalog

from ._common import M3, _none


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
