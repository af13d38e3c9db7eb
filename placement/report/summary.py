"""``summary.md``: a report a manager reads without a guide, and the terminal table.

Sections, in reading order:

1. the title (``ORACLE`` first when the features were cut with the simulator's
   true contact length), where the numbers come from (which data, how they were
   validated) and the notation;
2. the front sets with short names ``P1, P2, …`` (cost order) and their
   validated errors with 95 % intervals;
3. the best set per budget, and where two candidates' intervals overlap, the
   cheaper one recommended;
4. where the named baselines (the paper's models) stand;
5. what the next euro buys;
   (after the robustness section) the power and the harvester: the best set per
   budget within a power level, and the speed from which each front set runs on
   the harvester (``facts["energy"]``: ``max_power_uW``, ``harvest_uW``, ``radio_mode``);
6. runtime, files, dashboard;
7. diagnostics (last): every warning count, said in words with whether it matters.

Every error shown is the *validated* MRE when the tables carry it
(``mre_validation``, see :mod:`placement.report.tables`); otherwise the pool
score, labelled as the search's own score.

The ``facts`` mapping
    ``data`` (str)
        One line on the data source, e.g. ``"embedded tire model, design 'paper'
        with 100 conditions"`` or ``"dataset rig.npz, 240 conditions"``.
    ``data_source`` ({"model", "dataset"}, optional)
        Where the signals came from; inferred from ``data`` when missing.
    ``validation`` (mapping or None, optional)
        ``{"n_pool": int, "n_validation": int, "scheme": str, "n_bootstrap": int}``:
        conditions in the search pool and in the validation block, the pool
        scoring scheme in words (e.g. ``"5-fold, repeated 2×"``), bootstrap
        resamples of the interval.  None or missing: validation was off.
    ``population`` (str, optional), ``across_line`` (bool, optional)
        Which tires the numbers describe (``pipeline.population_text``), written
        first; whether the training conditions lie each on its own tire of the line.
    ``windows`` ({"estimated", "rated", "oracle"}, optional)
        How the sub-area windows were cut: from the set's own curves, from the
        tire's rated contact length, or from the simulator's true contact length
        (``oracle``: labelled prominently).
    ``sampler`` (str), ``n_new`` (int), ``budget`` (float or None), ``max_mre``
    (float or None, per cent), ``sensitivity_undefined`` (int: NaN MDRM indices),
    ``sensitivity_warnings`` (int), ``threshold`` (float, the selection's MDRM
    threshold), ``storage`` (str, masked URL).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .tables import VALIDATION, has_validation, short_names
from ..names import NOMINAL_ROLLING_RADIUS_M

__all__ = [
    "budget_levels",
    "power_levels",
    "power_section",
    "error_column",
    "best_per_budget",
    "cheaper_within_interval",
    "improvement_steps",
    "infeasibility_reasons",
    "front_text",
    "summary_markdown",
    "write_summary",
]

# Explanation of the notation, given once at the top of the summary.
NOTATION = (
    "Notation: a set is written `position: sensor type [axes read] ×count`; `[LE1, LE2, LE3]` are the axes a "
    "sensor reads (1 radial, 2 circumferential, 3 lateral; A acceleration, LE strain, U displacement), and "
    "`×2` means two sensors at that position, spread around the circumference. MRE is the mean relative error "
    "of the force estimate in %, lower is better."
)


# ------------------------------------------------------------------ formatting


def _num(x: Any) -> float:
    try:
        return float("nan") if x is None or x is pd.NA else float(x)
    except (TypeError, ValueError):
        return float("nan")


def _pct(x: Any) -> str:
    v = _num(x)
    return "–" if not math.isfinite(v) else f"{v:.2f} %"


def _pct_ci(v: Any, lo: Any, hi: Any) -> str:
    """``"0.27 % [0.21–0.35]"``, or without the interval where it is missing."""
    text = _pct(v)
    lo, hi = _num(lo), _num(hi)
    if text != "–" and math.isfinite(lo) and math.isfinite(hi):
        text += f" [{lo:.2f}–{hi:.2f}]"
    return text


def _eur(x: Any) -> str:
    v = _num(x)
    return "–" if not math.isfinite(v) else f"{v:,.0f} €"


def _count(n: Any) -> str:
    """An integer count with thousands separators (``4,572,539``)."""
    v = _num(n)
    return "–" if not math.isfinite(v) else f"{int(round(v)):,}"


def _n(count: Any, word: str) -> str:
    """``"1 trial"``, ``"3 trials"`` (with thousands separators)."""
    return f"{_count(count)} {word}" + ("" if _num(count) == 1 else "s")


def _rate(total: float, n: int) -> str:
    """A per-set rate that reads: ``1,805`` or ``0.4``."""
    if n <= 0:
        return "–"
    r = total / n
    return f"{r:,.0f}" if r >= 10 else f"{r:.1f}"


def _md_table(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "_none_\n"
    cols = list(frame.columns)
    out = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, r in frame.iterrows():
        out.append("| " + " | ".join(str(r[c]).replace("|", "\\|") for c in cols) + " |")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ arithmetic


def error_column(frame: pd.DataFrame) -> str:
    """``mre_validation`` when the table carries validated errors, else ``mre`` (the pool score)."""
    return VALIDATION if has_validation(frame) else "mre"


def _interval(row: Mapping[str, Any], error: str) -> tuple[float, float]:
    return _num(row.get(f"{error}_lo")), _num(row.get(f"{error}_hi"))


def _overlap(a: Mapping[str, Any], b: Mapping[str, Any], error: str) -> bool:
    """True when the two rows' intervals on ``error`` share a point (False without intervals)."""
    (alo, ahi), (blo, bhi) = _interval(a, error), _interval(b, error)
    if not all(math.isfinite(v) for v in (alo, ahi, blo, bhi)):
        return False
    return alo <= bhi and blo <= ahi


