"""Report tables, summary arithmetic and figures on hand-made trials with known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from optuna.distributions import IntDistribution
from optuna.trial import TrialState, create_trial

from placement.report.figures import plot_pareto, plot_position_type_frequency, position_type_counts
from placement.report.summary import best_per_budget, budget_levels, front_text, improvement_steps, summary_markdown
from placement.report.tables import baselines_frame, non_dominated, pareto_frame, trial_row, trials_frame

TARGETS = ["Fx", "Fy"]


def attrs(key: str, cost: float, mre: float | None, *, feasible: bool = True, dup: int | None = None) -> dict:
    out = {
        "config_key": key,
        "description": f"desc {key}",
        "cost": cost,
        "mre": mre,
        "feasible": feasible,
        "result": {
            "metrics": {"mre": mre, "mre_Fx": None if mre is None else mre * 1.5, "mre_Fy": None if mre is None else mre * 0.5, "n_features_Fx": 3.0},
            "features": {"Fx": ["crown.A1.h0", "crown.A1.h1"], "Fy": []},
            "fallback": {"Fx": False, "Fy": True},
            "warnings": {"FeatureWarning": 2},
            "timings": {"total": 0.01},
        },
    }
    if dup is not None:
        out["duplicate_of"] = dup
    return out


def trial(number: int, a: dict, state: TrialState = TrialState.COMPLETE):
    values = [a["cost"], a["mre"]] if state == TrialState.COMPLETE else None
    t = create_trial(state=state, values=values, params={"n": 0}, distributions={"n": IntDistribution(0, 1)}, user_attrs=a)
    t.number = number
    return t


K1 = "crown:accelerometer:1x1"
K2 = "crown:accelerometer:13x1|sidewall_r:displacement:3x1"
K3 = "sidewall_l:displacement:3x2"
K4 = "crown:strain_gauge:2x1"

TRIALS = [
    trial(0, attrs(K1, 35.0, 0.20)),
    trial(1, attrs(K2, 135.0, 0.05)),
    trial(2, attrs(K3, 180.0, 0.08)),  # dominated by K2
    trial(3, attrs(K1, 35.0, 0.20, dup=0)),  # duplicate
    trial(4, attrs(K4, 14.0, 0.02, feasible=False)),  # infeasible (breaks a constraint)
    trial(5, attrs("empty", 0.0, None, feasible=False), TrialState.FAIL),
    trial(6, attrs(K1 + "|rim_r:displacement:1x1", 125.0, 0.05)),  # cheaper than K2 at equal error: dominates it
]


def test_trial_row_columns_and_derived_counts() -> None:
    row = trial_row(attrs(K2, 135.0, 0.05), targets=TARGETS)
    assert row["cost"] == 135.0 and row["mre"] == 0.05
    assert row["mre_Fx"] == pytest.approx(0.075) and np.isnan(row["nrmse_Fx"])
    assert (row["n_sensors"], row["n_channels"]) == (2, 3)
    assert row["features_Fx"] == "crown.A1.h0 crown.A1.h1" and row["fallback_Fy"] is True
    assert row["warnings_FeatureWarning"] == 2 and row["warnings_MeasurementWarning"] == 0
    # the same column names in every table
    assert list(trial_row({}, targets=TARGETS)) == list(row)


def test_trials_frame_has_one_row_per_trial() -> None:
    frame = trials_frame(TRIALS, targets=TARGETS)
    assert list(frame["number"]) == list(range(7))
    assert list(frame.columns[:5]) == ["number", "state", "cost", "mre", "mre_Fx"]
    assert frame.loc[3, "duplicate_of"] == 0 and pd.isna(frame.loc[0, "duplicate_of"])
    assert frame.loc[5, "state"] == "FAIL" and not frame.loc[5, "feasible"]


def test_pareto_is_the_non_dominated_feasible_subset() -> None:
    frame = trials_frame(TRIALS, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    # K4 is cheapest and best but infeasible; the FAIL trial is out; K3 and K2 are dominated.
    assert list(front["config_key"]) == [K1, K1 + "|rim_r:displacement:1x1"]
    assert list(front["rank"]) == [1, 2]
    assert list(front["number"]) == [0, 6]  # the first trial of a duplicated configuration
    assert "state" not in front.columns


def test_non_dominated_keeps_ties_and_drops_equal_error_at_higher_cost() -> None:
    p = np.array([[1.0, 1.0], [1.0, 1.0], [2.0, 1.0], [0.5, 3.0], [3.0, 0.1]])
    assert list(non_dominated(p)) == [True, True, False, True, True]


def test_baselines_dominated_by_the_front() -> None:
    frame = trials_frame(TRIALS, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    rows = {
        "on": {**trial_row(attrs(K1, 35.0, 0.20), targets=TARGETS), "number": 0},
        "beaten": {**trial_row(attrs(K3, 180.0, 0.08), targets=TARGETS), "number": 2},
        "cheap": {**trial_row(attrs("x", 10.0, 0.5), targets=TARGETS), "number": pd.NA},
        "undefined": {**trial_row(attrs("y", 40.0, None), targets=TARGETS), "number": pd.NA},
    }
    table = baselines_frame(rows, front, objectives=["cost", "mre"], reference={"on": {"paper_mre_Fx_pct": 9.59}})
    table = table.set_index("name")
    assert table.loc["on", "on_front"] and not table.loc["on", "dominated_by_front"]
    assert table.loc["beaten", "dominated_by_front"]
    # the most accurate dominating configuration is named
    assert table.loc["beaten", "dominated_by_key"] == K1 + "|rim_r:displacement:1x1"
    assert table.loc["beaten", "dominated_by_cost"] == 125.0
    assert not table.loc["cheap", "dominated_by_front"]  # nothing on the front costs ≤ 10 €
    assert table.loc["undefined", "dominated_by_front"] and table.loc["undefined", "dominated_by_key"] == K1
    assert table.loc["on", "paper_mre_Fx_pct"] == 9.59


def test_budget_levels_and_best_per_budget() -> None:
    assert budget_levels([35.0, 125.0]) == [50.0, 100.0, 200.0]
    assert budget_levels([]) == []
    frame = trials_frame(TRIALS, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    bands = best_per_budget(front, [50.0, 100.0, 200.0])
    # 100 € buys nothing better than 50 € does, so that band is left out
    assert list(bands["budget"]) == [50.0, 200.0]
    assert list(bands["config_key"]) == [K1, K1 + "|rim_r:displacement:1x1"]


def test_improvement_steps_arithmetic() -> None:
    front = pd.DataFrame({"cost": [10.0, 30.0, 40.0, 90.0], "mre": [30.0, 10.0, 10.0, 5.0], "description": ["a", "b", "c", "d"]})
    # mre is in per cent (as the evaluator reports it), so gains are percentage points
    steps = improvement_steps(front)
    # the 40 € point does not improve on 30 €; steps 10 → 30 (20 points for 20 €) and 30 → 90 (5 for 60 €)
    assert list(steps["to_cost"]) == [30.0, 90.0]
    assert steps["gain_pp"].tolist() == pytest.approx([20.0, 5.0])
    assert steps["pp_per_100_eur"].tolist() == pytest.approx([100.0, 100 * 5.0 / 60.0])


def test_front_text_and_summary_mention_the_essentials() -> None:
    frame = trials_frame(TRIALS, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    text = front_text(front, targets=TARGETS)
    assert "0.20 %" in text and "desc " + K1 in text
    rows = {"paper_model_1": {**trial_row(attrs(K3, 180.0, 0.08), targets=TARGETS), "number": 2}}
    base = baselines_frame(rows, front, objectives=["cost", "mre"], reference={"paper_model_1": {"paper_mre_Fx_pct": 9.59, "paper_mre_Fy_pct": 8.73}})
    md = summary_markdown(
        name="t",
        description="A test.",
        targets=TARGETS,
        trials=frame,
        pareto=front,
        baselines=base,
        facts={"data": "hand-made", "sampler": "nsga2", "n_new": 7, "budget": None, "sensitivity_undefined": 4, "storage": "sqlite:////x/study.db"},
        timings={"search": 1.0, "total": 2.0},
        dashboard="optuna-dashboard sqlite:////x/study.db",
    )
    assert "## Best set per budget (pool score)" in md and "| ≤" not in md
    assert "beaten by P2 (125 €, 0.05 %)" in md
    assert "Table 5" in md and "Fx 9.59 %" in md
    assert "1 repeated a set already evaluated" in md and "1 trial had no usable feature" in md
    assert "optuna-dashboard sqlite:////x/study.db" in md
    assert "**Undefined sensitivity indices**: 4 MDRM indices" in md
    assert len(md.splitlines()) < 100  # a few screens at most


def test_figures_are_written(tmp_path: Path) -> None:
    frame = trials_frame(TRIALS, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    rows = {"paper_model_1": {**trial_row(attrs(K3, 180.0, 0.08), targets=TARGETS), "number": 2}}
    base = baselines_frame(rows, front, objectives=["cost", "mre"])
    for path in (
        plot_pareto(frame, front, base, tmp_path / "p.png", budget=150.0, title="t"),
        plot_position_type_frequency(front, tmp_path / "f.png", types=["accelerometer", "displacement", "strain_gauge"]),
    ):
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_position_type_counts() -> None:
    front = pd.DataFrame({"config_key": [K1, K2, K1 + "|rim_r:displacement:1x1", "empty"]})
    counts = position_type_counts(front, types=["accelerometer", "displacement"])
    assert counts.loc["crown", "accelerometer"] == 3
    assert counts.loc["sidewall_r", "displacement"] == 1 and counts.loc["rim_r", "displacement"] == 1
    assert counts.to_numpy().sum() == 5
