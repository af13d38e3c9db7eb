"""Placements that survive the road (placement/robustness.py): a lost sensor, the update rate,
another tire of the line, and the three-objective search."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import math
import os
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from conftest import missing_service
import yaml

from placement import robustness as rb
from placement.config import parse_config
from placement.designs import make_design
from placement.errors import ConfigError
from placement.evaluate import Evaluator, EvaluatorSettings
from placement.names import NOMINAL_ROLLING_RADIUS_M
from placement.run import main
from placement.sensors import Placement, SensorSet
from placement.tire import TireModel

ROOT = Path(__file__).resolve().parents[1]

# Pure lateral slip at the rated load: the lateral sidewall displacement U3 carries Fy,
# the crown's radial displacement U1 (contact depth at a constant load) carries none of it.
INFORMATIVE = Placement("sidewall_l", "displacement", (3,), 1)
BLIND = Placement("crown", "displacement", (1,), 1)
MIRROR = Placement("sidewall_r", "displacement", (3,), 1)


@pytest.fixture(scope="module")
def evaluator() -> Evaluator:
    signals = TireModel().simulate(make_design("paper", n=60), n_samples=256)
    settings = EvaluatorSettings(targets=("Fy",), selection="none", split="kfold", validation_fraction=0.25, seed=3)
    return Evaluator(signals, settings=settings)


# ------------------------------------------------------------------ one sensor lost


def test_losing_the_one_informative_sensor_makes_the_error_jump_and_the_constraint_excludes_it(evaluator) -> None:
    s = SensorSet((INFORMATIVE, BLIND))
    intact = evaluator.evaluate(s).metrics["mre_validation"]
    lost = rb.one_lost(evaluator, s)
    assert intact < 1.0  # U3 alone estimates Fy within 1 %
    assert lost["mre_one_lost"] > 20.0 and lost["mre_one_lost"] > 20 * max(intact, 0.5), (intact, lost)
    assert lost["lost_worst"] == "sidewall_l displacement"
    extras = rb.SearchExtras(one_lost=True, max_mre_one_lost=10.0)
    metrics = extras.metrics(evaluator, s, evaluator.evaluate(s))
    assert extras.constraints(metrics)["max_mre_one_lost"] > 0  # infeasible


@pytest.mark.parametrize(
    "placements",
    [(INFORMATIVE, MIRROR), (Placement("sidewall_l", "displacement", (3,), 2),)],
    ids=["two positions", "count 2 at one position"],
)
def test_two_redundant_sensors_survive_the_loss_of_either(evaluator, placements) -> None:
    s = SensorSet(placements)
    lost = rb.one_lost(evaluator, s)
    assert lost["mre_one_lost"] < 10.0, lost  # the other sensor still estimates Fy (the blind fallback: > 20 %)
    assert lost["mre_one_lost_mean"] <= lost["mre_one_lost"]
    extras = rb.SearchExtras(one_lost=True, max_mre_one_lost=10.0)
    assert extras.constraints(extras.metrics(evaluator, s, evaluator.evaluate(s)))["max_mre_one_lost"] <= 0


def test_count_two_loses_one_passage_and_a_single_sensor_has_no_estimate(evaluator) -> None:
    two = Placement("sidewall_l", "displacement", (3,), 2)
    (label, rest), = rb.one_lost_sets(SensorSet((two,)))
    assert label == "sidewall_l displacement (1 of 2)" and rest == SensorSet((INFORMATIVE,))
    # count 2 -> 1: the fallback is exactly the single sensor's validated error
    assert rb.one_lost(evaluator, SensorSet((two,)))["mre_one_lost"] == evaluator.evaluate(SensorSet((INFORMATIVE,))).metrics["mre_validation"]
    single = rb.one_lost(evaluator, SensorSet((INFORMATIVE,)))
    assert single["mre_one_lost"] == math.inf and single["mre_one_lost_mean"] == math.inf
    # the search sees the finite stand-in, so the sampler's crowding stays finite
    metrics = rb.SearchExtras(one_lost=True).metrics(evaluator, SensorSet((INFORMATIVE,)), evaluator.evaluate(SensorSet((INFORMATIVE,))))
    assert metrics["mre_one_lost_pool"] == rb.NO_ESTIMATE_MRE_PCT


# ---------------------------------------------------------------------- update rate


def test_update_rate_by_hand() -> None:
    # 100 km/h = 27.78 m/s on R = 0.3165 - (4821 / 191340) / 3 = 0.30810 m: 14.349 rev/s
    assert NOMINAL_ROLLING_RADIUS_M == pytest.approx(0.308101, abs=1e-6)
    rev = (100 / 3.6) / (2 * math.pi * 0.308101)
    assert rev == pytest.approx(14.349, abs=1e-3)
    s = SensorSet((Placement("crown", "accelerometer", (1,), 3), Placement("sidewall_r", "accelerometer", (3,), 2)))
    assert rb.update_hz(s, speed_kmh=100.0) == pytest.approx(2 * rev, rel=1e-5)  # least count 2
    # the estimator uses the crown only: its 3 passages per revolution set the rate
    assert rb.update_hz(s, {"Fx": ["crown.A1.h0"]}, speed_kmh=100.0) == pytest.approx(3 * rev, rel=1e-5)
    assert rb.update_hz(s, {"Fx": ["crown.A1.h0"]}, speed_kmh=50.0) == pytest.approx(1.5 * rev, rel=1e-5)
    assert math.isnan(rb.update_hz(s, {"Fx": []}))
    extras = rb.SearchExtras(min_update_hz=30.0)
    assert extras.constraints({"update_hz": 2 * rev})["min_update_hz"] == pytest.approx(30.0 - 2 * rev)


# -------------------------------------------------------------- another tire of the line


SETS = [SensorSet((INFORMATIVE, BLIND)), SensorSet((Placement("sidewall_r", "accelerometer", (1, 3), 1),))]


def test_zero_spread_transfer_equals_the_validated_error_exactly(evaluator) -> None:
    zero = [{k: 0.0 for k in rb.DEFAULT_SPREAD}, {}]
    scores = rb.transfer(evaluator, SETS, zero)
    for s in SETS:
        v = evaluator.evaluate(s).metrics["mre_validation"]
        # The variant source extracts the validation rows alone: the same features to rounding
        # (the extractor's window slice spans the rows it is given), so equal to 1e-9, not bitwise.
        assert scores[s.key]["mre_transfer"] == pytest.approx(v, rel=1e-9)
        assert scores[s.key]["mre_transfer_worst"] == pytest.approx(v, rel=1e-9)


def test_with_spread_the_transfer_error_is_not_lower_on_average_over_seeds(evaluator) -> None:
    for s in SETS:
        v = evaluator.evaluate(s).metrics["mre_validation"]
        means = [rb.transfer(evaluator, [s], rb.draw_variants(rb.DEFAULT_SPREAD, 4, seed))[s.key]["mre_transfer"] for seed in range(3)]
        assert np.mean(means) >= v, (s.key, v, means)


def test_variants_are_drawn_within_the_tolerances_and_reproducibly() -> None:
    spread = {"contact_length_m": rb.Tolerance("uniform", -0.05, 0.05), "outer_radius_m": rb.Tolerance("uniform", -0.01, 0.0)}
    a, b = rb.draw_variants(spread, 20, 7), rb.draw_variants(spread, 20, 7)
    assert a == b and a != rb.draw_variants(spread, 20, 8)
    assert all(-0.05 <= d["contact_length_m"] <= 0.05 and -0.01 <= d["outer_radius_m"] <= 0.0 for d in a)
    tire = rb.variant_model({"contact_length_m": 0.05})
    assert tire.contact_length_m == pytest.approx(0.148 * 1.05)
    with pytest.raises(ConfigError, match="not a TireModel parameter"):
        rb.variant_model({"contact_length_mm": 0.05})


def test_set_from_key_round_trip() -> None:
    s = SensorSet((Placement("crown", "accelerometer", (1, 3), 2), MIRROR))
    assert rb.set_from_key(s.key) == s
    with pytest.raises(ConfigError):
        rb.set_from_key("crown-accelerometer")


# ------------------------------------------------------------------------- config


def test_objectives_list_and_robustness_keys() -> None:
    c = parse_config({"name": "x", "search": {"objectives": ["cost", "mre", "mre_one_lost"], "max_mre_one_lost": 10.0}}, check_data=False)
    assert c.metric_names() == ["cost", "mre", "mre_one_lost"]
    assert rb.SearchExtras.from_config(c).one_lost
    assert parse_config({"name": "x"}, check_data=False).metric_names() == ["cost", "mre"]  # backward compatible
    for bad, msg in (
        (["mre", "cost"], "must start with cost"),
        (["cost", "mre_lost"], "did you mean 'mre_one_lost'"),
    ):
        with pytest.raises(ConfigError, match=msg):
            parse_config({"name": "x", "search": {"objectives": bad}}, check_data=False)
    with pytest.raises(ConfigError, match="robustness.spread.outer_radius_m"):
        # robustness.spread draws whole-tire variants of a nominal study (a line study's stress test widens data.tires).
        parse_config({"name": "x", "data": {"tires": "nominal"}, "robustness": {"variants": 2, "spread": {"outer_radius_m": {"distribution": "uniform", "low": -0.2, "high": 0.0}}}})


def test_fz_is_a_default_target_where_the_design_varies_the_load() -> None:
    load = {"load_N": {"distribution": "uniform", "low": 3000.0, "high": 6000.0}}
    extended = parse_config({"name": "x", "sensitivity": {"inputs": load}}, check_data=False)
    assert extended.targets == ["Fx", "Fy", "Fz"]
    paper = parse_config({"name": "x", "data": {"design": {"name": "paper"}}, "sensitivity": {"inputs": load}}, check_data=False)
    assert paper.targets == ["Fx", "Fy"]  # the paper's design holds the load at 4821 N
    for name in ("paper", "default"):
        spec = yaml.safe_load((ROOT / "studies" / f"{name}.yaml").read_text())
        assert spec["targets"] == (["Fx", "Fy"] if name == "paper" else ["Fx", "Fy", "Fz"])


# ------------------------------------------------------------ three-objective study


def _study(folder: Path, name: str) -> Path:
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["name"] = name
    spec["search"].update({"n_trials": 10, "objectives": ["cost", "mre", "mre_one_lost"]})
    spec["robustness"] = {"variants": 2}
    spec["report"] = {"figures": False, "signals": False}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.parametrize("workers", [1, 2])
def test_three_objective_study_runs_and_the_storage_has_three_directions(tmp_path: Path, workers: int) -> None:
    out = tmp_path / "out"
    db = tmp_path / "s.db"
    buf = io.StringIO()
    args = [str(_study(tmp_path, "three")), "--out", str(out), "--no-progress", "--quiet", "--workers", str(workers)]
    if workers == 1:
        args += ["--storage", f"sqlite:///{db}"]
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        status = main(args)
    assert status == 0, buf.getvalue()
    pareto = pd.read_csv(out / "pareto.csv")
    for column in ("mre_one_lost", "mre_one_lost_mean", "update_hz", "mre_transfer", "mre_transfer_worst"):
        assert column in pareto.columns
    assert len(pareto) and pareto["update_hz"].notna().all()
    assert "On the road" in (out / "summary.md").read_text()
    # What the dashboard reads: the study's directions and metric names in its storage.
    if workers == 1:
        storage = optuna.storages.RDBStorage(f"sqlite:///{db}")
    else:
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.journal")))
    study = optuna.load_study(study_name="three", storage=storage)
    assert study.directions == [optuna.study.StudyDirection.MINIMIZE] * 3
    assert study.metric_names == ["cost", "mre", "mre_one_lost"]
    assert all(len(t.values) == 3 for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE)
    if importlib.util.find_spec("optuna_dashboard") is None:
        # the storage's three directions were checked above; the dashboard's own view needs the extra
        missing_service("optuna-dashboard is not installed (pip install -e '.[dashboard]'): its API view not checked")
    detail = _dashboard_detail(storage, study._study_id)
    assert detail["directions"] == ["minimize"] * 3
    assert detail["objective_names"] == ["cost", "mre", "mre_one_lost"]


def _dashboard_detail(storage: optuna.storages.BaseStorage, study_id: int) -> dict:
    """``GET /api/studies/<id>`` of optuna-dashboard's own WSGI app, without a server."""
    import json

    from optuna_dashboard import wsgi

    app = wsgi(storage)
    status: list[str] = []
    environ = {
        "REQUEST_METHOD": "GET",
        "PATH_INFO": f"/api/studies/{study_id}",
        "QUERY_STRING": "after=0",
        "wsgi.input": io.BytesIO(),
        "wsgi.errors": io.StringIO(),
        "wsgi.url_scheme": "http",
        "SERVER_NAME": "127.0.0.1",
        "SERVER_PORT": "80",
    }
    body = b"".join(app(environ, lambda s, headers, exc_info=None: status.append(s)))
    assert status and status[0].startswith("200"), (status, body[:200])
    return json.loads(body)


