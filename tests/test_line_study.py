"""A study across the tire line (``data.tires``): the data, the noise, the update rate, the transfer, the reports."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import optuna
from optuna.storages.journal import JournalFileBackend
import pandas as pd
import pytest
import yaml
from conftest import tiny_study

from placement import robustness as rb
from placement.config import load_config, parse_config
from placement.designs import make_design
from placement.errors import ConfigError
from placement.evaluate import Evaluator, EvaluatorSettings
from placement.evaluate import measured as measured_module
from placement.pipeline import build_evaluator, load_data, run_study
from placement.sensors import Placement, SensorSet
from placement.tire import Disturbances, TireLine, TireModel, simulate_line

ROOT = Path(__file__).resolve().parents[1]
BASE = {"name": "t", "data": {"design": {"name": "paper", "n": 40}, "n_samples": 256}}


def with_tires(tires: object, **data: object) -> dict:
    return {**BASE, "data": {**BASE["data"], **data, "tires": tires}}


# ------------------------------------------------------------------ config


def test_model_studies_train_across_the_line_by_default_and_nominal_is_the_one_tire() -> None:
    line, dist = parse_config(BASE).data.tire_line()
    assert line == TireLine() and dist == Disturbances()
    assert parse_config(BASE).data.n_revolutions == 8
    nominal = parse_config(with_tires("nominal")).data
    assert nominal.tire_line() is None and nominal.n_revolutions == 1
    assert load_config(ROOT / "studies" / "paper.yaml").data.tire_line() is None
    line, dist = load_config(ROOT / "studies" / "default.yaml").data.tire_line()
    assert line == TireLine() and dist == Disturbances()


@pytest.mark.parametrize(
    "tires, pattern",
    [
        ("nominl", r"^data\.tires: must be one of 'nominal'"),
        ({"sprad": {}}, r"^data\.tires: unknown key 'sprad'; did you mean 'spread'\?"),
        ({"disturbances": {"pich": True}}, r"^data\.tires\.disturbances: unknown key 'pich'; did you mean 'pitch'\?"),
        ({"spread": {"radial_stifness_N_per_m": {"distribution": "uniform", "low": -0.1, "high": 0.1}}}, r"did you mean 'radial_stiffness_N_per_m'"),
        ({"spread": {"pressure_MPa": {"distribution": "uniform", "low": -0.1, "high": 0}}}, r"data\.tires\.spread: pressure_MPa: inflation is data\.tires\.leak"),
        ({"wear": [0, 2]}, r"^data\.tires\.wear: must be a \[low, high\] pair with 0 <= low <= high <= 1"),
        ({"temperature_C": [60, 10]}, r"^data\.tires\.temperature_C: must be a \[low, high\] pair"),
        ({"n_revolutions": 0}, r"^data\.tires\.n_revolutions: must be >= 1"),
        (5, r"^data\.tires: must be 'nominal' or a mapping"),
    ],
)
def test_bad_tires_are_one_line_errors_naming_the_key(tires: object, pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern) as info:
        parse_config(with_tires(tires))
    assert "\n" not in str(info.value)


def test_a_spread_whose_double_is_no_tire_is_refused_when_the_study_has_variants() -> None:
    wide = {"spread": {"radial_stiffness_N_per_m": {"distribution": "uniform", "low": -0.5, "high": 0.5}}}
    parse_config(with_tires(wide))  # no stress test, no refusal
    with pytest.raises(ConfigError, match=r"^data\.tires\.spread: twice this spread .* narrow the tolerance or set robustness\.variants: 0$"):
        parse_config({**with_tires(wide), "robustness": {"variants": 2}})


def test_robustness_spread_is_refused_across_the_line_where_it_is_unused() -> None:
    spread = {"radial_stiffness_N_per_m": {"distribution": "uniform", "low": -0.05, "high": 0.05}}
    with pytest.raises(ConfigError, match=r"^robustness\.spread: not used across the tire line"):
        parse_config({**BASE, "robustness": {"variants": 2, "spread": spread}})
    parse_config({**with_tires("nominal"), "robustness": {"variants": 2, "spread": spread}})


def test_a_dataset_study_takes_only_the_nominal_tire(tmp_path: Path) -> None:
    path = tmp_path / "d.npz"
    TireModel().simulate(make_design("paper", n=12), n_samples=128).save(path)
    raw = {"name": "d", "data": {"source": "dataset", "path": str(path)}, "sensitivity": {"source": "model"}}
    assert parse_config(raw).data.tire_line() is None
    assert parse_config({**raw, "data": {**raw["data"], "tires": "nominal"}}).data.tire_line() is None
    with pytest.raises(ConfigError, match=r"^data\.tires: a dataset's tires are what was measured"):
        parse_config({**raw, "data": {**raw["data"], "tires": {"wear": [0, 1]}}})


# ------------------------------------------------------------ data and pool


def test_with_a_spread_no_validation_tire_is_a_pool_tire() -> None:
    config = parse_config({**BASE, "sensitivity": {"selection": "none"}})
    signals, text = load_data(config)
    assert "each on its own tire" in text and len(set(signals.tires)) == len(signals)
    ev = build_evaluator(config, signals, None)
    assert ev.validation.size and not set(signals.tires[ev.validation]) & set(signals.tires[ev.pool])


def test_the_noise_on_the_averaged_curve_is_sd_over_root_n(monkeypatch) -> None:
    seen: list[float] = []
    real = measured_module.measure

    def spy(clean, sensor, **kw):
        seen.append(sensor.noise)
        return real(clean, sensor, **kw)

    monkeypatch.setattr(measured_module, "measure", spy)
    signals = TireModel().simulate(make_design("paper", n=20), n_samples=128)
    s = SensorSet((Placement("crown", "accelerometer", (1,), 1),))
    noise = {}
    for n in (1, 4):
        seen.clear()
        Evaluator(signals, settings=EvaluatorSettings(targets=("Fx",), selection="none", n_revolutions=n)).evaluate(s)
        noise[n] = seen[0]
    assert noise[4] == pytest.approx(noise[1] / 2.0, rel=1e-12)


def test_update_hz_is_refreshed_every_n_revolutions_over_count() -> None:
    one = SensorSet((Placement("crown", "accelerometer", (1,), 2),))
    assert rb.update_hz(one, n_revolutions=8) == pytest.approx(rb.update_hz(one) / 8)
    assert rb.update_hz(one, n_revolutions=1) == rb.update_hz(one) == 2 * rb.revolutions_per_s(100.0)
    assert rb.SearchExtras.from_config(parse_config(BASE)).n_revolutions == 8
    assert rb.SearchExtras.from_config(parse_config(with_tires("nominal"))).n_revolutions == 1


# ----------------------------------------------------------------- transfer


def test_the_transfer_draws_fresh_tires_from_twice_the_spread() -> None:
    line = TireLine()
    signals = simulate_line(make_design("paper", n=16), line, rng=np.random.default_rng(0), n_samples=128)
    rows = np.array([1, 5, 9])
    variants = rb.line_variants(line, 8, 2, seed=7)
    assert variants[0].disturbances == Disturbances(n_revolutions=8)
    out = rb.line_variant_signals(signals, rows, variants[0])
    wide = out.meta["transfer_line"]["line"]
    for k, t in line.spread.items():
        assert wide["spread"][k]["low"] == pytest.approx(2 * t.low) and wide["spread"][k]["high"] == pytest.approx(2 * t.high)
    assert tuple(wide["leak"]) == pytest.approx((2 * line.leak[0], 0.0)) and tuple(wide["wear"]) == line.wear
    assert tuple(wide["temperature_C"]) == line.temperature_C
    keep = np.setdiff1d(np.arange(len(signals)), rows)
    assert not set(out.tires[rows]) & set(signals.tires) and (out.tires[keep] == signals.tires[keep]).all()
    np.testing.assert_array_equal(out.values[keep], signals.values[keep])
    assert not np.array_equal(out.values[rows], signals.values[rows])
    # The variant is simulated at the stated pressure, not at the training tire's TPMS reading.
    draws = out.meta["tire_line"]["draws"]
    stated = [draws[t]["pressure_stated_MPa"] for t in out.tires[rows]]
    np.testing.assert_allclose(stated, make_design("paper", n=16)["pressure_MPa"].to_numpy()[rows])
    again = rb.line_variant_signals(signals, rows, rb.line_variants(line, 8, 2, seed=7)[0])
    np.testing.assert_array_equal(again.values, out.values)


EXTENDED = {"name": "t", "targets": ["Fx", "Fy", "Fz"], "data": {"design": {"name": "extended", "n": 64}, "n_samples": 256}, "sensitivity": {"selection": "none"}}
STRESS_SETS = (
    SensorSet((Placement("sidewall_l", "strain_gauge", (2,), 1), Placement("rim_r", "strain_gauge", (2,), 1))),
    SensorSet((Placement("crown", "accelerometer", (1, 3), 1),)),
    SensorSet((Placement("sidewall_r", "accelerometer", (1, 3), 1),)),
)


def _line_and_nominal_evaluators():
    out = {}
    for name, tires in (("line", None), ("nominal", "nominal")):
        config = parse_config({**EXTENDED, "data": {**EXTENDED["data"], **({"tires": tires} if tires else {})}})
        signals, _ = load_data(config)
        out[name] = build_evaluator(config, signals, None)
    return out


def test_the_matched_reference_trains_and_validates_on_fresh_tires_of_twice_the_spread() -> None:
    ev = _line_and_nominal_evaluators()["line"]
    line, dist = parse_config(EXTENDED).data.tire_line()
    variant = rb.stress_variant(line, dist.n_revolutions, 11)
    assert variant.line == rb.widened_line(line) and variant.disturbances == Disturbances(n_revolutions=8)
    matched = rb.matched_reference(ev, STRESS_SETS, variant)
    # The same numbers as the study's inner loop run by hand on the whole design simulated again.
    signals = rb.line_variant_signals(ev.signals, np.arange(len(ev.signals)), rb.stress_variant(line, dist.n_revolutions, 11))
    assert not set(signals.tires) & set(ev.signals.tires) and len(set(signals.tires)) == len(signals)
    wide = signals.meta["transfer_line"]["line"]["spread"]
    assert {k: (v["low"], v["high"]) for k, v in wide.items()} == pytest.approx({k: (2 * t.low, 2 * t.high) for k, t in line.spread.items()})
    by_hand = Evaluator(signals, ev.catalog, ev.settings)
    for s in STRESS_SETS:
        m = by_hand.evaluate(s).metrics
        assert matched[s.key] == {
            "mre_transfer_matched": m["mre_validation"],
            "mre_transfer_matched_lo": m["mre_validation_lo"],
            "mre_transfer_matched_hi": m["mre_validation_hi"],
        }
        assert matched[s.key]["mre_transfer_matched_lo"] < matched[s.key]["mre_transfer_matched"] < matched[s.key]["mre_transfer_matched_hi"]


def test_the_line_verdict_flags_an_estimator_fitted_to_narrower_tires() -> None:
    evs = _line_and_nominal_evaluators()
    line, dist = parse_config(EXTENDED).data.tire_line()
    variants = rb.line_variants(line, dist.n_revolutions, 4, seed=3)
    # What a set can reach on the stress test's tires is the set's, whatever it was trained on.
    matched = rb.matched_reference(evs["line"], STRESS_SETS, rb.stress_variant(line, dist.n_revolutions, 11))
    frame = pd.DataFrame({"config_key": [s.key for s in STRESS_SETS], "mre_validation_hi": np.nan})
    verdicts = {}
    for name, ev in evs.items():
        scores = rb.transfer(ev, STRESS_SETS, variants)
        out = rb.annotate(frame, ev, variants=variants, scores=scores, matched=matched, n_revolutions=8)
        for c in ("mre_transfer_matched", "mre_transfer_matched_lo", "mre_transfer_matched_hi"):
            assert out[c].tolist() == [matched[s.key][c] for s in STRESS_SETS]
        rule = np.where(out["mre_transfer"] <= out["mre_transfer_matched_hi"], "keeps", "line-fit")
        assert out["transfer_verdict"].tolist() == rule.tolist()
        verdicts[name] = out["transfer_verdict"].tolist()
    # Trained on the one nominal tire, every set loses far more on the wide line than the line's own training reaches.
    assert verdicts["nominal"] == ["line-fit"] * 3
    assert "keeps" in verdicts["line"]


# ----------------------------------------------------------------- studies


def _trials(tmp_path: Path, name: str, tires: object) -> tuple[pd.DataFrame, str]:
    path = tiny_study(tmp_path, name, n_trials=6)
    spec = yaml.safe_load(path.read_text())
    spec["data"]["tires"] = tires
    spec["robustness"] = {"variants": 0}
    path.write_text(yaml.safe_dump(spec))
    result = run_study(load_config(path).with_overrides(out=str(tmp_path / name)), progress=False)
    return pd.read_csv(result.out_dir / "trials.csv"), (result.out_dir / "summary.md").read_text()


def test_nominal_equals_a_zero_spread_with_every_disturbance_off_and_the_summaries_say_so(tmp_path: Path) -> None:
    zero = {
        "spread": {},
        "wear": [0, 0],
        "temperature_C": [25, 25],
        "leak": [0, 0],
        "tpms_error_kPa": 0,
        "disturbances": {k: False for k in ("pitch", "road", "scatter", "mounting", "gain", "offset", "thermal")},
        "n_revolutions": 1,
    }
    nominal, text_nominal = _trials(tmp_path, "nom", "nominal")
    flat, _ = _trials(tmp_path, "flat", zero)
    cols = [c for c in nominal.columns if c.startswith("mre")]
    assert cols
    pd.testing.assert_frame_equal(nominal[cols], flat[cols])
    assert "every number below is for the one nominal tire" in text_nominal.split("\n## ")[0]
    _, text_line = _trials(tmp_path, "line", None)
    head = text_line.split("\n## ")[0]
    assert "every number below is for the tire line" in head and "tires the estimator never saw" in head
    assert "mean of 8 revolutions" in head and "computed on the nominal tire" in head
    assert "computed on the nominal tire" not in text_nominal
    # The dashboard shows the population as a study user attribute.
    storage = optuna.storages.JournalStorage(JournalFileBackend(str(tmp_path / "line" / "study.journal")))
    population = optuna.load_study(study_name="line", storage=storage).user_attrs["population"]
    assert population.startswith("the tire line") and population in head