def budget_levels(costs: Sequence[float], *, max_levels: int = 8) -> list[float]:
    """Round budget levels (1-2-5 series, euro) spanning the front's costs."""
    c = np.asarray([v for v in costs if math.isfinite(v) and v > 0], dtype=float)
    if not c.size:
        return []
    lo, hi = c.min(), c.max()
    levels = []
    for exp in range(int(math.floor(math.log10(lo))) - 1, int(math.ceil(math.log10(hi))) + 2):
        for m in (1, 2, 5):
            v = m * 10.0**exp
            if v >= lo and (not levels or levels[-1] < hi):
                levels.append(v)
    return levels[: max_levels]


def _with_names(pareto: pd.DataFrame) -> pd.DataFrame:
    front = pareto.copy()
    front["short_name"] = short_names(pareto) if len(pareto) else []
    return front


def best_per_budget(pareto: pd.DataFrame, levels: Sequence[float], *, error: str | None = None) -> pd.DataFrame:
    """The most accurate front set within each budget level.

    Parameters
    ----------
    pareto : DataFrame
        ``pareto.csv``.
    levels : sequence of float
        Budgets in euro.
    error : str, optional
        The error column to rank by (default :func:`error_column`: validated when present).

    Returns
    -------
    DataFrame
        ``budget`` plus the front row's columns (with ``short_name``); a level
        whose answer equals the previous level's is left out.
    """
    error = error or error_column(pareto)
    front = _with_names(pareto)
    rows = []
    last = None
    for level in levels:
        within = front[(front["cost"] <= level) & np.isfinite(pd.to_numeric(front[error], errors="coerce").to_numpy(dtype=float))]
        if within.empty:
            continue
        best = within.sort_values([error, "cost"]).iloc[0]
        if best["config_key"] == last:
            continue
        last = best["config_key"]
        rows.append({"budget": level, **best.to_dict()})
    return pd.DataFrame(rows)


def cheaper_within_interval(pareto: pd.DataFrame, row: Mapping[str, Any], *, error: str | None = None) -> pd.Series | None:
    """The cheapest front set that costs less than ``row`` and whose interval overlaps ``row``'s.

    Two sets whose 95 % intervals overlap cannot be told apart on the
    validation block; the cheaper is then the recommendation.

    Returns
    -------
    Series or None
        The front row (with ``short_name``), or None when no cheaper set
        overlaps (or there are no intervals).
    """
    error = error or error_column(pareto)
    front = _with_names(pareto).sort_values("cost", kind="stable")
    for _, other in front.iterrows():
        if _num(other["cost"]) < _num(row.get("cost")) and _overlap(other, row, error):
            return other
    return None


def improvement_steps(pareto: pd.DataFrame, *, error: str | None = None) -> pd.DataFrame:
    """Steps along the front where spending more lowers the error.

    Parameters
    ----------
    pareto : DataFrame
    error : str, optional
        The error column (default :func:`error_column`: validated when present).
        The steps follow the lower envelope of that error against cost.

    Returns
    -------
    DataFrame
        ``from_name, to_name, from_cost, to_cost, from_mre, to_mre, extra_cost,
        gain_pp, pp_per_100_eur, within_interval`` (the two intervals overlap:
        the step may be noise), ``description`` (the set after the step).
        Errors and gains in per cent / percentage points.
    """
    error = error or error_column(pareto)
    front = _with_names(pareto)
    f = front[np.isfinite(pd.to_numeric(front[error], errors="coerce").to_numpy(dtype=float))].sort_values(["cost", error])
    hull = []
    for _, r in f.iterrows():
        if not hull or r[error] < hull[-1][error]:
            hull.append(r)
    rows = []
    for a, b in zip(hull, hull[1:]):
        extra = float(b["cost"] - a["cost"])
        gain = float(a[error] - b[error])  # percentage points
        rows.append(
            {
                "from_name": a["short_name"],
                "to_name": b["short_name"],
                "from_cost": float(a["cost"]),
                "to_cost": float(b["cost"]),
                "from_mre": float(a[error]),
                "to_mre": float(b[error]),
                "extra_cost": extra,
                "gain_pp": gain,
                "pp_per_100_eur": 100 * gain / extra if extra > 0 else float("inf"),
                "within_interval": _overlap(a, b, error),
                "description": b["description"],
            }
        )
    return pd.DataFrame(rows)


def infeasibility_reasons(trials: pd.DataFrame, *, budget: float | None = None, max_mre: float | None = None) -> list[str]:
    """Why trials did not make the front, in words, most frequent first.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``.
    budget : float, optional
        The study's budget (euro): trials that cost more broke it.
    max_mre : float, optional
        The study's error ceiling (per cent, on the pool score).

    Returns
    -------
    list of str
        E.g. ``"142 of 150 trials cost more than the 20 € budget (cheapest set
        evaluated: 35 €)"``, ``"8 trials failed: empty sensor set"``.
    """
    evaluated = trials[trials["config_key"].astype(str) != ""] if "config_key" in trials.columns else trials
    n = len(trials)
    out: list[str] = []
    cost = pd.to_numeric(evaluated.get("cost", pd.Series(dtype=float)), errors="coerce")
    mre = pd.to_numeric(evaluated.get("mre", pd.Series(dtype=float)), errors="coerce")
    if budget is not None and cost.notna().any():
        over = int((cost > budget).sum())
        if over:
            positive = cost[cost > 0]
            cheapest = f" (cheapest set evaluated: {_eur(positive.min())})" if positive.size else ""
            out.append(f"{_count(over)} of {_count(n)} trials cost more than the {_eur(budget)} budget{cheapest}")
    if max_mre is not None and mre.notna().any():
        over = int((mre > max_mre).sum())
        if over:
            out.append(f"{_count(over)} of {_count(n)} trials have an error above the {max_mre:g} % ceiling (best: {_pct(mre.min())})")
    if "reason" in trials.columns:
        reasons = trials["reason"].fillna("").astype(str)
        for text, k in reasons[reasons != ""].value_counts().items():
            out.append(f"{_n(k, 'trial')} failed: {text}")
    if not out:
        states = trials["state"].value_counts().to_dict() if "state" in trials.columns else {}
        out.append(f"no trial completed with a defined error ({', '.join(f'{v} {k}' for k, v in states.items()) or 'no trials'})")
    return out


