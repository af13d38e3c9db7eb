"""The study-file schema: defaults, one-line errors with the key path, exit status 2, nothing written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from placement.config import AXIS_SUBSETS, SearchConfig, StudyConfig, load_config, parse_config
from placement.errors import ConfigError
from placement.paper import PAPER_BASELINES
from placement.names import POSITIONS
from placement.run import main

ROOT = Path(__file__).resolve().parents[1]


def write(tmp_path: Path, content: object, name: str = "study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content), encoding="utf-8")
    return path


# --------------------------------------------------------------------- defaults


def test_minimal_study_takes_documented_defaults(tmp_path: Path) -> None:
    config = load_config(write(tmp_path, {"search": {"n_trials": 5}}, "mine.yaml"))
    assert config.name == "mine"  # the file stem
    assert config.targets == ["Fx", "Fy"]
    assert config.search.sampler == "local"
    assert config.metric_names() == ["cost", "mre"]
    assert config.space.positions == list(POSITIONS)
    assert config.sensitivity.threshold == 0.6
    assert set(config.sensitivity.inputs) == {"slip_ratio", "slip_angle_deg"}
    assert config.results_dir() == Path("results") / "mine"
    # the paper's three models are the default baselines
    sets = config.baseline_sets()
    assert list(sets) == list(PAPER_BASELINES)
    assert sets["paper_model_3"].describe() == (
        "sidewall_l: displacement [U3] ×1; crown: displacement [U2] ×1; sidewall_r: accelerometer [A1, A3] ×1"
    )


def test_default_baselines_are_the_evaluators_paper_models() -> None:
    from placement.paper import PAPER_MODELS

    ours = {s.key for s in parse_config({"name": "x"}).baseline_sets().values()}
    assert ours == {s.key for s in PAPER_MODELS.values()}


def test_config_is_frozen_and_overrides_copy() -> None:
    config = parse_config({"name": "x"})
    with pytest.raises(Exception):
        config.seed = 3  # type: ignore[misc]
    new = config.with_overrides(n_trials=7, seed=4, out="elsewhere")
    assert (new.search.n_trials, new.seed, new.results_dir()) == (7, 4, Path("elsewhere"))
    assert (config.search.n_trials, config.seed) == (200, 0)


def test_catalog_overrides_change_costs() -> None:
    config = parse_config({"name": "x", "sensors": {"accelerometer": {"unit_cost": 100, "axis_cost": 1}}})
    s = config.baseline_sets()["paper_model_1"]  # one accelerometer, two axes
    assert s.cost(config.catalog()) == pytest.approx(102.0)


def test_axes_read_from_yaml_integers() -> None:
    config = load_config_text("name: x\nspace:\n  axes:\n    accelerometer: [13, 3, 31]\n")
    assert config.space.axis_options("accelerometer") == ["3", "13"]
    assert config.space.axis_options("displacement") == list(AXIS_SUBSETS)


def load_config_text(text: str) -> StudyConfig:
    return parse_config(yaml.safe_load(text), check_data=True)


def test_ready_studies_are_valid() -> None:
    for name in ("paper", "default", "tiny"):
        config = load_config(ROOT / "studies" / f"{name}.yaml")
        assert config.name == name
        assert {"paper_model_1", "paper_model_2", "paper_model_3"} <= set(config.baselines)


def test_dataset_source_resolves_relative_path_and_checks_channels(tmp_path: Path) -> None:
    from placement.data import Signals

    n, samples = 6, 64
    signals = Signals(
        values=np.random.default_rng(0).normal(size=(n, 1, 2, samples)),
        angle=np.linspace(-np.pi, np.pi, samples, endpoint=False),
        conditions=pd.DataFrame({c: np.full(n, 0.1) for c in ("slip_ratio", "slip_angle_deg", "load_N", "pressure_MPa", "speed_kmh", "friction")}),
        forces=pd.DataFrame({"Fx": np.arange(n), "Fy": np.arange(n), "Fz": np.arange(n)}),
        derived=pd.DataFrame({c: np.ones(n) for c in ("contact_half_length_m", "deflection_m", "spin_rad_s", "rolling_radius_m", "liner_radius_m")}),
        positions=("crown",),
        responses=("A1", "A3"),
    )
    (tmp_path / "data").mkdir()
    signals.save(tmp_path / "data" / "rig.npz")
    good = {
        "name": "rig",
        "data": {"source": "dataset", "path": "data/rig.npz"},
        "space": {"positions": ["crown"], "types": ["accelerometer"], "axes": {"accelerometer": ["1", "3", "13"]}},
        "baselines": {"one": {"crown": ["A1"]}},
        "sensitivity": {"source": "model"},
    }
    config = load_config(write(tmp_path, good))
    assert Path(config.data.path) == (tmp_path / "data" / "rig.npz").resolve()
    wide = {**good, "space": {"positions": ["crown"], "types": ["accelerometer"]}}
    with pytest.raises(ConfigError, match=r"^space: the dataset .* lacks channel crown\.A2"):
        load_config(write(tmp_path, wide))
    # a NaN sample is a user error of the file, reported before anything runs
    holed = signals.values.copy()
    holed[4, 0, 1, 7] = np.nan
    Signals(holed, signals.angle, signals.conditions, signals.forces, signals.derived, positions=signals.positions, responses=signals.responses).save(
        tmp_path / "data" / "rig.npz"
    )
    with pytest.raises(ConfigError, match=r"^data\.path: .*rig\.npz: signal crown A3 has a NaN or infinite value at condition row 4"):
        load_config(write(tmp_path, good))


# ------------------------------------------------------------------ bad files

BAD = [
    ("wrong type", {"search": {"n_trials": "many"}}, r"^search\.n_trials: must be an integer, got 'many'$"),
    ("bool for int", {"seed": True}, r"^seed: must be an integer, got True$"),
    ("unknown key", {"search": {"trails": 3}}, r"^search: unknown key 'trails'; did you mean 'n_trials'\?$"),
    ("unknown top key", {"sensor": {}}, r"^study file: unknown key 'sensor'; did you mean 'sensors'\?$"),
    ("unknown nested key", {"sensors": {"accelerometer": {"unit_cots": 3}}}, r"^sensors\.accelerometer: unknown key 'unit_cots'; did you mean 'unit_cost'\?$"),
    ("unknown position", {"space": {"positions": ["sidewal_r"]}}, r"^space\.positions: unknown position 'sidewal_r'; did you mean 'sidewall_r'\?$"),
    ("unknown type", {"space": {"types": ["acelerometer"]}}, r"^space\.types: unknown sensor type 'acelerometer'; did you mean 'accelerometer'\?$"),
    ("negative cost", {"sensors": {"accelerometer": {"unit_cost": -5}}}, r"^sensors\.accelerometer\.unit_cost: must be >= 0, got -5$"),
    ("zero budget", {"search": {"budget": 0}}, r"^search\.budget: must be > 0, got 0$"),
    ("empty space", {"space": {"positions": []}}, r"^space: the sensor space is empty"),
    ("zero counts", {"space": {"max_count": 0}}, r"^space: the sensor space is empty"),
    ("unreadable dataset", {"data": {"source": "dataset", "path": "missing.npz"}}, r"^data\.path: .*missing\.npz: no such dataset file"),
    ("bad distribution", {"sensitivity": {"inputs": {"slip_ratio": {"distribution": "beta"}}}}, r"^sensitivity\.inputs\.slip_ratio\.distribution: must be one of"),
    ("distribution key", {"sensitivity": {"inputs": {"slip_ratio": {"distribution": "uniform", "low": 0, "hi": 1}}}}, r"^sensitivity\.inputs\.slip_ratio: unknown key 'hi'; did you mean 'high'\?$"),
    ("negative sd", {"sensitivity": {"inputs": {"slip_ratio": {"distribution": "normal", "mean": 0.05, "sd": -1}}}}, r"^sensitivity\.inputs\.slip_ratio\.sd: must be > 0, got -1$"),
    ("unknown input", {"sensitivity": {"inputs": {"slip": {"distribution": "uniform", "low": 0, "high": 1}}}}, r"^sensitivity\.inputs: unknown input 'slip'; did you mean 'slip_ratio'\?$"),
    ("unknown target", {"targets": ["Fw"]}, r"^targets: unknown force 'Fw'"),
    ("bad sampler", {"search": {"sampler": "cmaes"}}, r"^search\.sampler: must be one of 'nsga2', 'tpe', 'random', 'gp' or 'local', got 'cmaes'$"),
    ("baseline outside space", {"space": {"types": ["accelerometer"]}}, r"^baselines\.paper_model_2\.sidewall_l: sensor type displacement is not in space\.types"),
    ("baseline response", {"baselines": {"m": {"crown": ["A4"]}}}, r"^baselines\.m\.crown: unknown response 'A4'; did you mean 'A3'\?$"),
    ("baseline count", {"baselines": {"m": {"crown": {"responses": ["A1"], "count": 3}}}}, r"^baselines\.m\.crown\.count: 3 exceeds space\.max_count 1"),
    ("design option", {"data": {"design": {"name": "extended", "nn": 3}}}, r"^data\.design: unknown option 'nn'"),
    ("design option value", {"data": {"design": {"name": "extended", "n": 0}}}, r"^data\.design\.n: expected an integer >= 2, got 0$"),
    ("design range", {"data": {"design": {"ranges": {"slip": [0, 1]}}}}, r"^data\.design\.ranges: unknown column 'slip'"),
    ("estimator value", {"estimator": {"spread": -1.0}}, r"^estimator\.spread: -1\.0 must be finite and > 0$"),
    ("estimator method", {"estimator": {"method": "newrbe"}}, r"^estimator\.method: 'newrbe' is not one of 'newrb', 'exact', 'ols'$"),
    ("estimator combination", {"estimator": {"spread": 0.85, "spread_grid": [1, 2]}}, r"^estimator\.spread_grid: only used with spread='auto'"),
    ("negative noise", {"sensors": {"displacement": {"noise": -1e-5}}}, r"^sensors\.displacement\.noise: must be >= 0, got -1e-05$"),
    ("unknown target Fq", {"targets": ["Fq"]}, r"^targets: unknown force 'Fq'; did you mean 'F[xyz]'\?$"),
    ("targets not a list", {"targets": "Fx"}, r"^targets: must be a list, got 'Fx'$"),
    ("design name", {"data": {"design": {"name": "grid"}}}, r"^data\.design: unknown name 'grid'"),
    ("axes subset", {"space": {"axes": {"accelerometer": ["14"]}}}, r"^space\.axes: accelerometer: '14' is not an axis subset"),
    ("estimator key", {"estimator": {"sprad": 1.0}}, r"^estimator: unknown key 'sprad'; did you mean 'spread'\?$"),
    ("driving input missing", {"sensitivity": {"driving_inputs": {"Fx": ["load_N"]}}}, r"^sensitivity\.driving_inputs\.Fx: input 'load_N' is not in sensitivity\.inputs"),
    ("unsafe name", {"name": "my study"}, r"^name: must be a folder-safe name"),
    ("not a mapping", ["a", "b"], r"^study file: must be a mapping of keys"),
]


@pytest.mark.parametrize("label,raw,pattern", BAD, ids=[b[0] for b in BAD])
def test_bad_study_file_gives_one_line_status_2_and_no_files(tmp_path: Path, label: str, raw: object, pattern: str, capsys, monkeypatch) -> None:
    if isinstance(raw, dict):
        raw = {"name": "bad", **raw}
    path = write(tmp_path, raw)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status = main([str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2
    lines = [line for line in err.splitlines() if line.startswith("placement: error: ")]
    assert len(lines) == 1, err
    message = lines[0].removeprefix("placement: error: ")
    assert re.search(pattern, message), message
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written
    # the library raises the same one line
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == message and "\n" not in message


@pytest.mark.parametrize(
    "text,pattern",
    [
        ("name: x\nsearch: {n_trials: 3\n", r"invalid YAML at line \d+, column \d+"),
        ("name: x\n\tsearch: 1\n", r"invalid YAML"),
    ],
)
def test_invalid_yaml_is_one_line(tmp_path: Path, text: str, pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern) as info:
        load_config(write(tmp_path, text))
    assert "\n" not in str(info.value)


def test_missing_study_file(tmp_path: Path, capsys) -> None:
    assert main([str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml: no such study file" in capsys.readouterr().err


def test_bad_cli_override(tmp_path: Path, capsys) -> None:
    path = write(tmp_path, {"name": "x"})
    assert main([str(path), "--n-trials", "0", "--out", str(tmp_path / "o")]) == 2
    assert "--n-trials: must be >= 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    path = write(tmp_path, {"name": "x", "search": {"trails": 1}})
    with pytest.raises(ConfigError):
        main([str(path), "--debug"])


@settings(max_examples=60, deadline=None)
@given(word=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12))
def test_any_unknown_key_is_rejected_with_its_path(word: str) -> None:
    from placement.config import SearchConfig

    valid = set(SearchConfig.model_fields)  # the keys the word is tried under
    if word in valid:
        return
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", "search": {word: 1}}, check_data=False)
    message = str(info.value)
    assert message.startswith(f"search: unknown key {word!r}; ") and "\n" not in message


# ------------------------------------------------------------------------- docs


def _documented_keys() -> set[str]:
    text = (ROOT / "docs" / "study-file.md").read_text(encoding="utf-8")
    return set(re.findall(r"^\|\s*`([a-z_][A-Za-z0-9_.<>]*)`", text, flags=re.M))  # power_uW: units keep their case


def _schema_keys(model: type, prefix: str = "") -> set[str]:
    import typing

    from pydantic import BaseModel, RootModel

    def has_keys(t: object) -> bool:  # a root model (a baseline) is one value, not a mapping of keys
        return isinstance(t, type) and issubclass(t, BaseModel) and not issubclass(t, RootModel)

    keys: set[str] = set()
    for name, field in model.model_fields.items():
        path = f"{prefix}{name}"
        keys.add(path)
        ann = field.annotation
        if has_keys(ann):
            keys |= _schema_keys(ann, f"{path}.")
        elif typing.get_origin(ann) is dict:
            value = typing.get_args(ann)[1]
            if has_keys(value):
                keys |= _schema_keys(value, f"{path}.<type>.")
    return keys


def test_every_key_is_documented() -> None:
    documented = _documented_keys()
    missing = sorted(k for k in _schema_keys(StudyConfig) if k not in documented)
    assert not missing, f"docs/study-file.md lacks {missing}"


def test_any_set_the_search_reaches_can_be_written_as_a_baseline() -> None:
    """A config_key copied from trials.csv replays as a baseline; so do per-type count groups."""
    from placement.search import SearchSpace

    raw = {
        "name": "replay",
        "space": {"positions": ["sidewall_l"], "max_count": 2},
        "data": {"design": {"name": "paper", "n": 20}},
        "baselines": {"one": {"sidewall_l": ["A1"]}},
    }
    config = parse_config(raw)
    space = SearchSpace.from_config(config.space)
    keys = [s.key for s in space.enumerate()]  # 15³ − 1 sets: three types × (off, or 7 axis subsets × count 1–2)
    # every 37th set, mixed types and counts at one position included
    sample = keys[::37]
    assert any(k.count("sidewall_l:") == 2 and "x2" in k for k in sample)
    back = parse_config({**raw, "baselines": {f"b{i}": k for i, k in enumerate(sample)}}).baseline_sets()
    assert [b.key for b in back.values()] == sample
    grouped = parse_config(
        {**raw, "baselines": {"g": {"sidewall_l": [{"responses": ["LE1", "LE2"], "count": 2}, {"responses": ["U3"]}]}}}
    ).baseline_sets()["g"]
    assert grouped.key == "sidewall_l:displacement:3x1|sidewall_l:strain_gauge:12x2"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("crown:X:2x1", r"^baselines\.k: unknown sensor type 'X'"),
        ("crown:A:12", r"^baselines\.k: 'crown:A:12' is not a placement key"),
        ("sidewall_l:LE:2x2|sidewall_l:strain_gauge:3x1", r"names one sensor type twice at one position"),
        ({"crown": [{"responses": ["A1"]}, {"responses": ["A2"]}]}, r"^baselines\.k\.crown: two groups of accelerometer"),
    ],
)
def test_bad_baseline_keys_and_groups_are_named(spec, message) -> None:
    raw = {"name": "replay", "space": {"max_count": 2}, "data": {"design": {"name": "paper", "n": 20}}, "baselines": {"k": spec}}
    with pytest.raises(ConfigError, match=message):
        parse_config(raw)


# --------------------------------------------------- unknown keys and baselines

_SPACE_FOR_FORMS = {"space": {"max_count": 2}, "data": {"design": {"name": "paper", "n": 20}}}


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"sensor": {}}, "study file: unknown key 'sensor'; did you mean 'sensors'?"),
        ({"search": {"trails": 3}}, "search: unknown key 'trails'; did you mean 'n_trials'?"),
        ({"search": {"zzzz": 3}}, "search: unknown key 'zzzz'; valid: " + ", ".join(SearchConfig.model_fields)),
        ({"search": {1: 3}}, "search: unknown key 1; valid: " + ", ".join(SearchConfig.model_fields)),
        (
            {"sensitivity": {"inputs": {"slip_ratio": {"distribution": "lognormal", "mean": 0.05, "sdev": 0.01}}}},
            "sensitivity.inputs.slip_ratio: unknown key 'sdev'; did you mean 'sd'?",
        ),
        (
            {"robustness": {"spread": {"outer_radius_m": {"distribution": "uniform", "low": -0.01, "hgh": 0.0}}}},
            "robustness.spread.outer_radius_m: unknown key 'hgh'; did you mean 'high'?",
        ),
        ({"robustness": {"spread": {"pressure_MPa": {"distribution": "normal", "sd": 0.01, "mean": 0}}}}, "robustness.spread.pressure_MPa: unknown key 'mean'; valid: distribution, sd"),
        ({"baselines": {"m": {"crown": {"responses": ["A1"], "cont": 2}}}}, "baselines.m.crown: unknown key 'cont'; did you mean 'count'?"),
        (
            {"baselines": {"m": {"crown": [{"responses": ["A1"]}, {"responsess": ["U1"], "count": 2}]}}},
            "baselines.m.crown.1: unknown key 'responsess'; did you mean 'responses'?",
        ),
        # pydantic lists errors by field; the unknown key is still the one reported
        ({"seed": -1, "targets": "Fx", "search": {"trails": 3}}, "search: unknown key 'trails'; did you mean 'n_trials'?"),
        (
            {"sensitivity": {"inputs": {"slip_ratio": {"distribution": "uniform", "low": 0, "hi": 1}}}},  # `high` is missing too
            "sensitivity.inputs.slip_ratio: unknown key 'hi'; did you mean 'high'?",
        ),
    ],
)
def test_unknown_keys_at_any_depth_name_the_closest_key(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", **raw}, check_data=False)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (
            {"sensitivity": {"inputs": {"slip_ratio": {"distribution": ["uniform"]}}}},
            "sensitivity.inputs.slip_ratio.distribution: must be one of uniform, normal, lognormal, got ['uniform']; "
            "e.g. {distribution: uniform, low: 0, high: 0.1}",
        ),
        ({"sensitivity": {"inputs": {"slip_ratio": 0.1}}}, "sensitivity.inputs.slip_ratio: must be a mapping (key: value), got 0.1; e.g. {distribution: uniform, low: 0, high: 0.1}"),
        (
            {"robustness": {"spread": {"outer_radius_m": {"low": -0.01, "high": 0}}}},
            "robustness.spread.outer_radius_m.distribution: must be one of uniform, normal, got none; e.g. {distribution: uniform, low: -0.05, high: 0.05}",
        ),
        # the tag a union puts into pydantic's location is not a key the user wrote
        ({"robustness": {"spread": {"outer_radius_m": {"distribution": "uniform", "low": -0.7, "high": 0}}}}, "robustness.spread.outer_radius_m.low: must be >= -0.5, got -0.7"),
        ({"search": {"objectives": 5}}, "search.objectives: must be one of 'combined' or 'per_force', got 5"),
        # ...while a user's key that reads like one stays in the path
        ({"baselines": {"none": 5}}, "baselines.none: must map positions to responses or be a config_key from trials.csv, got 5; e.g. {sidewall_r: [A1, A3]}"),
    ],
)
def test_tagged_unions_name_the_tag_and_the_path_the_user_wrote(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", **raw}, check_data=False)
    assert str(info.value) == message


BASELINE_FORMS = {
    "key": ("crown:U:2x1|sidewall_r:accelerometer:13x1", "crown:displacement:2x1|sidewall_r:accelerometer:13x1"),
    "responses": ({"sidewall_r": ["A3", "A1"], "crown": ["U2"]}, "crown:displacement:2x1|sidewall_r:accelerometer:13x1"),
    "two types in one list": ({"crown": ["A1", "U2", "A3"]}, "crown:accelerometer:13x1|crown:displacement:2x1"),
    "group": ({"crown": {"responses": ["A1", "A2"], "count": 2}}, "crown:accelerometer:12x2"),
    "group without count": ({"crown": {"responses": ["LE3"]}}, "crown:strain_gauge:3x1"),
    "groups": ({"sidewall_l": [{"responses": ["LE1", "LE2"], "count": 2}, {"responses": ["U3"]}]}, "sidewall_l:displacement:3x1|sidewall_l:strain_gauge:12x2"),
}


@pytest.mark.parametrize("form", list(BASELINE_FORMS))
def test_each_baseline_form_gives_its_sensor_set(form: str) -> None:
    from placement.config import BaselineSpec

    spec, key = BASELINE_FORMS[form]
    config = parse_config({"name": "x", **_SPACE_FOR_FORMS, "baselines": {"b": spec}})
    assert config.baseline_sets()["b"].key == key
    assert BaselineSpec.model_validate(spec).sensor_set.key == key


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (3, "baselines.b: must map positions to responses or be a config_key from trials.csv, got 3; e.g. {sidewall_r: [A1, A3]}"),
        ({}, "baselines.b: must map positions to responses, got {}; e.g. {sidewall_r: [A1, A3]}"),
        ({"crwn": ["A1"]}, "baselines.b.crwn: unknown position 'crwn'; did you mean 'crown'?"),
        ({"crown": ["A9"]}, "baselines.b.crown: unknown response 'A9'; did you mean 'A3'?"),
        ({"crown": {"responses": ["U7"]}}, "baselines.b.crown: unknown response 'U7'; did you mean 'U3'?"),
        ({"crown": [{"responses": ["A1"]}, {"responses": ["LE4"]}]}, "baselines.b.crown: unknown response 'LE4'; did you mean 'LE3'?"),
        ({"crown": []}, "baselines.b.crown: must be a non-empty list of responses, got []; e.g. [A1, A3]"),
        ({"crown": {"responses": [], "count": 2}}, "baselines.b.crown: must be a non-empty list of responses, got []; e.g. [A1, A3]"),
        ({"crown": ["A1", "A1"]}, "baselines.b.crown: lists a response twice, got ['A1', 'A1']; list each once"),
        ({"crown": [{"responses": ["A1"]}, {"responses": ["A2"]}]}, "baselines.b.crown: two groups of accelerometer; give one sensor type once per position"),
        ({"crown": "A1"}, "baselines.b.crown: must be a list of responses, a group or a list of groups, got 'A1'; e.g. [A1, A3] or {responses: [A1, A3], count: 2}"),
        ({"crown": ["A1", 3]}, "baselines.b.crown.1: must be a string, got 3"),
        ({"crown": {"responses": ["A1"], "count": 0}}, "baselines.b.crown.count: must be >= 1, got 0"),
        ({"crown": {"responses": ["A1"], "count": True}}, "baselines.b.crown.count: must be an integer, got True"),
        ({"crown": [{"responses": ["A1"]}, {"responses": ["U1"], "count": 0}]}, "baselines.b.crown.1.count: must be >= 1, got 0"),
        ({"crown": {"count": 2}}, "baselines.b.crown.responses: required key is missing; add it to the study file"),
        ("crwn:A:1x1", "baselines.b: unknown position 'crwn'; did you mean 'crown'?"),
        ("crown:A:11x1", "baselines.b: 'crown:A:11x1' lists an axis twice; list each once"),
        # inside the schema but outside this study's space: checked with the other keys
        ({"rim_l": {"responses": ["A1"], "count": 3}}, "baselines.b.rim_l.count: 3 exceeds space.max_count 2 there; raise max_count"),
    ],
)
def test_an_invalid_baseline_is_one_line_naming_the_position(spec: object, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", **_SPACE_FOR_FORMS, "baselines": {"b": spec}})
    assert str(info.value) == message


def test_every_baseline_form_survives_overrides_and_the_written_study_file(tmp_path: Path) -> None:
    import pickle

    raw = {"name": "forms", **_SPACE_FOR_FORMS, "baselines": {form: spec for form, (spec, _) in BASELINE_FORMS.items()}}
    config = parse_config(raw)
    expected = {form: key for form, (_, key) in BASELINE_FORMS.items()}
    new = config.with_overrides(n_trials=3, seed=5)
    assert {k: s.key for k, s in new.baseline_sets().items()} == expected
    assert new.baselines == config.baselines  # each kept in the form it was written in
    # the report's study.yaml is this dump (placement.report.writer); it must read back
    written = write(tmp_path, config.model_dump(mode="json"))
    again = load_config(written)
    assert again == config and {k: s.key for k, s in again.baseline_sets().items()} == expected
    assert pickle.loads(pickle.dumps(config)).baseline_sets() == config.baseline_sets()
