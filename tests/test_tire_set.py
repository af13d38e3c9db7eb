"""Several tires of your own: one dataset file per tire, whole tires held out.

Three variant tires of the embedded model play three tires of a user's line
(``variant_model``); each is saved as its own dataset file.  The checks: the
files stack into one labelled :class:`Signals`, files that differ are refused in
one line naming both, the validation block and every fold keep each tire whole,
and a study on the command line names the held-out tire in its reports.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from placement.config import parse_config
from placement.data import concat, load_datasets, tire_groups
from placement.designs import extended_design
from placement.errors import ConfigError, DataError, PlacementWarning
from placement.evaluate import Evaluator, EvaluatorSettings, pooled_indices
from placement.folds import group_splits, tire_block
from placement.run import main as run_main
from placement.tire.variants import variant_model

N_SAMPLES = 128
N_CONDITIONS = 24
TIRES = {
    "tire_a": {},
    "tire_b": {"radial_stiffness_N_per_m": 0.08, "contact_length_m": -0.05},
    "tire_c": {"radial_stiffness_N_per_m": -0.06, "cornering_stiffness_N_per_rad": 0.1},
}
SPACE = {"positions": ["crown", "sidewall_l"], "types": ["accelerometer"], "max_count": 1}


def _simulate(deviations: dict, seed: int, n_samples: int = N_SAMPLES, n: int = N_CONDITIONS):
    conditions = extended_design(n, seed=seed)
    return variant_model(deviations).simulate(conditions, n_samples=n_samples)


@pytest.fixture(scope="module")
def tire_files(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("tires")
    return {name: _simulate(dev, seed=i).save(root / f"{name}.npz") for i, (name, dev) in enumerate(TIRES.items())}


def _raw(paths, **evaluation) -> dict:
    return {
        "name": "three_tires",
        "seed": 1,
        "targets": ["Fx", "Fy"],
        "data": {"source": "dataset", "path": [str(p) for p in paths], "n_samples": N_SAMPLES},
        "sensitivity": {"source": "model", "selection": "none", "n_nodes": 3},
        "space": SPACE,
        "evaluation": {"n_bootstrap": 200, "n_folds": 2, "threads": 1, **evaluation},
        "search": {"n_trials": 4, "n_sparse": 0, "storage": "memory"},
        "baselines": {"crown": {"crown": ["A1"]}},
        "report": {"figures": False},
    }


# ------------------------------------------------------------------ stacking


def test_files_stack_into_one_labelled_signals(tire_files):
    signals = load_datasets(list(tire_files.values()))
    assert len(signals) == 3 * N_CONDITIONS
    assert list(dict.fromkeys(signals.tires)) == list(TIRES)
    assert (signals.tires == "tire_b").sum() == N_CONDITIONS
    np.testing.assert_array_equal(tire_groups(signals), signals.tires)
    # one file keeps today's single dataset (no labels, no grouping)
    one = load_datasets(str(tire_files["tire_a"]))
    assert one.tires is None and tire_groups(one) is None


def test_concat_prefixes_a_file_own_labels_and_ignores_dtype():
    a = _simulate({}, seed=0, n=4)
    b = dataclasses.replace(_simulate({}, seed=1, n=4), tires=np.array(["x", "x", "y", "y"]))
    b = dataclasses.replace(b, values=b.values.astype(np.float64))
    both = concat([("a", a), ("line", b)])
    assert list(both.tires) == ["a"] * 4 + ["line/x", "line/x", "line/y", "line/y"]
    assert both.values.dtype == np.float64
    with pytest.raises(DataError, match="given twice"):
        concat([("a", a), ("a", a)])


def test_every_condition_its_own_tire_keeps_the_condition_split():
    signals = _simulate({}, seed=0, n=20)
    line = dataclasses.replace(signals, tires=np.array([f"t{i}" for i in range(20)]))
    assert tire_groups(line) is None
    s = EvaluatorSettings(selection="none", validation_fraction=0.2, split="kfold", n_folds=3, n_bootstrap=100)
    plain, labelled = Evaluator(signals, settings=s), Evaluator(line, settings=s)
    np.testing.assert_array_equal(plain.validation, labelled.validation)
    for (tr1, te1), (tr2, te2) in zip(plain.splits, labelled.splits):
        np.testing.assert_array_equal(tr1, tr2)
        np.testing.assert_array_equal(te1, te2)
    assert labelled.held_out_tires == []


def test_other_angle_grid_refused_naming_both_files(tmp_path, tire_files):
    coarse = _simulate({}, seed=5, n_samples=256).save(tmp_path / "tire_d.npz")
    with pytest.raises(DataError) as info:
        load_datasets([tire_files["tire_a"], coarse])
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("tire_d.npz has a 256-angle grid, tire_a.npz 128;")
    with pytest.raises(ConfigError, match=r"^data.path: tire_d.npz has a 256-angle grid, tire_a.npz 128; export"):
        parse_config(_raw([tire_files["tire_a"], coarse]))


def test_other_channels_refused_naming_both_files(tmp_path, tire_files):
    full = _simulate({}, seed=6)
    keep = [i for i, p in enumerate(full.positions) if p != "rim_r"]
    fewer = dataclasses.replace(full, values=full.values[:, keep], positions=tuple(full.positions[i] for i in keep)).save(tmp_path / "tire_e.npz")
    with pytest.raises(DataError, match=r"^tire_e.npz lacks positions \['rim_r'\] that tire_a.npz has;"):
        load_datasets([tire_files["tire_a"], fewer])
    responses = dataclasses.replace(full, values=full.values[:, :, ::-1], responses=tuple(reversed(full.responses))).save(tmp_path / "tire_f.npz")
    with pytest.raises(DataError, match=r"^tire_f.npz lists its responses in another order than tire_a.npz"):
        load_datasets([tire_files["tire_a"], responses])


def test_duplicate_stems_refused(tmp_path, tire_files):
    other = tmp_path / "again"
    other.mkdir()
    copy = _simulate({}, seed=7).save(other / "tire_a.npz")
    with pytest.raises(DataError, match="same name 'tire_a'"):
        load_datasets([tire_files["tire_a"], copy])


# ------------------------------------------------------------------ the split


def _evaluator(tire_files, **settings) -> Evaluator:
    signals = load_datasets(list(tire_files.values()))
    base = dict(selection="none", validation_fraction=0.34, split="kfold", n_folds=2, n_bootstrap=100, seed=4, validation_seed=9)
    return Evaluator(signals, settings=EvaluatorSettings(**{**base, **settings}))


@pytest.mark.parametrize("split", ["kfold", "holdout"])
def test_folds_never_split_a_tire_and_the_held_out_tire_is_never_trained_on(tire_files, split):
    ev = _evaluator(tire_files, split=split, n_repeats=2)
    tires = ev.signals.tires
    held = ev.held_out_tires
    assert len(held) == 1  # round(0.34 · 3)
    assert set(tires[ev.validation]) == set(held) and not set(tires[ev.pool]) & set(held)
    assert np.isin(tires, held).sum() == ev.validation.size
    for train, test in ev.splits:
        assert not set(tires[train]) & set(tires[test])
        assert not set(tires[train]) & set(held) and not set(tires[test]) & set(held)
        assert set(np.concatenate([train, test])) == set(ev.pool)


def test_hold_out_names_the_tire(tire_files):
    ev = _evaluator(tire_files, hold_out=("tire_b",))
    assert ev.held_out_tires == ["tire_b"]
    assert set(ev.signals.tires[ev.validation]) == {"tire_b"}
    with pytest.raises(ConfigError, match=r"^evaluation.validation.hold_out: unknown tire 'tire_z'; the tires are \['tire_a', 'tire_b', 'tire_c'\]$"):
        _evaluator(tire_files, hold_out=("tire_z",))
    with pytest.raises(ConfigError, match=r"^evaluation.validation.hold_out: unknown tire 'tire_z'; the tires are"):
        parse_config(_raw(tire_files.values(), validation={"by": "tire", "hold_out": ["tire_z"]}))


def test_too_many_folds_for_the_pool_tires_refused(tire_files):
    with pytest.raises(ConfigError, match=r"^evaluation.n_folds: 3 folds for 2 tires in the search pool .*use n_folds: 2 or fewer"):
        _evaluator(tire_files, n_folds=3)


def test_by_condition_keeps_the_condition_split(tire_files):
    ev = _evaluator(tire_files, validation_by="condition")
    assert ev.held_out_tires == []
    assert len(set(ev.signals.tires[ev.validation])) > 1  # a condition split mixes the tires


def test_one_tire_with_by_tire_refused_naming_the_fix(tire_files):
    raw = _raw([tire_files["tire_a"]], validation={"by": "tire"})
    with pytest.raises(ConfigError, match=r"^evaluation.validation.by: tire needs several tires, and the data has 1; list one dataset file per tire in data.path"):
        parse_config(raw)
    # without by, a list of one is today's condition split
    parse_config(_raw([tire_files["tire_a"]]))


def test_group_splits_and_tire_block_are_seeded():
    groups = np.repeat(np.array(["a", "b", "c", "d", "e"]), 4)
    assert [t.tolist() for t in tire_block(groups, 0.4, seed=3)] == [t.tolist() for t in tire_block(groups, 0.4, seed=3)]
    pool, val = tire_block(groups, 0.4, seed=3)
    assert len(set(groups[val])) == 2
    a = group_splits(groups, kind="kfold", n_folds=5, n_repeats=2, test_fraction=0.2, seed=1)
    b = group_splits(groups, kind="kfold", n_folds=5, n_repeats=2, test_fraction=0.2, seed=1)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    assert len(a) == 10 and all(len(set(groups[test])) == 1 for _, test in a)


def test_per_tire_validation_equals_the_pooled_one_with_one_held_out_tire(tire_files):
    from placement.sensors import Placement, SensorSet

    ev = _evaluator(tire_files, hold_out=("tire_c",))
    sensor_set = SensorSet([Placement("crown", "accelerometer", (1, 2), 1)])
    result = ev.evaluate(sensor_set)
    table = ev.validation_by_tire(sensor_set)
    assert list(table["tire"]) == ["tire_c"] and int(table["n_conditions"][0]) == N_CONDITIONS
    assert table["mre"][0] == pytest.approx(result.metrics["mre_validation"], rel=1e-9)
    assert table["mre_lo"][0] <= table["mre"][0] <= table["mre_hi"][0]


# ------------------------------------------------------------------ sensitivity


def test_pooled_indices_average_each_tire():
    a = pd.DataFrame({"slip_ratio": [0.2, 0.8], "load_N": [0.5, np.nan]}, index=["f1", "f2"])
    b = pd.DataFrame({"slip_ratio": [0.4, 0.6], "load_N": [0.1, 0.3]}, index=["f1", "f2"])
    pooled = pooled_indices({"a": a, "b": b})
    assert list(pooled.index) == ["f1", "f2"]
    assert pooled.loc["f1", "slip_ratio"] == pytest.approx(0.3)
    assert pooled.loc["f2", "load_N"] == pytest.approx(0.3)  # undefined on a: b's alone


def test_sensitivity_pooled_vs_named(tmp_path):
    from placement import pipeline
    from placement.sensitivity import design

    raw = {
        "name": "sens_tires",
        "data": {"source": "model", "design": {"name": "extended", "n": 16}, "n_samples": N_SAMPLES},
        "sensitivity": {"source": "model", "n_nodes": 3},
        "targets": ["Fx", "Fy"],
        "space": SPACE,
        "baselines": {"crown": {"crown": ["A1"]}},
        "report": {"figures": False},
    }
    config = parse_config(raw)
    d = design(config.distributions(), n_nodes=3)
    paths = []
    for name, dev in list(TIRES.items())[:2]:
        paths.append(variant_model(dev).simulate(d.conditions, n_samples=N_SAMPLES).save(tmp_path / f"mdrm_{name}.npz"))
    sens = {**raw["sensitivity"], "source": "dataset", "path": [str(p) for p in paths]}
    named_a = parse_config({**raw, "sensitivity": {**sens, "tire": "mdrm_tire_a"}})
    named_b = parse_config({**raw, "sensitivity": {**sens, "tire": "mdrm_tire_b"}})
    pooled = parse_config({**raw, "sensitivity": {**sens, "tire": "pooled"}})
    default = parse_config({**raw, "sensitivity": sens})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        idx = {}
        for key, cfg in (("a", named_a), ("b", named_b), ("pooled", pooled), ("default", default)):
            runs, text = pipeline.sensitivity_runs(cfg)
            idx[key] = (pipeline.study_indices(cfg, runs), text)
    a, b = idx["a"][0], idx["b"][0]
    assert "tire mdrm_tire_a" in idx["a"][1] and "tire mdrm_tire_b" in idx["b"][1]
    assert not a.equals(b)
    expected = pd.concat([a, b], keys=["a", "b"]).groupby(level=1, sort=False).mean().reindex(a.index)
    pd.testing.assert_frame_equal(idx["pooled"][0], expected)
    pd.testing.assert_frame_equal(idx["default"][0], expected)
    assert "averaged over the tires" in idx["pooled"][1]
    with pytest.raises(ConfigError, match=r"^sensitivity.tire: unknown tire 'tire_q'; use pooled or one of \['mdrm_tire_a', 'mdrm_tire_b'\]"):
        parse_config({**raw, "sensitivity": {**sens, "tire": "tire_q"}})


# ------------------------------------------------------------------ the command line


def test_study_on_three_tire_files_names_the_held_out_tire(tmp_path, tire_files):
    raw = _raw([Path(p).name for p in tire_files.values()])
    raw["report"] = {"figures": False, "out": str(tmp_path / "res")}
    folder = Path(next(iter(tire_files.values()))).parent
    study = folder / "three_tires.yaml"  # relative data paths resolve against the study file's folder
    study.write_text(yaml.safe_dump(raw))
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert run_main([str(study), "--fresh"]) == 0
    out = tmp_path / "res"
    table = pd.read_csv(out / "validation_tires.csv")
    held = set(table["tire"])
    assert len(held) == 1 and held <= set(TIRES)
    assert {"set", "kind", "tire", "n_conditions", "mre", "mre_lo", "mre_hi"} <= set(table.columns)
    assert "crown" in set(table["set"])
    summary = (out / "summary.md").read_text()
    (tire,) = held
    assert f"validated on tires {tire} ({N_CONDITIONS} conditions), which the estimator never saw" in summary


def test_cli_refuses_hold_out_of_an_unknown_tire_and_writes_nothing(tmp_path, tire_files):
    raw = _raw(tire_files.values(), validation={"hold_out": ["nope"]})
    raw["report"] = {"figures": False, "out": str(tmp_path / "res")}
    study = tmp_path / "bad.yaml"
    study.write_text(yaml.safe_dump(raw))
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert run_main([str(study)]) == 2
    assert "evaluation.validation.hold_out: unknown tire 'nope'" in err.getvalue()
    assert not (tmp_path / "res").exists()


def test_stratified_fallback_keeps_every_tire_whole():
    from placement.folds import checked_splits, scored_counts

    # Fx is large on two of ten tires only: a fold of tires may miss both
    groups = np.repeat(np.array([f"t{i}" for i in range(10)]), 3)
    y = np.column_stack([np.where(np.isin(groups, ["t0", "t1"]), 1000.0, 1.0), np.linspace(100, 1000, 30)])
    kw = dict(targets=("Fx", "Fy"), kind="kfold", n_folds=2, n_repeats=1, test_fraction=0.2, threshold=0.05)
    for seed in range(50):
        raw = group_splits(groups, kind="kfold", n_folds=2, n_repeats=1, test_fraction=0.2, seed=seed)
        if scored_counts(y, raw, 0.05).min() == 0:
            break
    else:
        pytest.skip("no seed gave a fold without a scored condition")
    out, stratified = checked_splits(y, raw, seed=seed, groups=groups, **kw)
    assert stratified and scored_counts(y, out, 0.05).min() >= 1
    for train, test in out:
        assert not set(groups[train]) & set(groups[test])


def test_study_file_with_more_folds_than_pool_tires_refused(tire_files):
    with pytest.raises(ConfigError, match=r"^evaluation.n_folds: 5 folds for 2 tires in the search pool .*use n_folds: 2 or fewer"):
        parse_config(_raw(tire_files.values(), n_folds=5))
    parse_config(_raw(tire_files.values(), n_folds=5, validation={"by": "condition"}))