def front_text(pareto: pd.DataFrame, *, targets: Sequence[str], max_rows: int = 12, width: int = 70) -> str:
    """A plain-text table of the front for the terminal (cheapest first; validated errors when present)."""
    if pareto.empty:
        return "no feasible configuration on the front"
    error = error_column(pareto)
    per = (lambda t: f"{VALIDATION}_{t}") if error == VALIDATION else (lambda t: f"mre_{t}")
    names = short_names(pareto)
    label = "validated" if error == VALIDATION else "mre"
    head = f"{'':>4}  {'cost':>8}  {label:>9}  " + "  ".join(f"{t:>8}" for t in targets) + "  configuration"
    lines = [head, "-" * len(head)]
    idx = list(range(len(pareto))) if len(pareto) <= max_rows else [*range(max_rows - 1), len(pareto) - 1]
    for i, j in enumerate(idx):
        r = pareto.iloc[j]
        if len(pareto) > max_rows and i == max_rows - 1:
            lines.append(f"{'…':>4}  ({len(pareto) - max_rows} more in pareto.csv)")
        desc = str(r["description"])
        desc = desc if len(desc) <= width else desc[: width - 1] + "…"
        lines.append(
            f"{names[j]:>4}  {r['cost']:>7.0f}€  {_pct(r.get(error)):>9}  " + "  ".join(f"{_pct(r.get(per(t))):>8}" for t in targets) + f"  {desc}"
        )
    if error != VALIDATION:
        lines.append("(errors are the search's own pool score: not validated)")
    return "\n".join(lines)


# ------------------------------------------------------------------ sections


def _is_oracle(facts: Mapping[str, Any]) -> bool:
    return str(facts.get("windows", "")).lower() == "oracle"


def _source_lines(facts: Mapping[str, Any], validated: bool) -> list[str]:
    """Where the numbers come from: data, windows, validation, in plain sentences."""
    data = str(facts.get("data", "")).strip()
    source = facts.get("data_source") or ("model" if "embedded" in data.lower() or "model" in data.lower() else "dataset")
    if source == "model":
        where = f"All numbers are on the embedded tire model, not your tire ({data or 'embedded tire model'})."
    else:
        where = f"All numbers are on {data or 'the study dataset'}."
    windows = str(facts.get("windows", "")).lower()
    window_text = {
        "estimated": "Sub-area windows (entry / contact patch / exit) were estimated from each set's own curves, as a car could.",
        "rated": "Sub-area windows come from the tire's rated contact length (fixed geometry a car knows), not from the curves.",
        "oracle": "**Sub-area windows were cut with the simulator's true contact length, which no car knows (ORACLE).**",
    }.get(windows, "")
    val = facts.get("validation")
    if validated and isinstance(val, Mapping):
        how = (
            f"Accuracy is **validated**: the {_count(val.get('n_pool'))} operating conditions of the search pool and "
            f"{_count(val.get('n_validation'))} validation conditions were split once; the search never saw the validation "
            f"block. Each front set and baseline was refit on the whole pool and scored once on the validation block; "
            f"[lo–hi] is a 95 % bootstrap interval over validation conditions ({_count(val.get('n_bootstrap'))} resamples). "
            f"The search's own score (*pool score*: {val.get('scheme', 'repeated splits inside the pool')}) is shown for comparison only, "
            "with the range it predicts for the validated error (from the pool alone)."
        )
    elif validated:
        how = (
            "Accuracy is **validated** on conditions the search never saw, with a 95 % bootstrap interval [lo–hi]; "
            "the pool score is the search's own."
        )
    elif isinstance(val, Mapping) and val.get("n_validation"):
        # A block was held out, but nothing below carries a validated error (an empty front).
        how = (
            f"A validation block of {_count(val.get('n_validation'))} conditions was held out from the "
            f"{_count(val.get('n_pool'))} of the search pool, but no set reached the front, so no validated error is "
            "reported here; Diagnostics says why the trials failed."
        )
    else:
        how = (
            "**Not validated**: this study ran without a validation block, so every error below is the search's own "
            "*pool score*, measured on the same conditions the search optimised on. It flatters the chosen sets; "
            "treat small differences as noise."
        )
    sens = str(facts.get("sensitivity_source", "")).strip()
    indices = ""
    if sens:
        if source != "model" and "embedded" in sens.lower():
            indices = (
                f"**The feature selection's sensitivity indices come from the embedded tire model, not your tire** ({sens}); "
                "run the MDRM nodes on your tire (`placement design`) and set `sensitivity: {source: dataset, path: ...}`."
            )
        else:
            indices = f"Sensitivity indices: {sens}."
    return [line for line in (where, indices, window_text, how) if line]


