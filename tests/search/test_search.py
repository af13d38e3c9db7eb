"""The outer loop's mechanics: encoding, dedup cache, constraints, enqueueing, resume, samplers.

The inner loop here is a small analytic scorer (``Scorer``), not the real
evaluator: these tests are about the search, and need exact, known errors.  The
real evaluator runs in tests/test_run.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement import search
from placement.storage import mask_url, resolve
from placement.config import parse_config
from placement.errors import ConfigError
from placement.report.tables import non_dominated, pareto_frame, trials_frame
from placement.sensors import Placement, SensorSet, default_catalog

CATALOG = default_catalog()


@dataclass
class Result:
    cost: float
    metrics: dict
    features: dict
    fallback: dict
    timings: dict = field(default_factory=lambda: {"total": 0.0})
    warnings: dict = field(default_factory=dict)


class Scorer:
    """Error = 1 / (1 + channels), NaN for sets with only strain gauges; counts calls."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def evaluate(self, s: SensorSet) -> Result:
        self.calls.append(s.key)
        channels = len(s.channels(CATALOG))
        only_strain = all(p.sensor == "strain_gauge" for p in s)
        e = float("nan") if only_strain else 1.0 / (1.0 + channels)
        metrics = {"mre": e, "mre_Fx": e, "mre_Fy": e / 2 if math.isfinite(e) else e}
        return Result(s.cost(CATALOG), metrics, {"Fx": ("crown.A1.h0",), "Fy": ()}, {"Fx": False, "Fy": True})


def small_config(**search_kw) -> object:
    return parse_config(
        {
            "name": "unit",
            "space": {"positions": ["sidewall_l", "crown", "sidewall_r"], "types": ["accelerometer", "displacement", "strain_gauge"], "max_count": 2},
            "search": {"n_trials": 30, **search_kw},
        },
        check_data=False,
    )


# ---------------------------------------------------------------------- encoding


def test_space_counts_and_flat_parameters() -> None:
    config = small_config()
    space = search.SearchSpace.from_config(config.space)
    assert len(space.cells) == 9
    dists = space.distributions()
    assert len(dists) == 18 and list(dists)[:2] == ["n_sidewall_l_accelerometer", "axes_sidewall_l_accelerometer"]
    # per cell: empty, or count 1..2 times 7 axis subsets
    assert space.n_configurations() == 15**9


def test_space_channels_are_exactly_those_its_sets_read() -> None:
    """Every channel an enumerated set reads, at the largest count it is read with, and no other."""
    config = parse_config(
        {"name": "c", "space": {"positions": ["crown", "sidewall_r"], "types": ["accelerometer", "strain_gauge"], "axes": {"accelerometer": ["1", "13"], "strain_gauge": ["2"]}, "max_count": 2}},
        check_data=False,
    )
    space = search.SearchSpace.from_config(config.space)
    catalog = config.catalog()
    read: dict[tuple[str, str], int] = {}
    for s in space.enumerate():
        for p, r, c in s.channels(catalog):
            read[(p, r)] = max(read.get((p, r), 0), c)
    got = {(p, r): c for p, r, c in space.channels(catalog)}
    assert got == read and len(got) == 6  # A1, A3, LE2 at both positions, counts up to 2


def test_enumeration_is_exhaustive_and_distinct() -> None:
    config = parse_config({"name": "e", "space": {"positions": ["crown", "sidewall_r"], "types": ["accelerometer"], "axes": {"accelerometer": ["1", "13"]}, "max_count": 2}}, check_data=False)
    space = search.SearchSpace.from_config(config.space)
    keys = [s.key for s in space.enumerate()]
    assert len(keys) == len(set(keys)) == space.n_configurations() - 1 == 5 * 5 - 1


@settings(max_examples=80, deadline=None)
@given(data=st.data())
def test_encode_decode_round_trip(data) -> None:
    config = small_config()
    space = search.SearchSpace.from_config(config.space)
    placements = []
    for p, t in space.cells:
        n = data.draw(st.integers(0, space.max_count[p]))
        if n:
            axes = data.draw(st.sampled_from(space.axes[t]))
            placements.append(Placement(p, t, tuple(int(a) for a in axes), n))
    s = SensorSet(tuple(placements))
    params = space.encode(s)
    assert set(params) == set(space.distributions())
    assert space.decode(params).key == s.key


def test_encode_rejects_outside_space() -> None:
    space = search.SearchSpace.from_config(small_config().space)
    with pytest.raises(ConfigError, match="rim_l: accelerometer is not in the search space"):
        space.encode(SensorSet.from_responses({"rim_l": ["A1"]}))
    with pytest.raises(ConfigError, match="count 3 exceeds space.max_count 2"):
        space.encode(SensorSet.from_responses({"crown": ["A1"]}, count=3))


# ------------------------------------------------------------------- dominance


