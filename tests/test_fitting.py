"""Side-by-side fits: the same numbers and the same warning counts as one after another."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from sklearn.base import BaseEstimator, RegressorMixin

from placement.designs import make_design
from placement.errors import PlacementWarning
from placement.evaluate import Evaluator, EvaluatorSettings
from placement.fitting import FitPool, available_cores
from placement.sensors import SensorSet
from placement.tire import TireModel


class _Loud(PlacementWarning):
    pass


class _WarnsWithItsSize(RegressorMixin, BaseEstimator):
    """Warns once per training row over 10, so a warning tells which fit raised it."""

    def fit(self, X, y):
        for _ in range(len(X) - 10):
            warnings.warn("loud", _Loud, stacklevel=2)
        self.mean_ = float(np.mean(y))
        return self

    def predict(self, X):
        return np.full(len(X), self.mean_)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_each_fit_keeps_its_own_warnings(threads):
    rng = np.random.default_rng(0)
    jobs = [(rng.normal(size=(n, 2)), rng.normal(size=n)) for n in (11, 14, 12, 17, 10, 13)]
    out = FitPool(threads).fit_many(_WarnsWithItsSize(), jobs)
    assert [len(w) for _, w in out] == [1, 4, 2, 7, 0, 3]
    assert all(issubclass(w.category, _Loud) for _, ws in out for w in ws)
    assert [m.mean_ for m, _ in out] == [float(np.mean(y)) for _, y in jobs]


def test_warning_filters_are_restored_after_a_batch():
    before = list(warnings.filters)
    FitPool(2).fit_many(_WarnsWithItsSize(), [(np.zeros((12, 1)), np.zeros(12))] * 3)
    assert warnings.filters == before
    assert warnings.showwarning is warnings._showwarning_orig


def test_a_pickled_pool_starts_its_own_threads():
    import pickle

    pool = FitPool(2)
    pool.fit_many(_WarnsWithItsSize(), [(np.zeros((11, 1)), np.zeros(11))] * 2)
    copy = pickle.loads(pickle.dumps(pool))
    assert copy.threads == 2 and copy._executor is None
    assert len(copy.fit_many(_WarnsWithItsSize(), [(np.zeros((11, 1)), np.zeros(11))] * 2)) == 2


def test_available_cores_is_positive():
    assert 1 <= available_cores() <= (os.cpu_count() or 1)


def test_evaluator_with_threads_gives_identical_results():
    signals = TireModel().simulate(make_design("extended", n=60, seed=3), n_samples=256)
    settings = dict(validation_fraction=0.25, split="kfold", n_folds=4, n_bootstrap=300, seed=5, selection="none")
    one = Evaluator(signals, settings=EvaluatorSettings(**settings))
    two = Evaluator(signals, settings=EvaluatorSettings(**settings, threads=2))
    sets = [
        SensorSet.from_responses({"sidewall_r": ["A1", "A3"]}),
        SensorSet.from_responses({"crown": ["LE2"], "sidewall_l": ["U3"]}),
        SensorSet.from_responses({"shoulder_l": ["LE1", "LE2"]}),
    ]
    for s in sets:
        a, b = one.evaluate(s), two.evaluate(s)
        assert a.metrics.keys() == b.metrics.keys()
        for k, v in a.metrics.items():
            assert v == b.metrics[k] or (np.isnan(v) and np.isnan(b.metrics[k])), (s.key, k)
        assert a.warnings == b.warnings, s.key
    # A new set's fits are made in one batch ahead: none is refitted one by one afterwards
    # (which is what a mismatch between the ahead-of-time and the cache keys would do).
    # With the closed-form folds (the default) that is one fit per target, in one batch.
    batches: list[int] = []
    for name in ("fit_many", "fit_folds_many"):
        method = getattr(two._scorer.fitter, name)
        setattr(two._scorer.fitter, name, lambda template, jobs, method=method: batches.append(len(jobs)) or method(template, jobs))
    two.evaluate(SensorSet.from_responses({"crown": ["A1", "A3"], "rim_l": ["U2"]}))
    assert two.closed_form and batches[0] == len(two.settings.targets) and not any(batches[1:]), batches


def test_threads_setting_is_checked():
    from placement.errors import ConfigError

    with pytest.raises(ConfigError, match="evaluation.threads"):
        EvaluatorSettings(threads=0)


def test_study_threads_share_the_cores_among_workers():
    from placement.config import parse_config
    from placement.pipeline import evaluation_threads

    auto = parse_config({"name": "t"}, check_data=False)
    assert evaluation_threads(auto, workers=1) == available_cores()
    assert evaluation_threads(auto, workers=available_cores() + 1) == 1
    fixed = parse_config({"name": "t", "evaluation": {"threads": 3}}, check_data=False)
    assert evaluation_threads(fixed, workers=4) == 3
    from placement.errors import ConfigError

    with pytest.raises(ConfigError, match="evaluation.threads"):
        parse_config({"name": "t", "evaluation": {"threads": 0}}, check_data=False)


def test_threads_do_not_change_what_a_study_is():
    """A study resumes with another thread count: the fingerprint ignores it (the numbers are the same)."""
    from placement.config import parse_config
    from placement.search import SearchSpace, config_fingerprint

    a = parse_config({"name": "t"}, check_data=False)
    b = parse_config({"name": "t", "evaluation": {"threads": 1}}, check_data=False)
    c = parse_config({"name": "t", "evaluation": {"n_folds": 4}}, check_data=False)
    space = SearchSpace.from_config(a.space)
    assert config_fingerprint(a, space) == config_fingerprint(b, space)
    assert config_fingerprint(a, space) != config_fingerprint(c, space)


def test_fork_map_keeps_the_order_and_runs_in_forked_children_where_it_can() -> None:
    from placement.fitting import can_fork, fork_map

    parent = os.getpid()
    base = 10  # read by the children from their forked memory, never pickled
    got = fork_map(lambda x: (x + base, os.getpid()), list(range(7)), 2)
    assert [v for v, _ in got] == list(range(10, 17))
    assert all(pid != parent for _, pid in got) == can_fork()
    assert fork_map(lambda x: (x, os.getpid()), [1, 2], 1) == [(1, parent), (2, parent)]