def _front_table(front: pd.DataFrame, targets: Sequence[str], error: str) -> str:
    validated = error == VALIDATION
    table: dict[str, list[str]] = {"set": list(front["short_name"]), "cost": [_eur(v) for v in front["cost"]]}
    if validated:
        table["validated MRE [95 %]"] = [_pct_ci(r.get(VALIDATION), r.get(f"{VALIDATION}_lo"), r.get(f"{VALIDATION}_hi")) for _, r in front.iterrows()]
        for t in targets:
            table[f"{t} validated"] = [_pct(r.get(f"{VALIDATION}_{t}")) for _, r in front.iterrows()]
        if "mre_pool_lo" in front.columns:
            # The range the search's own score predicts for the validated error (mre_pool_lo/_hi).
            table["pool score [predicted]"] = [_pct_ci(r.get("mre"), r.get("mre_pool_lo"), r.get("mre_pool_hi")) for _, r in front.iterrows()]
        else:
            table["pool score"] = [_pct(v) for v in front["mre"]]
    else:
        table["MRE (pool score)"] = [_pct(v) for v in front["mre"]]
        for t in targets:
            table[f"{t}"] = [_pct(r.get(f"mre_{t}")) for _, r in front.iterrows()]
    table["sensors"] = [str(d) for d in front["description"]]
    return _md_table(pd.DataFrame(table))


def _budget_section(front: pd.DataFrame, targets: Sequence[str], error: str) -> list[str]:
    validated = error == VALIDATION
    levels = budget_levels(front["cost"].tolist())
    bands = best_per_budget(front, levels, error=error) if levels else pd.DataFrame()
    if bands.empty:
        return ["No front set has a defined error.", ""]
    label = "validated MRE [95 %]" if validated else "MRE (pool score)"
    table = pd.DataFrame(
        {
            "budget ≤": [_eur(v) for v in bands["budget"]],
            "best set": list(bands["short_name"]),
            "cost": [_eur(v) for v in bands["cost"]],
            label: [_pct_ci(r.get(error), r.get(f"{error}_lo"), r.get(f"{error}_hi")) for _, r in bands.iterrows()],
            **{
                t: [_pct(r.get(f"{VALIDATION}_{t}" if validated else f"mre_{t}")) for _, r in bands.iterrows()]
                for t in targets
            },
        }
    )
    lines = [_md_table(table)]
    advice = []
    for _, b in bands.iterrows():
        cheaper = cheaper_within_interval(front, b, error=error)
        if cheaper is not None:
            advice.append(
                f"- Budget ≤ {_eur(b['budget'])}: {cheaper['short_name']} and {b['short_name']} are within each other's intervals: "
                f"{cheaper['short_name']} is cheaper ({_eur(cheaper['cost'])} against {_eur(b['cost'])}) and is the recommendation."
            )
    if advice:
        lines += ["Where the intervals overlap, the validation block cannot tell the sets apart; take the cheaper:", "", *advice, ""]
    elif validated:
        lines += ["Each best set's interval is clear of every cheaper set's.", ""]
    return lines


def _baselines_section(baselines: pd.DataFrame, front: pd.DataFrame, targets: Sequence[str], error: str) -> list[str]:
    if baselines.empty:
        return ["No baselines were named.", ""]
    validated = error == VALIDATION and has_validation(baselines)
    rows = []
    for _, b in baselines.iterrows():
        if b.get("on_front"):
            verdict = f"on the front as {b.get('on_front_as') or 'a front set'}"
        elif b.get("dominated_by_front"):
            name = b.get("dominated_by_name") or "a front set"
            err = b.get("dominated_by_mre_validation") if validated else b.get("dominated_by_mre")
            clearly = b.get("dominated_clearly")
            qual = ""
            if validated:
                qual = " (clearly: intervals apart)" if clearly is True or clearly == True else " (intervals overlap: cheaper for the same accuracy)"  # noqa: E712
            verdict = f"beaten by {name} ({_eur(b.get('dominated_by_cost'))}, {_pct(err)}){qual}"
        elif front.empty:
            verdict = "no front to compare with"
        else:
            verdict = "not beaten by the front"
        row = {"baseline": b["name"], "cost": _eur(b["cost"])}
        if validated:
            row["validated MRE [95 %]"] = _pct_ci(b.get(VALIDATION), b.get(f"{VALIDATION}_lo"), b.get(f"{VALIDATION}_hi"))
            row["pool score"] = _pct(b.get("mre"))
        else:
            row["MRE (pool score)"] = _pct(b.get("mre"))
        row["verdict"] = verdict
        row["sensors"] = b["description"]
        rows.append(row)
    lines = [_md_table(pd.DataFrame(rows))]
    if any(str(c).startswith("paper_mre_") for c in baselines.columns):
        parts = []
        for _, b in baselines.iterrows():
            vals = [(t, _num(b.get(f"paper_mre_{t}_pct"))) for t in targets if f"paper_mre_{t}_pct" in baselines.columns]
            if any(math.isfinite(v) for _, v in vals):
                parts.append(f"{b['name']}: " + " / ".join(f"{t} {v:.2f} %" for t, v in vals))
        if parts:
            lines += [f"The paper reports (Table 5, FE data, one split): {', '.join(parts)}.", ""]
    return lines


def _tolerance_text(name: str, a: Any, b: Any) -> str:
    """``contact_length_m ±5 %``, ``outer_radius_m −1…0 %`` or ``x sd 3 %``."""
    if a == "sd":
        return f"{name} sd {100 * float(b):g} %"
    lo, hi = 100 * float(a), 100 * float(b)
    return f"{name} ±{hi:g} %" if math.isclose(-lo, hi) else f"{name} {lo:+g}…{hi:+g} %"


