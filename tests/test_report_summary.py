"""summary.md and the table rules on hand-made front, baseline and trial frames with validated errors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from placement.report.summary import (
    best_per_budget,
    cheaper_within_interval,
    front_text,
    improvement_steps,
    infeasibility_reasons,
    summary_markdown,
)
from placement.report.tables import features_frame, mark_dominance, order_columns, pareto_frame, short_names

TARGETS = ["Fx", "Fy"]
VALIDATION = {"n_pool": 80, "n_validation": 20, "scheme": "5-fold cross-validation, repeated 2×", "n_bootstrap": 2000}
MODEL_DATA = "embedded tire model, design 'paper' with 100 conditions"


def set_row(key: str, cost: float, pool: float, val: tuple[float, float, float] | None, **extra: object) -> dict:
    """One table row: pool score ``pool`` and validated (value, lo, hi), all in %."""
    row: dict = {
        "cost": cost,
        "mre": pool,
        "mre_pool_sd": pool / 10,
        "mre_Fx": pool * 1.2,
        "mre_Fy": pool * 0.8,
        "feasible": True,
        "config_key": key,
        "description": f"{key}: accelerometer [A1] ×1",
        "features_Fx": " ".join(f"{key}.A1.f{i}" for i in range(40)),
        "features_Fy": f"{key}.A1.h0",
        "warnings_FeatureWarning": 1_000,
    }
    if val is not None:
        v, lo, hi = val
        row.update({"mre_validation": v, "mre_validation_lo": lo, "mre_validation_hi": hi})
        for f, k in (("Fx", 1.1), ("Fy", 0.9)):
            row.update({f"mre_validation_{f}": v * k, f"mre_validation_{f}_lo": lo * k, f"mre_validation_{f}_hi": hi * k})
    row.update(extra)
    return row


def front(validated: bool = True) -> pd.DataFrame:
    """P3 and P4 overlap (2.0–3.0 against 1.8–2.6); P1, P2 are clear of everything else."""
    rows = [
        set_row("rim_l", 20.0, 30.0, (28.0, 24.0, 32.0)),
        set_row("sidewall_l", 45.0, 5.0, (6.0, 5.0, 7.0)),
        set_row("crown", 60.0, 2.0, (2.5, 2.0, 3.0)),
        set_row("shoulder_r", 150.0, 1.0, (2.2, 1.8, 2.6)),
    ]
    frame = pd.DataFrame(rows)
    if not validated:
        frame = frame.drop(columns=[c for c in frame.columns if c.startswith("mre_validation")])
    frame.insert(0, "rank", range(1, len(frame) + 1))
    frame.insert(1, "short_name", [f"P{i}" for i in frame["rank"]])
    return frame


def baselines(validated: bool = True) -> pd.DataFrame:
    rows = [
        {"name": "clear", **set_row("b1", 80.0, 4.0, (4.5, 4.0, 5.0))},  # P3 is cheaper, better and apart
        {"name": "close", **set_row("b2", 160.0, 2.4, (2.4, 2.1, 2.8))},  # P4 beats it within the intervals
        {"name": "flattered", **set_row("b3", 70.0, 1.5, (3.5, 3.2, 3.8))},  # pool score says not beaten; validation says P3 beats it
    ]
    frame = pd.DataFrame(rows)
    if not validated:
        frame = frame.drop(columns=[c for c in frame.columns if c.startswith("mre_validation")])
    return mark_dominance(frame, front(validated), objectives=["cost", "mre"])


def trials(n_fail: int = 1) -> pd.DataFrame:
    rows = [set_row(k, c, m, None) for k, c, m in (("rim_l", 20, 30), ("sidewall_l", 45, 5), ("crown", 60, 2), ("shoulder_r", 150, 1))]
    rows += [set_row("extra", 300.0, 8.0, None, warnings_FeatureWarning=4_568_539, warnings_MeasurementWarning=3)]
    frame = pd.DataFrame(rows)
    frame.insert(0, "number", range(len(frame)))
    frame.insert(1, "state", "COMPLETE")
    frame["duplicate_of"] = pd.array([pd.NA] * len(frame), dtype="Int64")
    frame["reason"] = ""
    frame["fallback_Fx"] = [False, True, False, False, False]
    frame["n_dropped_features"] = 10.0
    fails = pd.DataFrame(
        {"number": range(len(frame), len(frame) + n_fail), "state": "FAIL", "cost": 0.0, "mre": np.nan, "feasible": False,
         "config_key": "empty", "description": "", "reason": "empty sensor set"}
    )
    out = pd.concat([frame, fails], ignore_index=True)
    out["duplicate_of"] = out["duplicate_of"].astype("Int64")
    return out


def summary(pareto: pd.DataFrame, base: pd.DataFrame, **facts: object) -> str:
    all_facts = {"data": MODEL_DATA, "validation": VALIDATION, "windows": "estimated", "sampler": "nsga2", "n_new": 6, "budget": None,
                 "sensitivity_undefined": 5267, "storage": "memory", **facts}
    return summary_markdown(
        name="t", description="A test.", targets=TARGETS, trials=trials(), pareto=pareto, baselines=base,
        facts=all_facts, timings={"total": 1.0}, dashboard=None,
    )


def test_validated_summary_recommends_the_cheaper_of_two_overlapping_sets() -> None:
    md = summary(front(), baselines())
    assert "P3 and P4 are within each other's intervals: P3 is cheaper" in md
    # the 50 € band's best set (P2) is clear of P1: no recommendation for it
    assert "P1 and P2" not in md
    assert "## Best configuration per budget (validated)" in md
    assert "| 200 € | P4 | 150 € | 2.20 % [1.80–2.60] |" in md


def test_summary_says_where_the_numbers_come_from_and_how_they_were_validated() -> None:
    md = summary(front(), baselines())
    assert "on the embedded tire model, not your tire" in md
    assert "80 operating conditions of the search pool and 20 validation conditions" in md
    assert "2,000 resamples" in md and "5-fold cross-validation, repeated 2×" in md
    assert "`×2` means two sensors at that position" in md and "`[LE1, LE2, LE3]`" in md
    # the front table defines every short name with cost, description and validated interval
    assert "| P1 | 20 € | 28.00 % [24.00–32.00] |" in md
    assert "ORACLE" not in md
    dataset = summary(front(), baselines(), data="dataset rig.npz, 240 conditions", data_source="dataset")
    assert "All numbers are on dataset rig.npz, 240 conditions." in dataset and "not your tire" not in dataset


def test_oracle_run_is_labelled_in_the_title_and_first_lines() -> None:
    md = summary(front(), baselines(), windows="oracle")
    head = md.splitlines()[:4]
    assert "ORACLE" in head[0]
    assert any("true contact length, which no car knows" in line for line in head)


def test_baselines_verdicts_use_validated_errors() -> None:
    base = baselines().set_index("name")
    assert base.loc["clear", "dominated_by_name"] == "P3" and bool(base.loc["clear", "dominated_clearly"])
    assert base.loc["close", "dominated_by_name"] == "P4" and not bool(base.loc["close", "dominated_clearly"])
    # on the pool score (1.5 %) nothing at ≤ 70 € beats it; validated (3.5 %) P3 does
    assert base.loc["flattered", "dominated_by_front"] and base.loc["flattered", "dominance_basis"] == "validated"
    pool = baselines(validated=False).set_index("name")
    assert not pool.loc["flattered", "dominated_by_front"] and pool.loc["flattered", "dominance_basis"] == "pool score"
    md = summary(front(), baselines())
    assert "beaten by P3 (60 €, 2.50 %) (clearly: intervals apart)" in md
    assert "beaten by P4 (150 €, 2.20 %) (intervals overlap" in md


def test_next_euro_uses_validated_errors_and_flags_steps_within_the_intervals() -> None:
    steps = improvement_steps(front())
    assert list(steps["to_name"]) == ["P2", "P3", "P4"]
    assert steps["to_mre"].tolist() == pytest.approx([6.0, 2.5, 2.2])
    assert steps["within_interval"].tolist() == [False, False, True]
    md = summary(front(), baselines())
    assert "## What the next euro buys (validated)" in md and "within intervals: may be noise" in md


def test_best_per_budget_ranks_by_validated_error() -> None:
    f = front()
    # make P3 validate better than the dearer P4: within 200 € the answer is P3, not the pool's P4
    f.loc[2, ["mre_validation", "mre_validation_lo", "mre_validation_hi"]] = [1.5, 1.2, 1.8]
    bands = best_per_budget(f, [100.0, 200.0])
    assert list(bands["short_name"]) == ["P3"]
    assert cheaper_within_interval(front(), front().iloc[3])["short_name"] == "P3"
    assert cheaper_within_interval(front(), front().iloc[1]) is None


def test_unvalidated_study_says_so_and_keeps_working() -> None:
    md = summary(front(validated=False), baselines(validated=False), validation=None)
    assert "**Not validated**" in md and "pool score" in md
    assert "[" not in md.split("## Best configuration per budget")[1].split("##")[0].replace("[A1]", "")  # no intervals claimed
    assert "## Best configuration per budget (pool score)" in md
    assert "not validated" in front_text(front(validated=False), targets=TARGETS)


def test_empty_front_is_reported_with_its_reason() -> None:
    empty = front().iloc[0:0]
    md = summary(empty, baselines().iloc[0:0], budget=15.0)
    assert "no sensor set met the constraints" in md
    assert "5 of 6 trials cost more than the 15 € budget (cheapest set evaluated: 20 €)" in md
    assert "1 trial failed: empty sensor set" in md
    assert "single" not in md
    assert infeasibility_reasons(trials(n_fail=0), budget=None) == ["no trial completed with a defined error (5 COMPLETE)"]


def test_diagnostics_explain_each_count_with_readable_numbers() -> None:
    md = summary(front(), baselines())
    diag = md.split("## Diagnostics")[1]
    assert "4,572,539 (curve, feature) cases" in diag and "about 762,090 per set" in diag
    assert "Neither biases the error; they narrow the features available" in diag
    assert "5,267 MDRM indices" in diag
    assert "in 1 of 6 sets no feature reached the MDRM threshold" in diag
    assert "3 readings clipped" in diag and "in 1 of 6 sets (0 on the front)" in diag
    # the warnings moved out of the top of the report, into the last section
    assert md.rstrip().split("\n## ")[-1].startswith("Diagnostics")
    assert "Features not found" not in md.split("## Diagnostics")[0]


def test_column_order_puts_validated_errors_first_and_feature_lists_last() -> None:
    shuffled = front()[["features_Fx", "description", "mre", "mre_validation_Fx", "warnings_FeatureWarning", "cost", "mre_validation", "short_name"]]
    cols = list(order_columns(shuffled).columns)
    assert cols == ["short_name", "cost", "mre_validation", "mre_validation_Fx", "mre", "description", "warnings_FeatureWarning", "features_Fx"]
    base_cols = list(baselines().columns)
    assert base_cols[:3] == ["name", "cost", "mre_validation"]
    assert base_cols[-2:] == ["features_Fx", "features_Fy"]
    long = features_frame(front(), targets=TARGETS)
    assert len(long) == 8 and list(long.columns) == ["set", "config_key", "target", "n_features", "features"]
    assert long.iloc[0]["set"] == "P1" and long.iloc[0]["n_features"] == 40


def test_short_names_follow_cost_and_survive_a_resort() -> None:
    f = front().drop(columns=["short_name"]).iloc[::-1].reset_index(drop=True)
    assert short_names(f) == ["P4", "P3", "P2", "P1"]
    raw = trials().drop(columns=[c for c in ("rank",) if c in trials().columns])
    pareto = pareto_frame(raw, objectives=["cost", "mre"])
    assert list(pareto["short_name"]) == [f"P{i}" for i in range(1, len(pareto) + 1)]
    assert list(pareto.columns[:4]) == ["rank", "short_name", "number", "cost"]


def test_a_line_study_says_its_stress_test_is_judged_against_sets_trained_on_those_tires() -> None:
    from placement.report.summary import robustness_section

    front = pd.DataFrame(
        {
            "short_name": ["P1", "P2"],
            "cost": [14.0, 28.0],
            "mre_validation": [3.9, 2.5],
            "update_hz": [1.8, 1.8],
            "mre_one_lost": [np.inf, 4.0],
            "mre_one_lost_mean": [np.inf, 3.5],
            "lost_worst": ["a", "b"],
            "mre_transfer": [5.8, 4.9],
            "mre_transfer_worst": [7.3, 5.1],
            "mre_transfer_matched": [5.6, 3.1],
            "mre_transfer_matched_lo": [4.6, 2.6],
            "mre_transfer_matched_hi": [6.7, 3.6],
            "transfer_verdict": ["keeps", "line-fit"],
        }
    )
    facts = {"variants": 8, "transfer": "", "spread": {"radial_stiffness_N_per_m": (-0.1, 0.1)}, "line": {"factor": 2.0, "leak": (-0.1, 0.0)}, "n_revolutions": 8}
    text = "\n".join(robustness_section(front, pd.DataFrame(), facts))
    assert "`mre_transfer_matched` [95 %]" in text and "*line-fit*" in text
    assert "| twice the spread (mean / worst) | trained on those tires [95 %] | verdict |" in text
    assert "| 5.80 % / 7.30 % | 5.60 % [4.60–6.70] | keeps |" in text
    assert "tires of twice the spread: P1; fitting the training line's own tires: P2." in text
    nominal = {**facts, "line": None}
    text = "\n".join(robustness_section(front.assign(transfer_verdict=["keeps", "nominal-fit"]), pd.DataFrame(), nominal))
    assert "trained on those tires" not in text and "| other tire (mean / worst) | verdict |" in text
    assert "on the other tires: P1; fitting the nominal tire: P2." in text
