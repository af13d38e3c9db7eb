"""Tests of placement.evaluate.settings: the evaluation settings and their checks."""

from __future__ import annotations

import math

import pytest

from placement.errors import ConfigError
from placement.evaluate import EvaluatorSettings
from placement.paper import PAPER_MODELS, PAPER_TABLE5_MRE_PCT
from placement.sensors import default_catalog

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