def _lost_text(v: Any) -> str:
    """A one-lost error: ``inf`` means losing the sensor leaves no estimate."""
    x = _num(v)
    if x == math.inf:
        return "no estimate"
    return _pct(x)


def robustness_section(front: pd.DataFrame, baselines: pd.DataFrame, facts: Mapping[str, Any] | None) -> list[str]:
    """``## On the road``: update rate, one sensor lost, another tire of the line (``placement.robustness``)."""
    if not facts:
        return []
    speed = _num(facts.get("speed_kmh"))
    lines = [
        "## On the road: a lost sensor, the update rate, another tire of the line",
        "",
        f"- **Update rate** `update_hz` at {speed:g} km/h: an estimate needs a fresh contact passage of every placement the "
        "estimator uses; `count` sensors around the circumference pass `count` times per revolution, so the rate is the least "
        f"count over the used placements × V / (2π · {NOMINAL_ROLLING_RADIUS_M:.4f} m) (nominal rolling radius)"
        + (f", divided by the {int(facts['n_revolutions'])} revolutions averaged into each curve." if int(facts.get("n_revolutions") or 1) > 1 else "."),
        "- **One sensor lost** `mre_one_lost` (worst case over the lost sensor) and `mre_one_lost_mean`: each sensor is lost in "
        "turn and a fallback estimator is trained on the rest (refit on the pool, validated on the block); two sensors at one "
        "position lose one of them. *no estimate*: a set of one sensor has no redundancy (or a loss leaves a force without a usable feature).",
    ]
    why = str(facts.get("transfer") or "")
    if why:
        lines.append(f"- **Another tire of the line**: not computed: {why}.")
    elif facts.get("line"):
        spread = facts.get("spread") or {}
        parts = ", ".join(_tolerance_text(k, a, b) for k, (a, b) in spread.items())
        wide = facts["line"]
        lines.append(
            f"- **Tires from twice the spread** `mre_transfer` (mean over {facts.get('variants')} draws) and `mre_transfer_worst`: a stress "
            f"test beyond the training line: the validation conditions simulated again, each on a fresh tire drawn from {_num(wide['factor']):g}× "
            f"the training tolerances ({parts}; leak {_num(wide['leak'][0]):+.0%}..{_num(wide['leak'][1]):+.0%}; wear and temperature as trained), "
            "every disturbance on, same sensor noise, scored with the estimator trained across the line. A wider line is harder for any "
            "estimator, so the reference is `mre_transfer_matched` [95 %]: the same set selected, trained and validated on the whole design "
            "simulated again on tires of that wider line. *keeps*: the mean stress-test error is inside that interval (training on the "
            "narrower line costs nothing measurable); *line-fit*: it is not (the set was fitting the training line's own tires)."
        )
    else:
        spread = facts.get("spread") or {}
        parts = ", ".join(_tolerance_text(k, a, b) for k, (a, b) in spread.items())
        lines.append(
            f"- **Another tire of the line** `mre_transfer` (mean over {facts.get('variants')} tire variants) and "
            f"`mre_transfer_worst`: the validation conditions simulated on tires drawn from the tolerances ({parts}), same sensor "
            "noise, scored with the estimator trained on the nominal tire. *keeps*: the mean transfer error stays inside the "
            "set's validated 95 % interval; *nominal-fit*: it does not (the set was fitting the nominal tire)."
        )
    limits = []
    if facts.get("max_mre_one_lost") is not None:
        limits.append(f"`mre_one_lost` ≤ {_num(facts['max_mre_one_lost']):g} % (on the fallbacks' pool score)")
    if facts.get("min_update_hz") is not None:
        limits.append(f"`update_hz` ≥ {_num(facts['min_update_hz']):g} Hz")
    if limits:
        lines.append("- The search required " + " and ".join(limits) + ".")
    lines.append("")
    rows = []
    for label, frame, name_col in (("front", front, "short_name"), ("baseline", baselines, "name")):
        if frame is None or frame.empty or "update_hz" not in frame.columns:
            continue
        for _, r in frame.iterrows():
            row = {
                "set": r.get(name_col, ""),
                "cost": _eur(r.get("cost")),
                "validated MRE": _pct(r.get(VALIDATION)),
                "update": "–" if not math.isfinite(_num(r.get("update_hz"))) else f"{_num(r.get('update_hz')):.1f} Hz",
                "one lost (worst)": _lost_text(r.get("mre_one_lost")),
                "worst loss": r.get("lost_worst", ""),
                "one lost (mean)": _lost_text(r.get("mre_one_lost_mean")),
            }
            if not why:
                other = "twice the spread (mean / worst)" if facts.get("line") else "other tire (mean / worst)"
                row[other] = f"{_pct(r.get('mre_transfer'))} / {_pct(r.get('mre_transfer_worst'))}"
                if facts.get("line"):
                    row["trained on those tires [95 %]"] = _pct_ci(r.get("mre_transfer_matched"), r.get("mre_transfer_matched_lo"), r.get("mre_transfer_matched_hi"))
                row["verdict"] = r.get("transfer_verdict", "")
            rows.append(row)
    if rows:
        lines.append(_md_table(pd.DataFrame(rows)))
    if not why and not front.empty and "transfer_verdict" in front.columns:
        keeps = [str(n) for n, v in zip(front["short_name"], front["transfer_verdict"]) if v == "keeps"]
        fits = [str(n) for n, v in zip(front["short_name"], front["transfer_verdict"]) if v in ("nominal-fit", "line-fit")]
        # A line study's verdict is on twice its spread: line-fit there means fitted to the line's own tires.
        misfit = "fitting the training line's own tires" if facts.get("line") else "fitting the nominal tire"
        kept = "Front sets that lose nothing measurable on tires of twice the spread" if facts.get("line") else "Front sets that keep their accuracy on the other tires"
        lines += [
            f"{kept}: {', '.join(keeps) or 'none'}; "
            f"{misfit}: {', '.join(fits) or 'none'}.",
            "",
        ]
    return lines


