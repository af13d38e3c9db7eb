"""The study's CSV tables: trials, Pareto front, baselines.

One vocabulary for every table: the same quantity has the same column name in
``trials.csv``, ``pareto.csv`` and ``baselines.csv`` (``cost`` in euro, ``mre``
the mean over targets of ``mre_<F>``, in per cent like ``nrmse_<F>``;
``max_abs_error_<F>`` in N, …; ``feasible``, ``config_key``, ``description``).

``pareto.csv`` is exactly the non-dominated subset of the feasible, completed
rows of ``trials.csv`` under the study's objectives, one row per configuration
(the first trial that evaluated it), sorted by cost, with a short name
``P1, P2, …`` in cost order that the summary and ``pareto.png`` use.

Validated errors
    When the study keeps a validation block, the front and the baselines carry
    ``mre_validation`` (with ``mre_validation_lo`` / ``_hi``, a 95 % bootstrap
    interval over validation conditions) and ``mre_validation_<F>`` (+ ``_lo`` /
    ``_hi``), all in per cent: each set refit on the whole search pool and scored
    once on conditions the search never saw.  ``mre`` is then the *pool score*
    (the search's own objective), ``mre_pool_lo`` / ``_hi`` the range its
    validated error is predicted in (a predictive bootstrap of the pool's
    out-of-fold errors for a block of the validation block's size) and
    ``mre_pool_sd`` the spread of its fold means.

Column order (:func:`order_columns`)
    identifiers, cost, validated errors, pool score, per-force metrics, the set's
    description, diagnostics, then the long feature lists (``features_<F>``) last,
    so that a row reads by eye up to its description.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from ..columns import ENERGY_COLUMNS, ROBUSTNESS_COLUMNS, SEARCH_VALUES, WARNING_CLASSES
from ..errors import ConfigError
from ..pareto import non_dominated_mask
from ..sensors import SensorSet
from ..storage import retried_numbers

__all__ = [
    "METRIC_ORDER",
    "VALIDATION",
    "has_validation",
    "validated_column",
    "objective_column",
    "short_names",
    "order_columns",
    "features_frame",
    "mark_dominance",
    "remark_dominance",
    "trial_row",
    "trials_frame",
    "non_dominated",
    "pareto_frame",
    "baselines_frame",
]

#: Per-target metrics in column order (each as ``<metric>_<F>``).
METRIC_ORDER: tuple[str, ...] = ("mre", "nrmse", "mae", "rmse", "max_abs_error", "r2", "n_excluded", "n_features")

#: The combined validated error column (per cent); its interval is ``<VALIDATION>_lo`` / ``_hi``.
VALIDATION = "mre_validation"
# Leading identifier columns, in this order, whichever a table has.
_ID_COLUMNS = ("rank", "short_name", "name", "number", "state")
# Columns that describe the set in words or keys: right after the numbers a manager reads.
_SET_COLUMNS = ("description", "n_sensors", "n_channels", "feasible", "config_key")
# Robustness numbers (placement.robustness), right after the validated errors they qualify.
_ROBUSTNESS_COLUMNS = (*ROBUSTNESS_COLUMNS, "mre_one_lost_pool")
# Baseline verdict and reference columns (baselines.csv), after the set.
_VERDICT_PREFIXES = ("on_front", "dominated_", "paper_")


def has_validation(frame: pd.DataFrame) -> bool:
    """True when ``frame`` carries at least one finite validated error (``mre_validation``)."""
    return VALIDATION in frame.columns and bool(np.isfinite(pd.to_numeric(frame[VALIDATION], errors="coerce")).any())


def objective_column(objective: str) -> str:
    """The column holding an objective's search value: the pool score.

    ``mre_one_lost`` is searched on its fallbacks' pool score ``mre_one_lost_pool``
    (``placement.robustness.SEARCH_VALUES``); every other objective is its own column.
    """
    return SEARCH_VALUES.get(objective, objective)


def validated_column(objective: str) -> str:
    """The validated counterpart of an error objective: ``mre`` → ``mre_validation``, ``mre_Fx`` → ``mre_validation_Fx``.

    Objectives that are not errors (``cost``) are returned unchanged, and so is
    ``mre_one_lost``, which is the validated one-lost error (its pool score is
    :func:`objective_column`).
    """
    if objective in SEARCH_VALUES:
        return objective
    if objective == "mre":
        return VALIDATION
    if objective.startswith("mre_"):
        return f"{VALIDATION}_{objective.removeprefix('mre_')}"
    return objective


def short_names(pareto: pd.DataFrame) -> list[str]:
    """Short names of the front's rows: ``P1, P2, …`` in cost order (then error, then trial).

    Uses the ``short_name`` column when the table has one (``pareto_frame`` adds
    it), so a table re-sorted or merged later keeps its names.

    Returns
    -------
    list of str
        One name per row of ``pareto``, in row order.
    """
    if "short_name" in pareto.columns and pareto["short_name"].notna().all():
        return [str(v) for v in pareto["short_name"]]
    keys = [c for c in ("cost", "mre", "number") if c in pareto.columns]
    order = pareto.reset_index(drop=True).sort_values(keys, kind="stable").index if keys else range(len(pareto))
    names = [""] * len(pareto)
    for i, row in enumerate(order):
        names[row] = f"P{i + 1}"
    return names


def order_columns(frame: pd.DataFrame, *, targets: Sequence[str] | None = None) -> pd.DataFrame:
    """The same table with its columns in reading order.

    Order: identifiers (``rank, short_name, name, number, state``), ``cost``,
    validated errors (``mre_validation`` and its interval, then per force),
    the pool score (``mre``, ``mre_pool_lo``/``_hi``, ``mre_pool_sd``), per-force metrics in
    :data:`METRIC_ORDER`, the set (``description … config_key``), baseline
    verdicts and references, diagnostics (fallbacks, warnings, timings,
    ``reason`` …, any column not named here), and the long ``features_<F>`` lists last.

    Parameters
    ----------
    frame : DataFrame
    targets : sequence of str, optional
        Target forces, for the per-force order (default: read from the columns).

    Returns
    -------
    DataFrame
        A reordered copy; no column is added or dropped.
    """
    cols = list(frame.columns)
    if targets is None:
        found = [m.group(1) for c in cols if (m := re.fullmatch(r"mre_(?:validation_)?(F[a-z])", c))]
        targets = list(dict.fromkeys(found))
    validated = [VALIDATION, f"{VALIDATION}_lo", f"{VALIDATION}_hi"]
    for f in targets:
        validated += [f"{VALIDATION}_{f}", f"{VALIDATION}_{f}_lo", f"{VALIDATION}_{f}_hi"]
    metrics = [f"{m}_{f}" for m in METRIC_ORDER for f in targets]
    first = [*_ID_COLUMNS, "cost", *validated, *_ROBUSTNESS_COLUMNS, *ENERGY_COLUMNS, "mre", "mre_pool_lo", "mre_pool_hi", "mre_pool_sd", *metrics, *_SET_COLUMNS]
    head = [c for c in first if c in cols]
    verdicts = [c for c in cols if c not in head and c.startswith(_VERDICT_PREFIXES)]
    features = [c for c in cols if c.startswith("features_")]
    rest = [c for c in cols if c not in head and c not in verdicts and c not in features]
    return frame.loc[:, head + verdicts + rest + features]


def features_frame(frame: pd.DataFrame, *, targets: Sequence[str]) -> pd.DataFrame:
    """The selected features of each set as a long table (one row per set and target).

    An optional companion to ``pareto.csv`` / ``baselines.csv`` for who wants
    the feature lists apart from the numbers (``features.csv``).

    Parameters
    ----------
    frame : DataFrame
        ``pareto.csv`` or ``baselines.csv`` (``short_name`` or ``name``, ``config_key``,
        ``features_<F>``).
    targets : sequence of str

    Returns
    -------
    DataFrame
        ``set, config_key, target, n_features, features`` (space-separated names).
    """
    label = frame["short_name"] if "short_name" in frame.columns else frame["name"] if "name" in frame.columns else pd.Series(range(len(frame)), index=frame.index)
    rows = []
    for i, (_, r) in enumerate(frame.iterrows()):
        for f in targets:
            names = str(r.get(f"features_{f}", "") or "")
            names = "" if names == "nan" else names
            rows.append({"set": label.iloc[i], "config_key": r.get("config_key", ""), "target": f, "n_features": len(names.split()), "features": names})
    return pd.DataFrame(rows, columns=["set", "config_key", "target", "n_features", "features"])


def _f(value: Any) -> float:
    try:
        return float("nan") if value is None else float(value)
    except (TypeError, ValueError):
        return float("nan")


def _placements(key: Any) -> tuple[Any, ...]:
    """The placements of a ``config_key``; none for a trial without a set (``""``, ``empty``)."""
    if not key:
        return ()
    try:
        return SensorSet.from_key(str(key)).placements
    except ConfigError:  # not a set's key: a row without sensors rather than no report
        return ()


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
    for name in ("mre_pool_lo", "mre_pool_hi", "mre_pool_sd"):
        row[name] = _f(metrics.get(name))
    # Filled for every trial when the search computes them (placement.robustness), else NaN.
    for name in ("update_hz", "mre_one_lost", "mre_one_lost_mean", "mre_one_lost_pool"):
        row[name] = _f(metrics.get(name))
    for name in ENERGY_COLUMNS:  # placement.power.energy_metrics, for every evaluated trial
        row[name] = _f(metrics.get(name))
    if math.isnan(row["harvest_speed_kmh"]) and row["power_uW"] > 0:
        row["harvest_speed_kmh"] = math.inf  # stored as JSON null: no speed on the harvester's curve supplies it
    for suffix in ("", "_lo", "_hi"):
        row[f"mre_validation{suffix}"] = _f(metrics.get(f"mre_validation{suffix}"))
    for f in targets:
        for suffix in ("", "_lo", "_hi"):
            row[f"mre_validation_{f}{suffix}"] = _f(metrics.get(f"mre_validation_{f}{suffix}"))
    row["feasible"] = bool(attrs.get("feasible", False))
    row["config_key"] = key
    row["description"] = attrs.get("description", "")
    placements = _placements(key)
    row["n_sensors"] = int(sum(p.count for p in placements))
    row["n_channels"] = int(sum(len(p.axes) for p in placements))
    for f in targets:
        row[f"fallback_{f}"] = bool(fallback.get(f, False)) if f in fallback else None
        row[f"features_{f}"] = " ".join(features.get(f, []))
    row["n_dropped_features"] = _f(metrics.get("n_dropped_features"))
    for w in WARNING_CLASSES:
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
    A *lost* trial (its worker died, the run was interrupted or its storage
    failed during it; its parameters were enqueued again) is FAIL with an empty
    ``config_key`` and ``reason`` ``lost: …``, whatever it had written before,
    so that it counts neither as an evaluation nor as an undefined error.
    """
    trials = list(trials)
    lost = retried_numbers(trials)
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
        if t.number in lost and row["state"] == "FAIL":
            row["config_key"] = ""
            row["reason"] = "lost: its worker stopped during the trial; the parameters were retried"
        rows.append(row)
    frame = pd.DataFrame(rows)
    if frame.empty:
        frame = pd.DataFrame(columns=["number", "state", *trial_row({}, targets=targets), "duplicate_of", "enqueued_as", "duration_s"])
    frame["duplicate_of"] = frame["duplicate_of"].astype("Int64")
    return order_columns(frame, targets=targets)


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows no other row dominates (all objectives minimised), the reports' rule.

    Identical rows do not dominate each other, so both stay
    (:func:`placement.pareto.non_dominated_mask` with ``duplicates="all"``).

    Parameters
    ----------
    points : ndarray, shape (n, m)
        Finite objective values.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    return non_dominated_mask(points, duplicates="all")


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
        with the first columns ``rank`` (1 = cheapest) and ``short_name``
        (``P<rank>``), in :func:`order_columns` order.  Empty (with the
        columns) when no trial is feasible.
    """
    cols = [objective_column(o) for o in objectives]
    ok = trials[(trials["state"] == "COMPLETE") & trials["feasible"].astype(bool)]
    ok = ok[np.isfinite(ok[cols].to_numpy(dtype=float)).all(axis=1)]
    ok = ok.sort_values("number").drop_duplicates("config_key", keep="first")
    mask = non_dominated(ok[cols].to_numpy(dtype=float))
    front = ok[mask].sort_values(cols + ["number"], kind="stable").reset_index(drop=True)
    front = front.drop(columns=[c for c in ("state", "duplicate_of", "duration_s") if c in front.columns])
    front.insert(0, "rank", np.arange(1, len(front) + 1))
    front.insert(1, "short_name", [f"P{i}" for i in front["rank"]])
    return order_columns(front)


def _dominates(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a <= b) and np.any(a < b))


def _column(frame: pd.DataFrame | Mapping[str, Any], name: str) -> np.ndarray:
    if isinstance(frame, pd.DataFrame):
        if name not in frame.columns:
            return np.full(len(frame), np.nan)
        return pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
    return np.array([_f(frame.get(name))])


def mark_dominance(baselines: pd.DataFrame, pareto: pd.DataFrame, *, objectives: Sequence[str]) -> pd.DataFrame:
    """Decide, for each baseline, whether a front set beats it; returns a copy with the verdict columns.

    The rule
        With validated errors on both tables (:func:`has_validation`), the
        comparison uses them: each error objective ``o`` is read as its
        validated column (:func:`validated_column`, e.g. ``mre`` →
        ``mre_validation``), ``cost`` as it is.  A front set *dominates* a
        baseline when it is no worse in every objective and strictly better in
        one (Pareto dominance, on validated errors).  The verdict is *clear*
        (``dominated_clearly``) when, in addition, the dominating set's upper
        interval bound (``mre_validation_hi``) lies below the baseline's lower
        bound (``mre_validation_lo``): the gain is larger than the validation
        noise.  Without validation, the pool score (the search's objective) is
        used and ``dominated_clearly`` is NA.  A baseline whose error is
        undefined is dominated by any defined set at no higher cost.  The set
        named is the most accurate dominating one (on the first error objective).

    Parameters
    ----------
    baselines : DataFrame
        One row per baseline with ``cost``, the error objectives (and the
        validated columns when present), ``config_key``.
    pareto : DataFrame
        :func:`pareto_frame`'s table (with the validated columns when present).
    objectives : sequence of str
        The study's objectives (``["cost", "mre"]`` by default).

    Returns
    -------
    DataFrame
        ``baselines`` plus ``on_front, on_front_as`` (the front's short name),
        ``dominated_by_front, dominated_clearly, dominated_by`` (description),
        ``dominated_by_name`` (short name), ``dominated_by_key, dominated_by_cost,
        dominated_by_mre`` (pool score), ``dominated_by_mre_validation``,
        ``dominance_basis`` ("validated" or "pool score").
    """
    validated = has_validation(pareto) and has_validation(baselines)
    cols = [validated_column(o) for o in objectives] if validated else [objective_column(o) for o in objectives]
    front = np.column_stack([_column(pareto, c) for c in cols]) if len(pareto) else np.empty((0, len(cols)))
    names = short_names(pareto) if len(pareto) else []
    keys = list(pareto["config_key"]) if len(pareto) else []
    out = baselines.copy()
    verdicts: list[dict[str, Any]] = []
    for _, row in baselines.iterrows():
        point = np.array([_f(row.get(c)) for c in cols])
        v: dict[str, Any] = {}
        key = row.get("config_key")
        v["on_front"] = bool(len(pareto)) and key in set(keys)
        v["on_front_as"] = names[keys.index(key)] if v["on_front"] else ""
        usable = np.isfinite(front).all(axis=1) if len(front) else np.zeros(0, dtype=bool)
        if np.isfinite(point).all():
            dominating = [i for i in range(len(front)) if usable[i] and _dominates(front[i], point)]
        else:
            # An undefined error is dominated by any defined one at no higher cost.
            dominating = [i for i in range(len(front)) if usable[i] and (front[i][0] <= point[0] or not math.isfinite(point[0]))]
        v["dominated_by_front"] = bool(dominating)
        v["dominance_basis"] = "validated" if validated else "pool score"
        if dominating:
            best = min(dominating, key=lambda i: (front[i][1], front[i][0]))
            hit = pareto.iloc[best]
            v["dominated_by"] = hit["description"]
            v["dominated_by_name"] = names[best]
            v["dominated_by_key"] = hit["config_key"]
            v["dominated_by_cost"] = float(hit["cost"])
            v["dominated_by_mre"] = _f(hit.get("mre"))
            v["dominated_by_mre_validation"] = _f(hit.get(VALIDATION))
            if validated:
                hi, lo = _f(hit.get(f"{VALIDATION}_hi")), _f(row.get(f"{VALIDATION}_lo"))
                v["dominated_clearly"] = bool(math.isfinite(hi) and (not math.isfinite(lo) or hi < lo))
            else:
                v["dominated_clearly"] = pd.NA
        else:
            v.update(
                {
                    "dominated_by": "",
                    "dominated_by_name": "",
                    "dominated_by_key": "",
                    "dominated_by_cost": float("nan"),
                    "dominated_by_mre": float("nan"),
                    "dominated_by_mre_validation": float("nan"),
                    "dominated_clearly": pd.NA if not validated else False,
                }
            )
        verdicts.append(v)
    for name in verdicts[0] if verdicts else ():
        out[name] = [v[name] for v in verdicts]
    if verdicts:
        out["dominated_clearly"] = out["dominated_clearly"].astype("boolean")
    return order_columns(out)


def remark_dominance(baselines: pd.DataFrame, pareto: pd.DataFrame, *, objectives: Sequence[str]) -> pd.DataFrame:
    """:func:`mark_dominance` again, its old verdict columns dropped first.

    For baselines whose compared columns changed after they were first marked (the
    robustness columns, :func:`placement.robustness.annotate_front_and_baselines`).
    An empty table is returned as it is.
    """
    if not len(baselines):
        return baselines
    keep = [c for c in baselines.columns if not c.startswith(("on_front", "dominated_", "dominance_"))]
    return mark_dominance(baselines.loc[:, keep], pareto, objectives=objectives)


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
        evaluated it, or missing when it was evaluated outside the search; plus
        the validated columns when the study validated).
    pareto : DataFrame
        :func:`pareto_frame`'s table.
    objectives : sequence of str
    reference : mapping name → {column: value}, optional
        Published values to show beside the measured ones (e.g. the paper's
        Table 5 as ``paper_mre_Fx_pct``).

    Returns
    -------
    DataFrame
        ``name``, the rows' columns, the verdict columns of
        :func:`mark_dominance` (whose docstring states the rule: validated
        errors when both tables carry them, else the pool score), and the
        reference columns; in :func:`order_columns` order.  When validation
        columns are added after this call, call :func:`mark_dominance` again.
    """
    out = []
    for name, row in rows.items():
        r: dict[str, Any] = {"name": name, **row}
        for k, v in (reference or {}).get(name, {}).items():
            r[k] = v
        out.append(r)
    frame = pd.DataFrame(out)
    if "number" in frame.columns:
        frame["number"] = frame["number"].astype("Int64")
    if frame.empty:
        return frame
    return mark_dominance(frame, pareto, objectives=objectives)