def brute_non_dominated(p: np.ndarray) -> np.ndarray:
    keep = np.ones(len(p), dtype=bool)
    for i in range(len(p)):
        for j in range(len(p)):
            if np.all(p[j] <= p[i]) and np.any(p[j] < p[i]):
                keep[i] = False
    return keep


@settings(max_examples=150, deadline=None)
@given(
    pts=st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6), st.integers(0, 3)), min_size=0, max_size=25),
    m=st.sampled_from([2, 3]),
)
def test_non_dominated_matches_brute_force(pts, m) -> None:
    p = np.array(pts, dtype=float).reshape(-1, 3)[:, :m]
    assert np.array_equal(non_dominated(p), brute_non_dominated(p))


# ------------------------------------------------------------------- objective


def run(config, *, storage=None, fresh=False, scorer=None, baselines=None, sparse=()):
    space = search.SearchSpace.from_config(config.space)
    scorer = scorer or Scorer()
    objective = search.Objective(scorer, space, CATALOG, metric_names=config.metric_names(), budget=config.search.budget, max_mre=config.search.max_mre)
    spec = resolve(storage or "memory", results_dir=".")
    out = search.run_search(
        config,
        objective,
        spec=spec,
        baselines=config.baseline_sets() if baselines is None else baselines,
        sparse=sparse,
        fresh=fresh,
        progress=False,
    )
    return out, scorer


def test_duplicates_come_from_the_cache_with_duplicate_of() -> None:
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    config = small_config(n_trials=60, sampler="random")
    out, scorer = run(config)
    trials = out.study.get_trials()
    assert len(trials) == 60
    # every configuration was evaluated exactly once
    assert len(scorer.calls) == len(set(scorer.calls))
    by_key: dict[str, int] = {}
    n_dup = 0
    for t in trials:
        key = t.user_attrs["config_key"]
        if "duplicate_of" in t.user_attrs:
            n_dup += 1
            first = out.study.trials[t.user_attrs["duplicate_of"]]
            assert first.user_attrs["config_key"] == key and "duplicate_of" not in first.user_attrs
            assert t.state == first.state and t.values == first.values
        else:
            assert key not in by_key
            by_key[key] = t.number
    assert n_dup == out.n_duplicates
    # the enqueued baselines are the first trials, in order
    names = [t.user_attrs.get("enqueued_as") for t in trials[:3]]
    assert names == ["paper_model_1", "paper_model_2", "paper_model_3"]
    assert [t.user_attrs["config_key"] for t in trials[:3]] == [s.key for s in config.baseline_sets().values()]


def test_repeated_enqueued_configuration_is_a_duplicate() -> None:
    config = small_config(n_trials=4)
    same = SensorSet.from_responses({"crown": ["A1"]})
    out, scorer = run(config, baselines={"a": same}, sparse=[same, SensorSet.from_responses({"crown": ["U2"]})])
    assert out.enqueued == ["a", "sparse_2"]  # the repeat is not enqueued twice
    assert scorer.calls[:2] == [same.key, SensorSet.from_responses({"crown": ["U2"]}).key]


def test_metrics_values_and_user_attributes() -> None:
    config = small_config(n_trials=3)
    out, _ = run(config)
    t = out.study.trials[0]  # paper model 1: sidewall_r accelerometer A1, A3
    assert t.values == pytest.approx([45.0, 1.0 / 3.0])
    assert t.user_attrs["cost"] == 45.0 and t.user_attrs["feasible"] is True
    assert t.user_attrs["result"]["metrics"]["mre_Fy"] == pytest.approx(1.0 / 6.0)
    assert t.user_attrs["result"]["features"] == {"Fx": ["crown.A1.h0"], "Fy": []}
    assert t.user_attrs["description"] == "sidewall_r: accelerometer [A1, A3] ×1"
    assert out.study.metric_names == ["cost", "mre"]


def test_per_force_objectives() -> None:
    config = parse_config({"name": "pf", "space": {"positions": ["crown", "sidewall_r", "sidewall_l"], "types": ["accelerometer", "displacement"]}, "search": {"n_trials": 3, "objectives": "per_force"}}, check_data=False)
    out, _ = run(config)
    assert out.study.metric_names == ["cost", "mre_Fx", "mre_Fy"]
    assert out.study.trials[0].values == pytest.approx([45.0, 1 / 3, 1 / 6])


def test_budget_constraint_and_feasibility() -> None:
    config = small_config(n_trials=40, budget=80.0, sampler="random")
    out, _ = run(config)
    for t in out.study.get_trials(states=(optuna.trial.TrialState.COMPLETE,)):
        assert t.constraints["budget"] == pytest.approx(t.user_attrs["cost"] - 80.0)
        assert t.user_attrs["feasible"] is (t.user_attrs["cost"] <= 80.0)
    # optuna's own front respects the constraint
    assert all(t.user_attrs["cost"] <= 80.0 for t in out.study.best_trials)