def power_levels(max_power_uW: float | None, harvest_uW: Mapping[float, float]) -> list[float]:
    """The power levels of the "within X µW" table: the study's limit, else the harvester curve's points (µW)."""
    if max_power_uW is not None:
        return [float(max_power_uW)]
    return sorted({float(p) for p in harvest_uW.values() if float(p) > 0})


def _speed_for(power: float, harvest_uW: Mapping[float, float]) -> str:
    """``"at 60 km/h"`` for a harvester point at that power, else ``""``."""
    at = [float(v) for v, p in harvest_uW.items() if float(p) == power]
    return f" (the harvester at {at[0]:g} km/h)" if at else ""


def _self_powered_text(name: str, row: Mapping[str, Any], harvest_uW: Mapping[float, float]) -> str:
    power, speed = _num(row.get("power_uW")), _num(row.get("harvest_speed_kmh"))
    if not math.isfinite(power):
        return f"- {name}: power unknown."
    if power <= 0 or speed == 0:
        return f"- {name} draws nothing from the harvester."
    if math.isfinite(speed):
        return f"- {name} runs on the harvester from {speed:.0f} km/h ({power:.4g} µW); below that it needs a battery."
    top_v, top_p = max((float(v), float(p)) for v, p in harvest_uW.items())
    return f"- {name} never runs on the harvester: it draws {power:.4g} µW, above the harvester's {top_p:g} µW at {top_v:g} km/h."


def power_section(front: pd.DataFrame, error: str, facts: Mapping[str, Any] | None) -> list[str]:
    """``## Power and the harvester``: best set per budget within power levels; the speed each front set is self-powered from."""
    if not facts or front.empty or "power_uW" not in front.columns:
        return []
    harvest = {float(k): float(v) for k, v in (facts.get("harvest_uW") or {}).items()}
    limit = facts.get("max_power_uW")
    lines = [
        "## Power and the harvester",
        "",
        "`power_uW`: the sensors' mean power over a revolution (the microcontroller and the radio are not counted; "
        f"`radio_kbps` is the `{facts.get('radio_mode', 'features')}` payload). "
        + (f"The search kept every set within {_num(limit):g} µW." if limit is not None else "The search had no power limit."),
        "",
    ]
    power = pd.to_numeric(front["power_uW"], errors="coerce")
    rows = []
    for level in power_levels(limit, harvest):
        within = front[power <= level]
        levels = budget_levels(within["cost"].tolist()) if len(within) else []
        bands = best_per_budget(within, levels, error=error) if levels else pd.DataFrame()
        if bands.empty:
            rows.append({"within": f"{level:g} µW{_speed_for(level, harvest)}", "budget ≤": "–", "best set": "none", "cost": "–", "power": "–", "MRE [95 %]": "–"})
        for _, b in bands.iterrows():
            rows.append(
                {
                    "within": f"{level:g} µW{_speed_for(level, harvest)}",
                    "budget ≤": _eur(b["budget"]),
                    "best set": b["short_name"],
                    "cost": _eur(b["cost"]),
                    "power": f"{_num(b['power_uW']):.4g} µW",
                    "MRE [95 %]": _pct_ci(b.get(error), b.get(f"{error}_lo"), b.get(f"{error}_hi")),
                }
            )
    lines += [_md_table(pd.DataFrame(rows))]
    lines += [_self_powered_text(str(r["short_name"]), r, harvest) for _, r in front.iterrows()]
    return lines + [""]


def _steps_section(front: pd.DataFrame, error: str) -> list[str]:
    steps = improvement_steps(front, error=error)
    if steps.empty:
        names = list(front["short_name"])
        return [f"The front has a single set ({names[0]}): there is no next step to buy." if len(names) == 1 else "No step lowers the error.", ""]
    best = steps.sort_values("pp_per_100_eur", ascending=False).iloc[0]
    last = steps.iloc[-1]
    kind = "validated MRE" if error == VALIDATION else "MRE (pool score)"
    lines = [
        f"Best value: {best['from_name']} → {best['to_name']} ({_eur(best['from_cost'])} → {_eur(best['to_cost'])}) lowers the {kind} "
        f"from {_pct(best['from_mre'])} to {_pct(best['to_mre'])} ({best['pp_per_100_eur']:.2f} points per 100 €). "
        f"The last step ({last['from_name']} → {last['to_name']}, {_eur(last['from_cost'])} → {_eur(last['to_cost'])}) buys "
        f"{last['gain_pp']:.2f} points" + (", within the intervals (may be noise)." if last["within_interval"] else "."),
        "",
    ]
    shown = steps.head(8)
    table = {
        "step": [f"{a} → {b}" for a, b in zip(shown["from_name"], shown["to_name"])],
        "cost": [f"{_eur(a)} → {_eur(b)}" for a, b in zip(shown["from_cost"], shown["to_cost"])],
        kind: [f"{_pct(a)} → {_pct(b)}" for a, b in zip(shown["from_mre"], shown["to_mre"])],
        "points per 100 €": [f"{v:.2f}" for v in shown["pp_per_100_eur"]],
    }
    if error == VALIDATION:
        table["real?"] = ["within intervals: may be noise" if w else "yes: intervals apart" for w in shown["within_interval"]]
    lines += [_md_table(pd.DataFrame(table))]
    return lines


