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
    # reading order: the validated error (and its interval) first, then the search's own score
    assert list(frame.columns[:6]) == ["number", "state", "cost", "mre_validation", "mre_validation_lo", "mre_validation_hi"]
    cols = list(frame.columns)
    assert cols.index("mre") < cols.index("mre_Fx") and cols.index("mre_validation_hi") < cols.index("mre")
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
    assert "## Best configuration per budget (pool score)" in md and "| ≤" not in md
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


# ---------------------------------------------------------------- pareto.png with validated errors


def _validated(frame: pd.DataFrame, shift: float = 1.3) -> pd.DataFrame:
    """Validated columns (in %) from the pool score: validated = shift × pool, interval ±20 %."""
    out = frame.copy()
    v = out["mre"].to_numpy(dtype=float) * shift
    out["mre_validation"], out["mre_validation_lo"], out["mre_validation_hi"] = v, 0.8 * v, 1.2 * v
    return out


def _crowded() -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Twelve front sets and eight baselines packed into a small corner of the plane."""
    rows = [trial(i, attrs(f"crown:accelerometer:1x{i + 1}", 30.0 + 4 * i, 2.0 / (1 + 0.15 * i))) for i in range(12)]
    rows += [trial(20 + j, attrs(f"rim_l:displacement:1x{j + 1}", 45.0 + 2 * j, 1.6 + 0.05 * j)) for j in range(8)]
    rows += [trial(40, attrs("shoulder_l:strain_gauge:1x1", 900.0, 80.0))]  # far away: forces a wide, log error axis
    frame = trials_frame(rows, targets=TARGETS)
    front = _validated(pareto_frame(frame, objectives=["cost", "mre"]))
    base_rows = {f"paper_model_{j + 1}": {**trial_row(attrs(f"rim_l:displacement:1x{j + 1}", 45.0 + 2 * j, 1.6 + 0.05 * j), targets=TARGETS),
                                            "mre_validation": 2.0 + 0.05 * j, "mre_validation_lo": 1.8, "mre_validation_hi": 2.3} for j in range(8)}
    base = baselines_frame(base_rows, front, objectives=["cost", "mre"])
    return frame, front, base


def test_pareto_labels_do_not_overlap_on_a_crowded_front() -> None:
    import matplotlib.pyplot as plt
    from matplotlib.text import Text

    from placement.report.figures import pareto_figure

    frame, front, base = _crowded()
    fig = pareto_figure(frame, front, base, title="crowded")
    try:
        fig.canvas.draw()  # measure the labels where the saved figure has them
        renderer = fig.canvas.get_renderer()
        texts = [a.get_text() for a in fig.labels]
        assert texts == [f"P{i}" for i in range(1, len(front) + 1)] + [f"paper_model_{j}" for j in range(1, 9)]
        boxes = [Text.get_window_extent(a, renderer) for a in fig.labels]
        clashes = [(texts[i], texts[j]) for i in range(len(boxes)) for j in range(i) if boxes[i].overlaps(boxes[j])]
        assert clashes == []
        # labels moved off their points carry a leader line
        assert any(a.arrow_patch is not None for a in fig.labels)
        assert fig.axes[0].get_yscale() == "log"
    finally:
        plt.close(fig)


def test_pareto_draws_validated_intervals_and_says_what_is_validated() -> None:
    import matplotlib.pyplot as plt
    from matplotlib.container import ErrorbarContainer

    from placement.report.figures import pareto_figure

    frame, front, base = _crowded()
    fig = pareto_figure(frame, front, base, validation={"n_pool": 80, "n_validation": 20, "scheme": "5-fold"})
    try:
        ax = fig.axes[0]
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert f"front: validated MRE, 95 % interval ({len(front)})" in legend
        assert "front: pool score" in legend and "baselines: validated MRE, 95 % interval" in legend
        bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
        assert len(bars) == 2  # front and baselines
        caption = fig.caption.get_text()
        assert "validated MRE" in caption and "pool 80 conditions, validation 20" in caption and "pool score: 5-fold" in caption
    finally:
        plt.close(fig)
    plain = pareto_figure(frame, pareto_frame(frame, objectives=["cost", "mre"]), None)
    try:
        assert plain.caption.get_text().startswith("Not validated")
        assert not [c for c in plain.axes[0].containers if isinstance(c, ErrorbarContainer)]
    finally:
        plt.close(plain)


def test_pareto_with_an_empty_front_draws_the_infeasible_trials(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    from placement.report.figures import pareto_figure

    rows = [trial(i, attrs(f"crown:accelerometer:1x{i + 1}", 50.0 + 10 * i, 1.0 + i, feasible=False)) for i in range(5)]
    frame = trials_frame(rows, targets=TARGETS)
    front = pareto_frame(frame, objectives=["cost", "mre"])
    assert front.empty
    fig = pareto_figure(frame, front, None, budget=20.0, title="tiny budget")
    try:
        ax = fig.axes[0]
        assert "no sensor set met the constraints" in ax.get_title()
        assert "infeasible trials (5)" in [t.get_text() for t in ax.get_legend().get_texts()]
        assert "front is empty" in fig.caption.get_text()
    finally:
        plt.close(fig)
    assert plot_pareto(frame, front, None, tmp_path / "empty.png", budget=20.0).stat().st_size > 5000