class PercentScorer(Scorer):
    """The evaluator's unit: MRE in per cent (Scorer's error × 100)."""

    def evaluate(self, s: SensorSet) -> Result:
        r = super().evaluate(s)
        r.metrics = {k: 100.0 * v for k, v in r.metrics.items()}
        return r


def test_max_mre_constraint_is_in_per_cent_like_the_mre_column() -> None:
    # search.max_mre: 30 means 30 %; the errors here are 100 / (1 + channels) %, so sets of
    # two or more channels (<= 33.3 %) split around it: 1 channel 50 %, 2 channels 33.3 %, 3+ <= 25 %.
    config = small_config(n_trials=40, max_mre=30.0, sampler="random")
    out, _ = run(config, scorer=PercentScorer())
    done = out.study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert {t.user_attrs["feasible"] for t in done} == {True, False}
    for t in done:
        mre = t.user_attrs["mre"]
        assert mre > 1.0  # per cent, never a fraction
        assert t.constraints["max_mre"] == pytest.approx(mre - 30.0)
        assert t.user_attrs["feasible"] is (mre <= 30.0)
    assert all(t.user_attrs["mre"] <= 30.0 for t in out.study.best_trials)


def test_undefined_error_is_a_failed_trial_with_its_attributes() -> None:
    config = small_config(n_trials=2)
    strain_only = SensorSet.from_responses({"crown": ["LE2"]})
    out, _ = run(config, baselines={"strain": strain_only, "empty": SensorSet(())})
    first, second = out.study.trials
    assert first.state == optuna.trial.TrialState.FAIL
    assert first.user_attrs["feasible"] is False and "undefined" in first.user_attrs["reason"]
    assert second.state == optuna.trial.TrialState.FAIL and second.user_attrs["reason"] == "empty sensor set"
    table = trials_frame(out.study.trials, targets=["Fx", "Fy"])
    assert list(table["state"]) == ["FAIL", "FAIL"] and not table["feasible"].any()


@pytest.mark.parametrize("responses", [{"crown": ["A1"]}, {"crown": ["LE2"]}])
def test_record_returns_the_finished_trial_as_stored(responses: dict) -> None:
    space = search.SearchSpace.from_config(small_config().space)
    objective = search.Objective(Scorer(), space, CATALOG)
    study = optuna.create_study(directions=["minimize", "minimize"])
    study.enqueue_trial(space.encode(SensorSet.from_responses(responses)))
    trial = study.ask()
    answer, attrs = objective.resolve(space.suggest(trial), trial.number, None)
    frozen = objective.record(trial, answer, attrs)
    stored = study.get_trials()[0]
    assert frozen.state == stored.state == (optuna.trial.TrialState.COMPLETE if answer.values else optuna.trial.TrialState.FAIL)
    assert frozen.values == stored.values and frozen.user_attrs == stored.user_attrs
    assert frozen.user_attrs["config_key"] == SensorSet.from_responses(responses).key


def test_clean_makes_results_json_safe() -> None:
    raw = {1: [1.5, float("nan"), np.float64(2.0), np.float32(math.inf), np.int64(3), 4, True, np.bool_(False), ("x", None)], "d": {"e": -math.inf}}
    clean = search.objective.json_safe(raw)
    assert clean == {"1": [1.5, None, 2.0, None, 3, 4, True, False, ["x", None]], "d": {"e": None}}
    assert [type(v) for v in clean["1"][:8]] == [float, type(None), float, type(None), int, int, bool, bool]


def test_resume_runs_only_the_missing_trials_and_primes_the_cache(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 's.db'}"
    config = small_config(n_trials=8)
    storage = url
    out1, scorer1 = run(config, storage=storage)
    first = [(t.number, t.user_attrs["config_key"], t.values) for t in out1.study.trials]
    storage2 = url
    out2, scorer2 = run(config.with_overrides(n_trials=14), storage=storage2)
    assert (out2.created, out2.n_before, out2.n_run) == (False, 8, 6)
    trials = out2.study.trials
    assert [t.number for t in trials] == list(range(14))
    assert [(t.number, t.user_attrs["config_key"], t.values) for t in trials[:8]] == first
    # nothing evaluated twice across the two runs, baselines not re-enqueued
    assert not set(scorer1.calls) & set(scorer2.calls)
    assert sum(1 for t in trials if "enqueued_as" in t.user_attrs) == 3
    # a third run with the same count does nothing
    storage3 = url
    out3, scorer3 = run(config.with_overrides(n_trials=14), storage=storage3)
    assert out3.n_run == 0 and not scorer3.calls and len(out3.study.trials) == 14