def _diagnostics(trials: pd.DataFrame, front: pd.DataFrame, facts: Mapping[str, Any]) -> list[str]:
    """Every count the run produced, said in words with whether it matters."""
    n = len(trials)
    reason = trials["reason"].fillna("").astype(str) if "reason" in trials.columns else pd.Series("", index=trials.index)
    is_lost = reason.str.startswith("lost")
    n_lost = int(is_lost.sum())
    failed = int(((trials["state"] == "FAIL") & ~is_lost).sum()) if "state" in trials.columns else 0
    dup = int(trials["duplicate_of"].notna().sum()) if "duplicate_of" in trials.columns else 0
    unique = trials[trials["duplicate_of"].isna() & (trials["config_key"].astype(str) != "")] if "duplicate_of" in trials.columns else trials
    n_sets = len(unique)
    feasible = trials["feasible"].astype(bool) if "feasible" in trials.columns else pd.Series(True, index=trials.index)
    infeasible = int(((trials["state"] == "COMPLETE") & ~feasible).sum()) if "state" in trials.columns else 0
    fallback_cols = [c for c in trials.columns if c.startswith("fallback_")]
    n_fallback = int(unique[fallback_cols].fillna(False).astype(bool).any(axis=1).sum()) if fallback_cols else 0
    warn = {c.removeprefix("warnings_"): pd.to_numeric(unique[c], errors="coerce").fillna(0) for c in trials.columns if c.startswith("warnings_")}

    def sets_with(name: str) -> int:
        return int((warn[name] > 0).sum()) if name in warn else 0

    def total(name: str) -> float:
        return float(warn[name].sum()) if name in warn else 0.0

    budget = facts.get("budget")
    lines = [
        "## Diagnostics",
        "",
        "What each count means and whether it matters for the numbers above.",
        "",
        f"- **Trials**: {_count(n)} ({_count(facts.get('n_new', n))} new in this run, sampler {facts.get('sampler', '–')}); "
        f"{_count(dup)} repeated a set already evaluated and were answered from the cache; {_count(n_sets)} distinct sets evaluated.",
        f"- **Undefined errors**: {_n(failed, 'trial')} had no usable feature for a target (or no sensor) and count as failed; "
        "the search learns to avoid them. Harmless unless most trials fail.",
        *(
            [f"- **Lost trials**: {_n(n_lost, 'trial')} stopped unfinished (a worker killed, the run interrupted, a storage fault); "
             "each was failed and its parameters run again, so they use no budget and no set is missing."]
            if n_lost
            else []
        ),
        f"- **Constraints**: {_n(infeasible, 'completed trial')} broke a constraint"
        + (f" (budget {_eur(budget)})" if budget else "")
        + "; they are drawn as crosses in pareto.png and never on the front.",
    ]
    fw = total("FeatureWarning")
    dropped = pd.to_numeric(unique.get("n_dropped_features", pd.Series(dtype=float)), errors="coerce")
    drop_text = f"; on average {_rate(float(dropped.sum()), int(dropped.notna().sum()))} candidate features per set were dropped for it" if dropped.notna().any() else ""
    lines.append(
        f"- **Features not found**: {_count(fw)} (curve, feature) cases over {_count(n_sets)} sets, about {_rate(fw, n_sets)} per set{drop_text}. "
        "A curve without enough significant extrema gives NaN for that feature; features with NaN are dropped before selection. "
        "The count also holds curves whose windows fell back to the rated contact length because the curve itself did not show "
        "the patch (estimated windows). Neither biases the error; they narrow the features available."
    )
    sw = total("SensitivityWarning")
    if sw:
        lines.append(
            f"- **Features without an MDRM index**: {_count(sw)} candidate features over {_count(n_sets)} sets (about {_rate(sw, n_sets)} per set, "
            "counted once per target) had a NaN sensitivity index, so the threshold could not pick them; they are used only when no "
            "feature of the set has an index. It can cost accuracy, it does not bias the error."
        )
    else:
        lines.append("- **Features without an MDRM index**: none; every candidate feature could be judged by its index.")
    threshold = facts.get("threshold")
    thr = f" {threshold:g}" if isinstance(threshold, (int, float)) else ""
    lines.append(
        f"- **Selection fallbacks**: in {_count(n_fallback)} of {_count(n_sets)} sets no feature reached the MDRM threshold{thr} for a target, "
        "so the best-ranked features were used instead. Their errors are measured like any other; the features were just not chosen by sensitivity."
    )
    mw = total("MeasurementWarning")
    front_keys = set(front["config_key"]) if len(front) and "config_key" in front.columns else set()
    clipping_front = 0
    if "MeasurementWarning" in warn and front_keys:
        clipping_front = int(((warn["MeasurementWarning"] > 0) & unique["config_key"].isin(front_keys)).sum())
    if not mw:
        lines.append("- **Sensor clipping**: none; no sensor reading clipped at its range.")
    else:
        lines.append(
            f"- **Sensor clipping**: {_count(mw)} readings clipped at a sensor's range or were sampled below its bandwidth, in "
            f"{_count(sets_with('MeasurementWarning'))} of {_count(n_sets)} sets ({_count(clipping_front)} on the front). "
            "Part of the sensor model: such a set is scored with the clipped curves, as in the car. It matters only for front sets that clip."
        )
    und = facts.get("sensitivity_undefined", 0)
    lines += [
        f"- **Undefined sensitivity indices**: {_count(und)} MDRM indices (map cells and per-feature indices) are NaN, where the mean "
        "response is near zero along a cut line and MDRM is not defined (grey cells in the heatmaps). No number is biased by it; "
        "those channels simply cannot be chosen by their index.",
        "",
    ]
    return lines