def test_annotate_with_shared_transfer_scores_equals_its_own_pass(evaluator) -> None:
    """annotate_front_and_baselines scores the front and the baselines in one pass over the variants: the same columns."""
    variants = rb.draw_variants(rb.DEFAULT_SPREAD, 2, 11)
    frame = pd.DataFrame({"config_key": [SETS[0].key, "empty"], "mre_validation_hi": [50.0, np.nan]})
    own = rb.annotate(frame, evaluator, variants=variants)
    shared = rb.transfer(evaluator, [*SETS, SensorSet((MIRROR,))], variants)
    again = rb.annotate(frame, evaluator, variants=variants, scores=shared)
    pd.testing.assert_frame_equal(own, again)
    assert math.isfinite(own.at[0, "mre_transfer"]) and own.at[0, "transfer_verdict"] in ("keeps", "nominal-fit")


def test_transfer_in_forked_processes_gives_the_same_scores(evaluator) -> None:
    """The variants shared out among processes: the same numbers as one after the other."""
    variants = rb.draw_variants(rb.DEFAULT_SPREAD, 3, 5)
    one = rb.transfer(evaluator, SETS, variants)
    two = rb.transfer(evaluator, SETS, variants, processes=2)
    assert one == two and all(math.isfinite(v["mre_transfer"]) for v in one.values())
