"""Power and radio in the search: energy columns, constraints, objectives and the searched sample rate."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import ROOT, run_cli
from placement import pipeline
from placement.columns import ENERGY_COLUMNS
from placement.config import parse_config
from placement.evaluate import Evaluator, feature_indices
from placement.power import power_uW
from placement.search import SearchSpace
from placement.search.moves import neighbours
from placement.sensors import Placement, SensorSet, default_catalog

CAT = default_catalog()
RATES = [500.0, 2000.0, 10000.0]


def _study(folder: Path, name: str, *, n_trials: int = 10, **search: object) -> Path:
    """``studies/tiny.yaml`` with accelerometer rates searched, without figures."""
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["name"] = name
    spec["space"]["sample_rates"] = {"accelerometer": RATES}
    spec["search"].update({"n_trials": n_trials, **search})
    spec["report"] = {"figures": False, "signals": False}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def _run(path: Path, out: Path, *extra: str) -> None:
    status, text = run_cli(str(path), "--out", str(out), "--storage", "memory" if not extra else str(out / "study.journal"), *extra)
    assert status == 0, text


def test_power_constraint_excludes_exactly_the_sets_above_it(tmp_path: Path) -> None:
    limit = 100.0  # an accelerometer at 10 kHz draws 186 µW, at 2 kHz 37 µW; a displacement probe 1650 µW
    _run(_study(tmp_path, "pw", n_trials=16, max_power_uW=limit), tmp_path / "pw")
    trials = pd.read_csv(tmp_path / "pw" / "trials.csv")
    done = trials[(trials["state"] == "COMPLETE") & trials["mre"].notna()]
    assert len(done) >= 8
    assert (done["power_uW"] > limit).any() and (done["power_uW"] <= limit).any()
    assert (done["feasible"].astype(bool) == (done["power_uW"] <= limit)).all()
    front = pd.read_csv(tmp_path / "pw" / "pareto.csv")
    assert len(front) and (front["power_uW"] <= limit).all()


@pytest.mark.parametrize("workers", ["1", "2"])
def test_three_objective_study_writes_power_in_every_table(tmp_path: Path, workers: str) -> None:
    path = _study(tmp_path, f"three{workers}", n_trials=10, objectives=["cost", "mre", "power_uW"])
    _run(path, tmp_path / "out", "--workers", workers)
    for name in ("trials.csv", "pareto.csv", "baselines.csv"):
        frame = pd.read_csv(tmp_path / "out" / name)
        assert set(ENERGY_COLUMNS) <= set(frame.columns), name
        assert frame["power_uW"].notna().all(), name
    trials = pd.read_csv(tmp_path / "out" / "trials.csv")
    front = pd.read_csv(tmp_path / "out" / "pareto.csv")
    ok = trials[(trials["state"] == "COMPLETE") & trials["feasible"].astype(bool)]
    # The front is non-dominated in (cost, mre, power_uW): nothing feasible beats a front row in all three.
    for _, row in front.iterrows():
        better = (ok["cost"] <= row["cost"]) & (ok["mre"] <= row["mre"]) & (ok["power_uW"] <= row["power_uW"])
        strictly = (ok["cost"] < row["cost"]) | (ok["mre"] < row["mre"]) | (ok["power_uW"] < row["power_uW"])
        assert not (better & strictly).any()
    # The power of one row from its key (its rates included); the radio rate is the features mode's (the default).
    row = trials[trials["state"] == "COMPLETE"].iloc[0]
    s = SensorSet.from_key(row["config_key"])
    assert row["power_uW"] == pytest.approx(power_uW(s, CAT), rel=1e-4)
    assert row["radio_kbps"] == pytest.approx(row["radio_kbps_features"])


def test_space_without_rates_encodes_as_before() -> None:
    config = parse_config(yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text()))
    space = SearchSpace.from_config(config.space, config.catalog())
    names = [f"{k}_{p}_{t}" for p in ("sidewall_l", "crown", "sidewall_r") for t in ("accelerometer", "displacement") for k in ("n", "axes")]
    assert list(space.distributions()) == names
    assert all(len(c) == 3 for c in space.channels(CAT))
    s = space.decode({**{n: 0 for n in names if n.startswith("n_")}, "n_crown_accelerometer": 1, **{n: "13" for n in names if n.startswith("axes_")}})
    assert s.key == "crown:accelerometer:13x1"


def test_rates_are_a_dimension_of_the_space_and_the_moves() -> None:
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["space"]["sample_rates"] = {"accelerometer": RATES}
    config = parse_config(spec)
    space = SearchSpace.from_config(config.space, config.catalog())
    dist = space.distributions()
    assert list(dist["rate_crown_accelerometer"].choices) == RATES and "rate_crown_displacement" not in dist
    slow = SensorSet((Placement("crown", "accelerometer", (1,), 1, 2000.0),))
    assert space.decode(space.encode(slow)) == slow
    at_catalog = SensorSet((Placement("crown", "accelerometer", (1,), 1),))  # 10 kHz: no @rate in its key
    assert space.decode(space.encode(at_catalog)).key == "crown:accelerometer:1x1"
    moves = {n.move.kind: n.sensor_set for n in neighbours(slow, space, CAT)}
    assert moves["rate-"].placements[0].sample_rate_hz == 500.0
    assert moves["rate+"].key == "crown:accelerometer:1x1"
    assert space.n_configurations() == (1 + 7 * 3) ** 3 * (1 + 7)**3
    # The channels measured ahead include every searched rate other than the catalog's.
    assert {c[3] for c in space.channels(CAT) if len(c) == 4} == {500.0, 2000.0}


@pytest.mark.filterwarnings("ignore::placement.errors.PlacementWarning")
def test_a_lower_rate_never_lowers_the_error_on_average() -> None:
    # 512 samples per revolution at the tiny design's 70 km/h (9.3 rev/s) is a 4.8 kHz grid, so
    # rates above it add nothing, and between 10 kHz and 2 kHz the band limit also smooths the
    # in-band noise (fewer spurious extrema).  From 2 kHz down the curve itself is lost: 500 Hz
    # keeps 54 samples per revolution (about 5 across the contact patch), 150 Hz 16.
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["data"]["n_samples"] = 512
    # The nominal tire, where the only thing a lower rate removes is the curve itself.  Across
    # the tire line the tread's pitch bursts and the road texture are broadband, and a lower
    # rate filters them out too: there the error can fall with the rate (13.2 % validated at
    # 2 kHz, 9.2 % at 150 Hz on this set), so the rate is a trade-off the search makes.
    spec["data"]["tires"] = "nominal"
    config = parse_config(spec)
    signals, _ = pipeline.load_data(config)
    runs, _ = pipeline.sensitivity_runs(config)
    idx = feature_indices(None, config.distributions(), n_nodes=config.sensitivity.n_nodes, signals=runs, windows=config.features.windows)
    base = pipeline.build_evaluator(config, signals, idx)
    means = []
    for rate in (2000.0, 500.0, 150.0):
        pool, val = [], []
        for seed in range(5):  # five noise streams of the pool and of the validation block
            settings = dataclasses.replace(base.settings, seed=1000 + seed, validation_seed=2000 + seed)
            ev = Evaluator(signals, config.catalog(), settings, indices=idx)
            m = ev.evaluate(SensorSet((Placement("sidewall_r", "accelerometer", (1, 3), 1, rate),))).metrics
            pool.append(m["mre"])
            val.append(m["mre_validation"])
        means.append((float(np.mean(pool)), float(np.mean(val))))
    pools = [p for p, _ in means]
    assert pools == sorted(pools), means
    assert means[-1][1] > means[0][1], means
    assert all(math.isfinite(v) for pair in means for v in pair)


def test_summary_says_from_which_speed_each_front_set_is_self_powered() -> None:
    from placement.report.summary import power_levels, power_section

    harvest = {30.0: 50.0, 60.0: 150.0, 100.0: 300.0}
    front = pd.DataFrame(
        {
            "short_name": ["P1", "P2", "P3"],
            "config_key": ["a", "b", "c"],
            "description": ["a", "b", "c"],
            "cost": [14.0, 35.0, 90.0],
            "mre": [9.0, 5.0, 1.0],
            "power_uW": [37.1, 185.5, 1650.0],
            "harvest_speed_kmh": [22.3, 69.5, math.inf],
        }
    )
    text = "\n".join(power_section(front, "mre", {"max_power_uW": None, "harvest_uW": harvest, "radio_mode": "features"}))
    assert "P1 runs on the harvester from 22 km/h" in text and "P2 runs on the harvester from 70 km/h" in text
    assert "P3 never runs on the harvester: it draws 1650 µW, above the harvester's 300 µW at 100 km/h" in text
    assert power_levels(None, harvest) == [50.0, 150.0, 300.0] and power_levels(150.0, harvest) == [150.0]
    rows_150 = [line for line in text.splitlines() if line.startswith("| 150 µW")]
    assert rows_150 == ["| 150 µW (the harvester at 60 km/h) | 20 € | P1 | 14 € | 37.1 µW | 9.00 % |"]  # P2 draws more than 150 µW


def test_energy_constraints_are_named_and_signed_like_budget() -> None:
    from placement.search import Objective

    config = parse_config(yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text()))
    space = SearchSpace.from_config(config.space, config.catalog())
    objective = Objective(None, space, CAT, budget=40.0, max_power_uW=100.0, max_radio_kbps=10.0, max_harvest_speed_kmh=50.0)
    got = objective._constraints(35.0, 5.0, {"power_uW": 120.0, "radio_kbps": math.nan, "harvest_speed_kmh": math.inf})
    # A NaN radio rate (no estimate) sends nothing; a set no speed supplies is infeasible by a finite margin.
    assert got == {"budget": -5.0, "max_power_uW": 20.0, "max_radio_kbps": -10.0, "max_harvest_speed_kmh": 1e12}
    assert Objective(None, space, CAT)._constraints(35.0, 5.0, {"power_uW": 120.0}) == {}