def summary_markdown(
    *,
    name: str,
    description: str,
    targets: Sequence[str],
    trials: pd.DataFrame,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame,
    facts: Mapping[str, Any],
    timings: Mapping[str, float],
    dashboard: str | None,
) -> str:
    """The text of ``summary.md``.

    Parameters
    ----------
    name, description : str
        Study name and its one-line description.
    targets : sequence of str
        Target forces (``Fx``, ``Fy``, …).
    trials, pareto, baselines : DataFrame
        The three tables; ``pareto`` and ``baselines`` with the validated
        columns (``mre_validation`` …, per cent) when the study validated.
    facts : mapping
        See the module docstring for every key (``data``, ``data_source``,
        ``validation``, ``windows``, ``sampler``, ``n_new``, ``budget``,
        ``max_mre``, ``sensitivity_undefined``, ``threshold``, ``storage``).
    timings : mapping
        Seconds per stage (``data``, ``sensitivity``, ``search``, ``reports``,
        ``total``).
    dashboard : str or None
        The optuna-dashboard command (None for an in-memory study).

    Returns
    -------
    str
        Markdown.
    """
    oracle = _is_oracle(facts)
    front = _with_names(pareto) if len(pareto) else pareto
    validated = len(front) > 0 and has_validation(front)
    error = VALIDATION if validated else "mre"
    title = f"# ORACLE study `{name}`: not a forecast for a car" if oracle else f"# Study `{name}`"
    lines = [title, ""]
    if facts.get("population"):
        # First thing a reader sees: which tires the numbers are for.
        lines += [f"**Population**: every number below is for {facts['population']}.", ""]
        if facts.get("across_line"):
            lines += ["The sensitivity indices (MDRM at the Gauss nodes) are computed on the nominal tire: they describe the line's mean tire.", ""]
    if oracle:
        lines += [
            "> **ORACLE**: the features of this run were cut with the simulator's true contact length, which no car knows. "
            "Its errors are a best case, not what a car would achieve.",
            "",
        ]
    if description:
        lines += [description.strip(), ""]
    lines += [*_source_lines(facts, validated), "", NOTATION, ""]
    lines += tire_lines(facts)

    lines += ["## The front: the best sets for their cost", ""]
    if front.empty:
        reasons = infeasibility_reasons(trials, budget=facts.get("budget"), max_mre=facts.get("max_mre"))
        lines += [
            "**The front is empty: no sensor set met the constraints**: " + "; ".join(reasons) + ".",
            "",
            "Relax the budget or the error ceiling in the study file, or widen the search space; pareto.png shows the infeasible trials.",
            "",
        ]
    else:
        lines += [
            f"{len(front)} sets, named P1… in cost order (the names are used below and in pareto.png); "
            f"`mre` is the mean over {', '.join(targets)}.",
            "",
            _front_table(front, targets, error),
            "## Best configuration per budget" + (" (validated)" if validated else " (pool score)"),
            "",
            *_budget_section(front, targets, error),
        ]
    lines += ["## Where the baselines stand" + (" (validated)" if validated else ""), ""]
    lines += _baselines_section(baselines, front, targets, VALIDATION if has_validation(baselines) else "mre")
    lines += robustness_section(front, baselines, facts.get("robustness"))
    lines += power_section(front, error, facts.get("energy"))
    lines += ["## What the next euro buys" + (" (validated)" if validated else ""), ""]
    lines += _steps_section(front, error) if len(front) else ["Nothing: the front is empty (see above).", ""]
    lines += [
        "## Runtime",
        "",
        "- " + ", ".join(f"{k} {v:.1f} s" for k, v in timings.items()) + ".",
        "",
        "## Files and dashboard",
        "",
        "trials.csv (every trial, pool scores), pareto.csv (the front), baselines.csv, sensitivity.csv, figures/*.png. "
        f"Study storage: `{facts.get('storage', '')}`.",
        "",
    ]
    if dashboard:
        lines += ["Open the study in the browser:", "", "```", dashboard, "```", ""]
    lines += _diagnostics(trials, front, facts)
    return "\n".join(lines)


def tire_lines(facts: Mapping[str, Any]) -> list[str]:
    """Which tires the validation block held out, and each front set's and baseline's error on each.

    Reads ``facts["validation"]["held_out_tires"]`` (``{tire: conditions}``) and
    ``facts["validation_tires"]`` (``validation_tires.csv``); nothing without them.
    """
    val = facts.get("validation")
    held = val.get("held_out_tires") if isinstance(val, Mapping) else None
    if not held:
        return []
    names = ", ".join(f"{t} ({n} conditions)" for t, n in held.items())
    lines = [
        "## Validated on tires the estimator never saw",
        "",
        f"The validation block holds out whole tires: validated on tires {names}, which the estimator never saw; "
        "the search pool's folds keep every tire whole too, so the search optimised what a new tire gets. "
        "`mre_validation` in the tables below is pooled over these conditions. Its interval covers which conditions "
        f"were drawn, not which tires: the tire-to-tire spread is seen only through the {len(held)} held-out tire(s) "
        "below. Per tire (validation_tires.csv, [lo–hi] a bootstrap interval over that tire's conditions):",
        "",
    ]
    table = facts.get("validation_tires")
    if isinstance(table, pd.DataFrame) and len(table):
        lines += ["| set | tire | mre % | [lo–hi] |", "|---|---|---|---|"]
        for row in table.itertuples(index=False):
            lines.append(f"| {row.set} | {row.tire} | {row.mre:.2f} | [{row.mre_lo:.2f}–{row.mre_hi:.2f}] |")
        lines.append("")
    return lines


def write_summary(path: str | os.PathLike, text: str) -> Path:
    """Write ``summary.md``."""
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path
