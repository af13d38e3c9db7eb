"""The study's CSV tables: trials, Pareto front, baselines.

One vocabulary for every table: the same quantity has the same column name in
``trials.csv``, ``pareto.csv`` and ``baselines.csv`` (``cost`` in euro, ``mre``
the mean over targets of ``mre_<F>``, in per cent like ``nrmse_<F>``;
``max_abs_error_<F>`` in N, …; ``feasible``, ``config_key``, ``description``).

``pareto.csv`` is exactly the non-dominated subset of the feasible, completed
rows of ``trials.csv`` under the study's objectives, one row per configuration
(the first trial that evaluated it), sorted by cost.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = [
    "METRIC_ORDER",
    "trial_row",
    "trials_frame",
    "non_dominated",
    "pareto_frame",
    "baselines_frame",
]

#: Per-target metrics in column order (each as ``<metric>_<F>``).
METRIC_ORDER: tuple[str, ...] = ("mre", "nrmse", "mae", "rmse", "max_abs_error", "r2", "n_excluded", "n_features")
# One placement of SensorSet.key: position:type:axes x count.
_KEY_PART = re.compile(r"^([a-z_]+):([a-z_]+):([123]+)x(\d+)$")
_WARNING_CLASSES = ("FeatureWarning", "SensitivityWarning", "MeasurementWarning")


def _f(value: Any) -> float:
    try:
        return float("nan") if value is None else float(value)
    except (TypeError, ValueError):
        return float("nan")


def trial_row(attrs: Mapping[str, Any], *, targets: Sequence[str]) -> dict[str, Any]:
    """One table row from a trial's user attributes (see ``placement.search``).

    Parameters
    ----------
    attrs : mapping
        ``config_key, description, cost, feasible`` and ``result`` (metrics,
        features, fallback, warnings, timings), as the objective stores them.
    targets : sequence of str
        The study's target forces, for the per-force columns.
    """
    result = attrs.get("result") or {}
    metrics = result.get("metrics") or {}
    features = result.get("features") or {}
    fallback = result.get("fallback") or {}
    warns = result.get("warnings") or {}
    timings = result.get("timings") or {}
    key = attrs.get("config_key", "")
    row: dict[str, Any] = {
        "cost": _f(attrs.get("cost")),
        "mre": _f(metrics.get("mre", attrs.get("mre"))),
    }
    for m in METRIC_ORDER:
        for f in targets:
            row[f"{m}_{f}"] = _f(metrics.get(f"{m}_{f}"))
    row["mre_pool_sd"] = _f(metrics.get("mre_pool_sd"))
    for suffix in ("", "_lo", "_hi"):
        row[f"mre_validation{suffix}"] = _f(metrics.get(f"mre_validation{suffix}"))
    for f in targets:
        for suffix in ("", "_lo", "_hi"):
            row[f"mre_validation_{f}{suffix}"] = _f(metrics.get(f"mre_validation_{f}{suffix}"))
    row["feasible"] = bool(attrs.get("feasible", False))
    row["config_key"] = key
    row["description"] = attrs.get("description", "")
    parts = [_KEY_PART.match(p) for p in str(key).split("|")]
    parts = [m for m in parts if m is not None]
    row["n_sensors"] = int(sum(int(m.group(4)) for m in parts))
    row["n_channels"] = int(sum(len(m.group(3)) for m in parts))
    for f in targets:
        row[f"fallback_{f}"] = bool(fallback.get(f, False)) if f in fallback else None
        row[f"features_{f}"] = " ".join(features.get(f, []))
    row["n_dropped_features"] = _f(metrics.get("n_dropped_features"))
    for w in _WARNING_CLASSES:
        row[f"warnings_{w}"] = int(warns.get(w, 0) or 0)
    row["eval_time_s"] = _f(timings.get("total"))
    row["reason"] = attrs.get("reason", "")
    return row


def trials_frame(trials: Iterable[Any], *, targets: Sequence[str]) -> pd.DataFrame:
    """``trials.csv``: one row per trial (optuna ``FrozenTrial``), in trial order.

    Columns: ``number, state`` then :func:`trial_row`'s columns, then
    ``duplicate_of`` (the trial that first evaluated the same configuration, or
    empty), ``enqueued_as`` (baseline / sparse-layout name), ``duration_s``.
    Trials that never evaluated a configuration (interrupted, still running)
    keep their row with empty metrics; enqueued trials not yet run are left out.
    """
    rows = []
    for t in sorted(trials, key=lambda t: t.number):
        if t.state.name == "WAITING":  # enqueued but not run yet (the budget ran out first)
            continue
        row: dict[str, Any] = {"number": int(t.number), "state": t.state.name}
        row.update(trial_row(t.user_attrs, targets=targets))
        dup = t.user_attrs.get("duplicate_of")
        row["duplicate_of"] = pd.NA if dup is None else int(dup)
        row["enqueued_as"] = t.user_attrs.get("enqueued_as", "")
        row["duration_s"] = t.duration.total_seconds() if t.duration is not None else float("nan")
        if row["state"] != "COMPLETE":
            row["feasible"] = False
        rows.append(row)
    frame = pd.DataFrame(rows)
    if frame.empty:
        frame = pd.DataFrame(columns=["number", "state", *trial_row({}, targets=targets), "duplicate_of", "enqueued_as", "duration_s"])
    frame["duplicate_of"] = frame["duplicate_of"].astype("Int64")
    return frame


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows no other row dominates (all objectives minimised).

    Row ``j`` dominates row ``i`` when it is no worse in every objective and
    strictly better in one.  Identical rows do not dominate each other, so both
    stay.

    Parameters
    ----------
    points : ndarray, shape (n, m)
        Finite objective values.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f"points: expected shape (n, m), got {p.shape}")
    n = len(p)
    if n == 0:
        return np.zeros(0, dtype=bool)
    if p.shape[1] == 2:
        # O(n log n) sweep: sort by the first objective, then the second; a point is
        # dominated iff an earlier point (cost ≤) has a strictly smaller second
        # value, or an equal second value with a strictly smaller first value.
        order = np.lexsort((p[:, 1], p[:, 0]))
        keep = np.zeros(n, dtype=bool)
        best = math.inf
        best_first = math.inf
        for i in order:
            c, e = p[i]
            if e < best:
                keep[i] = True
                best, best_first = e, c
            elif e == best and c == best_first:
                keep[i] = True
        return keep
    le = (p[None, :, :] <= p[:, None, :]).all(axis=2)
    lt = (p[None, :, :] < p[:, None, :]).any(axis=2)
    return ~(le & lt).any(axis=1)


def pareto_frame(trials: pd.DataFrame, *, objectives: Sequence[str]) -> pd.DataFrame:
    """``pareto.csv``: the non-dominated feasible configurations, sorted by cost.

    Parameters
    ----------
    trials : DataFrame
        :func:`trials_frame`'s table.
    objectives : sequence of str
        Column names of the study's objectives (``["cost", "mre"]`` by default).

    Returns
    -------
    DataFrame
        The same columns as ``trials`` (without ``state``, ``duplicate_of``,
        ``duration_s``), one row per configuration, sorted by cost then error,
        with the first column ``rank`` (1 = cheapest).
    """
    ok = trials[(trials["state"] == "COMPLETE") & trials["feasible"].astype(bool)]
    ok = ok[np.isfinite(ok[list(objectives)].to_numpy(dtype=float)).all(axis=1)]
    ok = ok.sort_values("number").drop_duplicates("config_key", keep="first")
    mask = non_dominated(ok[list(objectives)].to_numpy(dtype=float))
    front = ok[mask].sort_values(list(objectives) + ["number"], kind="stable").reset_index(drop=True)
    front = front.drop(columns=[c for c in ("state", "duplicate_of", "duration_s") if c in front.columns])
    front.insert(0, "rank", np.arange(1, len(front) + 1))
    return front


def _dominates(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a <= b) and np.any(a < b))


def baselines_frame(
    rows: Mapping[str, Mapping[str, Any]],
    pareto: pd.DataFrame,
    *,
    objectives: Sequence[str],
    reference: Mapping[str, Mapping[str, float]] | None = None,
) -> pd.DataFrame:
    """``baselines.csv``: each named baseline, its metrics, and whether the front dominates it.

    Parameters
    ----------
    rows : mapping name → row
        :func:`trial_row` of each baseline (plus ``number``, the trial that
        evaluated it, or missing when it was evaluated outside the search).
    pareto : DataFrame
        :func:`pareto_frame`'s table.
    objectives : sequence of str
    reference : mapping name → {column: value}, optional
        Published values to show beside the measured ones (e.g. the paper's
        Table 5 as ``paper_mre_Fx_pct``).

    Returns
    -------
    DataFrame
        ``name, description, cost, mre, …, feasible, config_key, number,
        on_front, dominated_by_front, dominated_by, dominated_by_key,
        dominated_by_cost, dominated_by_mre`` (+ reference columns).  The
        dominating configuration shown is the most accurate one on the front
        that dominates the baseline (its error under the study's first error
        objective).
    """
    out = []
    front = pareto[list(objectives)].to_numpy(dtype=float) if len(pareto) else np.empty((0, len(objectives)))
    for name, row in rows.items():
        r: dict[str, Any] = {"name": name, **row}
        point = np.array([_f(row.get(o)) for o in objectives])
        r["on_front"] = bool(len(pareto)) and row.get("config_key") in set(pareto["config_key"])
        dominating = [i for i in range(len(front)) if np.isfinite(point).all() and _dominates(front[i], point)]
        if not np.isfinite(point).all():
            # An undefined error is dominated by any defined one at no higher cost.
            dominating = [i for i in range(len(front)) if front[i][0] <= point[0] or not math.isfinite(point[0])]
        r["dominated_by_front"] = bool(dominating)
        if dominating:
            best = min(dominating, key=lambda i: (front[i][1], front[i][0]))
            hit = pareto.iloc[best]
            r["dominated_by"] = hit["description"]
            r["dominated_by_key"] = hit["config_key"]
            r["dominated_by_cost"] = float(hit["cost"])
            r["dominated_by_mre"] = float(hit["mre"])
        else:
            r.update({"dominated_by": "", "dominated_by_key": "", "dominated_by_cost": float("nan"), "dominated_by_mre": float("nan")})
        for k, v in (reference or {}).get(name, {}).items():
            r[k] = v
        out.append(r)
    frame = pd.DataFrame(out)
    if "number" in frame.columns:
        frame["number"] = frame["number"].astype("Int64")
    return frame