def test_resume_refuses_a_different_study_and_fresh_starts_over(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 's.db'}"
    config = small_config(n_trials=4)
    run(config, storage=url)
    other = parse_config({**config.model_dump(), "seed": 5}, check_data=False)
    with pytest.raises(ConfigError, match="rerun with --fresh"):
        run(other, storage=url)
    out, _ = run(other, storage=url, fresh=True)
    assert out.created and len(out.study.trials) == 4


@pytest.mark.parametrize("name", ["nsga2", "tpe", "random"])
def test_samplers_are_seeded(name: str) -> None:
    config = small_config(n_trials=25, sampler=name)
    a, _ = run(config, baselines={})
    b, _ = run(config, baselines={})
    assert [t.params for t in a.study.trials] == [t.params for t in b.study.trials]


def test_nsga2_population_follows_the_budget() -> None:
    assert search.default_population(100) == 10
    assert search.default_population(30) == 8
    assert search.default_population(5000) == 50
    s = search.make_sampler("nsga2", seed=0, n_trials=400)
    assert isinstance(s, optuna.samplers.NSGAIISampler)


def test_front_of_a_search_is_the_non_dominated_feasible_subset() -> None:
    config = small_config(n_trials=50, sampler="random", budget=120.0)
    out, _ = run(config)
    table = trials_frame(out.study.trials, targets=["Fx", "Fy"])
    front = pareto_frame(table, objectives=["cost", "mre"])
    ok = table[(table.state == "COMPLETE") & table.feasible].drop_duplicates("config_key")
    pts = ok[["cost", "mre"]].to_numpy()
    expected = set(ok.loc[brute_non_dominated(pts), "config_key"])
    assert set(front["config_key"]) == expected
    assert front["cost"].is_monotonic_increasing
    assert (front["cost"] <= 120.0).all()
    # optuna agrees on the objective values of the front
    optuna_front = {tuple(t.values) for t in out.study.best_trials}
    assert {tuple(v) for v in front[["cost", "mre"]].to_numpy()} == optuna_front


def test_sparse_layouts_follow_the_indices() -> None:
    space = search.SearchSpace.from_config(small_config().space)
    idx = pd.DataFrame(
        {"slip_ratio": [0.9, 0.1, 0.2, 0.7], "slip_angle_deg": [0.0, 0.95, 0.1, 0.2]},
        index=["sidewall_r.A1.h0", "sidewall_l.U3.h1", "crown.LE2.h0", "crown.U2.S"],
    )
    layouts = search.sparse_layouts(idx, space, CATALOG, driving_inputs={"Fx": ["slip_ratio"], "Fy": ["slip_angle_deg"]}, targets=["Fx", "Fy"], n=3)
    keys = [s.key for s in layouts]
    assert keys[:3] == ["sidewall_r:accelerometer:1x1", "sidewall_l:displacement:3x1", "crown:displacement:2x1"]
    # plus the union of each force's best channel
    assert keys[3] == "sidewall_l:displacement:3x1|sidewall_r:accelerometer:1x1"


def test_mask_url_masks_passwords() -> None:
    shown = mask_url("postgresql+psycopg2://user:secret@db.example:5432/studies")
    assert "secret" not in shown and "user" in shown and "db.example" in shown
    assert mask_url("sqlite:////tmp/a.db") == "sqlite:////tmp/a.db"


def _fingerprint(config) -> str:
    return search.config_fingerprint(config, search.SearchSpace.from_config(config.space))


def test_data_tires_written_out_at_its_default_is_the_study_without_the_key() -> None:
    import yaml

    from placement.config import TiresConfig, load_config

    root = Path(__file__).resolve().parents[2]
    written = yaml.safe_load(yaml.safe_dump(TiresConfig().model_dump()))  # as a study file spells it
    bare = parse_config({"name": "t"}, check_data=False)
    assert _fingerprint(bare) == _fingerprint(parse_config({"name": "t", "data": {"tires": written}}, check_data=False))
    assert _fingerprint(bare) != _fingerprint(parse_config({"name": "t", "data": {"tires": {**written, "spread": {}}}}, check_data=False))
    assert _fingerprint(bare) != _fingerprint(parse_config({"name": "t", "data": {"tires": "nominal"}}, check_data=False))
    dataset = {"name": "t", "data": {"source": "dataset", "path": "tire.npz"}, "sensitivity": {"source": "model"}}
    with_key = {**dataset, "data": {**dataset["data"], "tires": "nominal"}}
    assert _fingerprint(parse_config(dataset, check_data=False)) == _fingerprint(parse_config(with_key, check_data=False))
    # The shipped studies keep the fingerprints they were stored with, so results/ of the release before resume.
    assert _fingerprint(load_config(root / "studies" / "default.yaml")) == "5afe892300a9c69a"
    assert _fingerprint(load_config(root / "studies" / "paper.yaml")) == "0a47702da585153e"
