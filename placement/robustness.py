"""Placements that survive the road: a lost sensor, the update rate, another tire of the line.

The Pareto front answers *what is the cheapest set that estimates the forces well on
the tire it was trained on*.  This module answers three further questions a buyer
asks, for every front set and baseline (and, where the study file asks for it, for
every trial of the search):

One sensor lost (:func:`one_lost`)
    Each sensor of the set is lost in turn and a *fallback estimator* is trained on
    the sensors that are left (the realistic recovery: the on-board unit carries one
    network per degraded configuration).  A placement of ``count`` sensors at one
    position loses one of them (``count`` → ``count − 1``: its features average one
    passage fewer); a placement of one sensor disappears.  The fallback set is
    evaluated like any set (:meth:`placement.evaluate.Evaluator.evaluate`: MDRM
    selection on what is left, refit on the pool, scored on the validation block),
    so ``mre_one_lost`` (worst case over the lost sensor) and ``mre_one_lost_mean``
    are *validated* errors, in %.  A set of one sensor has no redundancy: losing it
    leaves no estimate, and both are infinite; so is a loss after which a target
    has no usable feature.  The evaluator caches features and fits by their columns,
    so the fallbacks of one set are mostly fits another trial has already made.

    The search never sees the validation block (DESIGN.md), so the objective and
    the constraint ``search.max_mre_one_lost`` read the fallbacks' *pool score*
    ``mre_one_lost_pool`` (worst case, k-fold on the pool, like ``mre``), where "no
    estimate" counts as :data:`NO_ESTIMATE_MRE_PCT` (the error of estimating zero
    force) so that the sampler's crowding distances stay finite; the constraint
    reads it as infinite, so such a set is infeasible under any bound.

Update rate (:func:`update_hz`)
    One estimate needs a fresh passage through the contact patch of every placement
    the estimator uses (a placement whose features no target selected does not
    count).  ``count`` sensors evenly around the circumference pass the patch
    ``count`` times per revolution, so the set's rate is ``min(count) · V / (2π R)``
    over the used placements, with ``R`` the nominal rolling radius
    :data:`placement.names.NOMINAL_ROLLING_RADIUS_M` (0.3081 m) and ``V`` the stated
    speed (``search.update_speed_kmh``, 100 km/h: 14.4 revolutions per second).  The
    on-board unit is taken to keep the latest passage of each sensor (a running mean
    over the last ``count`` passages), so every passage of the slowest placement
    completes a new estimate; the rate neglects the computation time.

Another tire of the same line (:func:`transfer`)
    ``robustness.variants`` tires are drawn from tolerances on the embedded model's
    own parameters (``robustness.spread``: relative deviations of
    :class:`placement.tire.TireModel` fields, and ``pressure_MPa`` for an inflation
    drift of the operating conditions), from the study's ``tire_variants`` seed
    stream.  The validation block's conditions are simulated on each variant and
    measured with the same sensor model and the *same* noise realisation as the
    validation block (common random numbers: the variant differs from the validation
    block by its tire alone), the nominal liner radius being what the car knows.  The
    estimator trained on the nominal tire's pool predicts them: ``mre_transfer`` is
    the mean over variants of the combined MRE, ``mre_transfer_worst`` the worst
    variant (both %).  With zero spread both equal ``mre_validation`` exactly.  A
    dataset study has no model of its tire to vary: the columns stay NaN and the
    summary says why.

    That is the nominal study (``data.tires: nominal``).  A study across the line
    already validates on tires the pool never saw, so its transfer is a stress test
    beyond the line (:func:`line_variants`): each variant gives every validation
    condition a fresh tire drawn from :data:`TRANSFER_WIDENING` (2) times the training
    line's tolerances and leak (:func:`widened_line`), every disturbance on, simulated
    by :func:`placement.tire.simulate_line` at the stated conditions
    (:func:`line_variant_signals`), one child of the ``tire_variants`` stream per
    variant.  ``robustness.spread`` is not used there.

    A wider line is a harder population for any estimator, not only for one trained
    on the narrower line: with stiffnesses ±10 % the module cannot tell a stiffer tire
    under more load from a softer one under less.  So a line study's verdict compares
    the stress test with what an estimator trained on the stress test's own tires
    reaches (:func:`matched_reference`: the whole training design simulated again on
    tires of the widened line, from the ``stress_line`` seed stream, and the set
    selected, fitted and validated on it exactly as in the study):
    ``mre_transfer_matched`` with its interval.  ``keeps``: ``mre_transfer ≤
    mre_transfer_matched_hi``, the set loses nothing measurable by having been trained
    on the narrower line; ``line-fit``: it loses more, it was fitting the training
    line's own tires.  A nominal study keeps ``mre_transfer ≤ mre_validation_hi``:
    each of its variants is one whole tire, which an estimator trained on it learns
    nearly as well as the nominal one (README, "Training across the tire line").

    With ``n_revolutions`` passages averaged into each curve (``data.tires``) the
    rate of :func:`update_hz` is divided by ``n_revolutions``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from .columns import ROBUSTNESS_COLUMNS, SEARCH_VALUES
from .errors import ConfigError
from .fitting import available_cores, fork_map
from .names import NOMINAL_ROLLING_RADIUS_M
from .power import DEFAULT_HARVEST_UW, energy_metrics
from .seeds import study_seeds
from .sensors import Placement, SensorCatalog, SensorSet, default_catalog
from .tire.line import Disturbances, TireLine, line_draws, simulate_line
from .tire.variants import CONDITION_KEYS, DEFAULT_SPREAD, Tolerance, draw_variants, variant_model, variant_signals  # noqa: F401 - moved, re-exported

__all__ = [
    "NO_ESTIMATE_MRE_PCT",
    "SEARCH_VALUES",
    "DEFAULT_SPREAD",
    "Tolerance",
    "set_from_key",
    "one_lost_sets",
    "one_lost",
    "revolutions_per_s",
    "used_placements",
    "update_hz",
    "draw_variants",
    "variant_model",
    "variant_signals",
    "transfer",
    "TRANSFER_WIDENING",
    "LineVariant",
    "widened_line",
    "line_variants",
    "line_variant_signals",
    "stress_variant",
    "matched_reference",
    "SearchExtras",
    "annotate",
    "annotate_front_and_baselines",
    "ROBUSTNESS_COLUMNS",
]

#: Pool-score stand-in (%) for "no estimate" (the only sensor lost): the error of
#: estimating zero force.  Only the search sees it; the tables write ``inf``.
NO_ESTIMATE_MRE_PCT: float = 100.0
#: Metric set to 1.0 when a loss leaves no estimate: the constraint ``max_mre_one_lost`` is then infinite.
NO_ESTIMATE_FLAG = "one_lost_no_estimate"



# --------------------------------------------------------------------------- sets


def set_from_key(key: str) -> SensorSet:
    """The sensor set of a :attr:`SensorSet.key` (``position:type:axes x count|…``).

    Raises
    ------
    ConfigError
        A key that is not of that form.
    """
    try:
        return SensorSet.from_key(key)
    except ConfigError:
        raise ConfigError(f"robustness: {key!r} is not a sensor-set key such as 'crown:accelerometer:13x1'") from None


def _label(p: Placement) -> str:
    return f"{p.position} {p.sensor}" + (f" (1 of {p.count})" if p.count > 1 else "")


def one_lost_sets(sensor_set: SensorSet) -> list[tuple[str, SensorSet | None]]:
    """Each way of losing one sensor: ``(what was lost, the set left)``.

    A placement of ``count > 1`` keeps ``count − 1`` sensors; one of a single sensor
    disappears.  ``None`` where nothing is left.
    """
    out: list[tuple[str, SensorSet | None]] = []
    placements = list(sensor_set)
    for i, p in enumerate(placements):
        rest = placements[:i] + ([dataclasses.replace(p, count=p.count - 1)] if p.count > 1 else []) + placements[i + 1 :]
        out.append((_label(p), SensorSet(tuple(rest)) if rest else None))
    return out


def _or_inf(value: float) -> float:
    """An undefined error (a target without features) means no estimate: infinite."""
    return value if math.isfinite(value) else math.inf


def one_lost(evaluator: Any, sensor_set: SensorSet) -> dict[str, Any]:
    """Errors of the fallback estimators when one sensor of ``sensor_set`` is lost.

    Parameters
    ----------
    evaluator : placement.evaluate.Evaluator
    sensor_set : SensorSet

    Returns
    -------
    dict
        ``mre_one_lost`` (%, validated, worst case over the lost sensor),
        ``mre_one_lost_mean`` (%, mean over the lost sensor), ``mre_one_lost_pool``
        (%, the pool score of the worst fallback: what the search may see) and
        ``lost_worst`` (which loss is the worst, str).  Infinite where a loss leaves
        no estimate (see the module docstring); the validated ones NaN without a
        validation block.
    """
    validated, pooled, labels = [], [], []
    has_block = evaluator.validation.size > 0
    for label, rest in one_lost_sets(sensor_set):
        labels.append(label)
        if rest is None:
            validated.append(math.inf)
            pooled.append(math.inf)
            continue
        m = evaluator.evaluate(rest).metrics
        pooled.append(_or_inf(float(m.get("mre", math.nan))))
        validated.append(_or_inf(float(m.get("mre_validation", math.nan))) if has_block else math.nan)
    worst = int(np.argmax(validated)) if has_block else int(np.argmax(pooled))
    return {
        "mre_one_lost": float(np.max(validated)) if has_block else math.nan,
        "mre_one_lost_mean": float(np.mean(validated)) if has_block else math.nan,
        "mre_one_lost_pool": float(np.max(pooled)),
        "lost_worst": labels[worst],
    }


# --------------------------------------------------------------------- update rate


def revolutions_per_s(speed_kmh: float) -> float:
    """Wheel revolutions per second at ``speed_kmh`` on the nominal rolling radius (1/s)."""
    return float(speed_kmh) / 3.6 / (2.0 * math.pi * NOMINAL_ROLLING_RADIUS_M)


def used_placements(
    sensor_set: SensorSet, features: Mapping[str, Sequence[str]] | None, catalog: SensorCatalog | None = None
) -> list[Placement]:
    """The placements whose features the estimator uses (every placement without ``features``).

    Parameters
    ----------
    features : mapping, optional
        Per target, the selected feature names ``position.response.feature``
        (:attr:`EvaluationResult.features`).
    """
    if features is None:
        return list(sensor_set)
    catalog = catalog or default_catalog()
    used = {tuple(n.split(".", 2)[:2]) for names in features.values() for n in names}
    return [p for p in sensor_set if any((p.position, r) in used for r in p.responses(catalog))]


def update_hz(
    sensor_set: SensorSet,
    features: Mapping[str, Sequence[str]] | None = None,
    *,
    speed_kmh: float = 100.0,
    catalog: SensorCatalog | None = None,
    n_revolutions: int = 1,
) -> float:
    """Estimates per second: the least count over the used placements times revolutions per second.

    With ``n_revolutions`` passages averaged into one curve (``data.tires``), the
    estimate is refreshed every ``n_revolutions / count`` revolutions; 1 (the
    nominal tire) is one passage per estimate.

    Returns
    -------
    float
        Hz; NaN when the estimator uses no placement at all.
    """
    used = used_placements(sensor_set, features, catalog)
    if not used:
        return math.nan
    return min(p.count for p in used) * revolutions_per_s(speed_kmh) / max(1, int(n_revolutions))


# ---------------------------------------------------------------- tire variants


#: Factor on the training line's tire-to-tire tolerances and its leak for the transfer stress test.
TRANSFER_WIDENING: float = 2.0


@dataclass(frozen=True)
class LineVariant:
    """One transfer variant of a line study: fresh tires for the validation block's conditions.

    Attributes
    ----------
    line : TireLine
        The widened line (:func:`widened_line`) the tires are drawn from.
    disturbances : Disturbances
        Every disturbance on, the training curves' ``n_revolutions``.
    seed : numpy.random.SeedSequence
        This variant's child of the study's ``tire_variants`` stream.
    """

    line: TireLine
    disturbances: Disturbances
    seed: np.random.SeedSequence


def widened_line(line: TireLine, factor: float = TRANSFER_WIDENING) -> TireLine:
    """``line`` with its tire-to-tire tolerances and its leak range scaled by ``factor``.

    Wear (0 new to 1 at the legal tread minimum) and temperature keep their ranges:
    they are the tire's physical service states, already spanned by the training
    line, and a wear beyond the legal minimum or a tire colder or hotter than the
    road gives is not a tire the module is sold for.
    """
    f = float(factor)
    spread = {k: Tolerance("uniform", t.low * f, t.high * f) if t.distribution != "normal" else Tolerance("normal", sd=t.sd * f) for k, t in line.spread.items()}
    return dataclasses.replace(line, spread=spread, leak=(line.leak[0] * f, line.leak[1] * f))


def line_variants(line: TireLine, n_revolutions: int, n: int, seed: int) -> list[LineVariant]:
    """``n`` transfer variants of a line study: twice the spread, disturbances on, one child stream each."""
    wide = widened_line(line)
    dist = Disturbances(n_revolutions=int(n_revolutions))
    return [LineVariant(wide, dist, child) for child in np.random.SeedSequence(int(seed)).spawn(int(n))]


def line_variant_signals(signals: Any, rows: np.ndarray, variant: LineVariant, *, model: Any = None) -> Any:
    """``signals`` with the conditions ``rows`` simulated again, each on a fresh tire of ``variant.line``.

    The conditions are the stated ones (the TPMS reading of the training tire is not
    carried over: the new tire has its own pressure and reading).  The other rows are
    kept; ``tires`` gets the new labels at ``rows`` and ``meta["tire_line"]["draws"]``
    their draws; ``meta["transfer_line"]`` holds the variant's settings and draws.
    """
    rows = np.asarray(rows, dtype=np.int64)
    conditions = signals.conditions.iloc[rows].reset_index(drop=True).copy()
    if signals.tires is not None and isinstance(signals.meta, dict) and "tire_line" in signals.meta:
        conditions["pressure_MPa"] = line_draws(signals)["pressure_stated_MPa"].to_numpy(dtype=float)[rows]
    sim = simulate_line(
        conditions, variant.line, variant.disturbances, rng=np.random.default_rng(variant.seed), n_samples=signals.n_samples, model=model, dtype=signals.values.dtype
    )
    values = np.array(signals.values, copy=True)
    values[rows] = sim.values
    forces = signals.forces.copy()
    forces.iloc[rows, :] = sim.forces.loc[:, list(forces.columns)].to_numpy()
    derived = signals.derived.copy()
    derived.iloc[rows, :] = sim.derived.loc[:, list(derived.columns)].to_numpy()
    cond = signals.conditions.copy()
    cond.iloc[rows, :] = sim.conditions.loc[:, list(cond.columns)].to_numpy()
    tires = np.array(signals.tires if signals.tires is not None else [f"condition-{i}" for i in range(len(signals))], dtype=object)
    tires[rows] = sim.tires
    meta = dict(signals.meta)
    new = sim.meta["tire_line"]
    old = dict(meta.get("tire_line") or {})
    old["draws"] = {**(old.get("draws") or {}), **new["draws"]}
    meta["tire_line"] = old
    meta["transfer_line"] = new
    return dataclasses.replace(signals, values=values, forces=forces, derived=derived, conditions=cond, tires=tires.astype(str), meta=meta)


def stress_variant(line: TireLine, n_revolutions: int, seed: int) -> LineVariant:
    """The stress test's population for :func:`matched_reference`: twice the spread, disturbances on, one stream."""
    return LineVariant(widened_line(line), Disturbances(n_revolutions=int(n_revolutions)), np.random.SeedSequence(int(seed)))


def matched_reference(evaluator: Any, sensor_sets: Iterable[SensorSet], variant: LineVariant, *, model: Any = None) -> dict[str, dict[str, float]]:
    """What an estimator trained on the stress test's own tires reaches, per set (%).

    Every condition of ``evaluator``'s design (pool and validation block) is simulated
    again, each on a fresh tire of ``variant.line`` (:func:`line_variant_signals`), and
    each set is selected, fitted on that pool and validated on that validation block
    with the study's settings (:meth:`placement.evaluate.Evaluator.refit_on`): the
    same conditions, splits and noise streams, other tires.

    Returns
    -------
    dict
        ``{set key: {"mre_transfer_matched": ..., "mre_transfer_matched_lo": ..., "mre_transfer_matched_hi": ...}}``;
        NaN without a validation block.
    """
    sets = {s.key: s for s in sensor_sets}
    nan = {"mre_transfer_matched": math.nan, "mre_transfer_matched_lo": math.nan, "mre_transfer_matched_hi": math.nan}
    if not sets or not evaluator.validation.size:
        return {k: dict(nan) for k in sets}
    signals = line_variant_signals(evaluator.signals, np.arange(len(evaluator.signals)), variant, model=model)
    reference = evaluator.refit_on(signals)
    out = {}
    for k, s in sets.items():
        m = reference.evaluate(s).metrics
        out[k] = {c: float(m.get(c.replace("transfer_matched", "validation"), math.nan)) for c in nan}
    return out


def _variant_scores(evaluator: Any, sets: Mapping[str, SensorSet], variant: Any, model: Any) -> list[float]:
    """Every set's transfer MRE (%) on one variant: its validation block simulated, measured and scored."""
    if isinstance(variant, LineVariant):
        signals = line_variant_signals(evaluator.signals, evaluator.validation, variant, model=model)
    else:
        signals = variant_signals(evaluator.signals, evaluator.validation, variant, model=model)
    source = evaluator.with_signals(signals)
    return [_or_inf(evaluator.score_on(s, source)["mre"]) for s in sets.values()]


def transfer(
    evaluator: Any,
    sensor_sets: Iterable[SensorSet],
    variants: Sequence[Mapping[str, float] | LineVariant],
    *,
    model: Any = None,
    processes: int = 1,
) -> dict[str, dict[str, float]]:
    """``mre_transfer`` (mean over variants) and ``mre_transfer_worst`` of each set, in %.

    Each variant is simulated on its own (the study's signals with the validation
    block simulated again: on one variant tire for a mapping of deviations, on a
    fresh tire per condition for a :class:`LineVariant`) and every set is scored on it, so memory holds one
    variant per process whatever their number.  With ``processes > 1`` (Linux)
    the variants are shared out among that many forked processes; each is the same
    deterministic computation wherever it runs, so the scores are the same.

    Returns
    -------
    dict
        ``{set key: {"mre_transfer": ..., "mre_transfer_worst": ...}}``; NaN with no
        variant or no validation block.
    """

    sets = {s.key: s for s in sensor_sets}
    scores: dict[str, list[float]] = {k: [] for k in sets}
    if evaluator.validation.size and variants and sets:
        per_variant = fork_map(lambda d: _variant_scores(evaluator, sets, d, model), list(variants), processes)
        for row in per_variant:
            for k, v in zip(sets, row):
                scores[k].append(v)
    out = {}
    for k, v in scores.items():
        out[k] = {
            "mre_transfer": float(np.mean(v)) if v else math.nan,
            "mre_transfer_worst": float(np.max(v)) if v else math.nan,
        }
    return out


# ----------------------------------------------------------------------- search


@dataclass(frozen=True)
class SearchExtras:
    """What the search adds to every trial for the robustness keys of ``search``.

    Parameters
    ----------
    one_lost : bool
        Compute the one-lost fallbacks for every trial (an objective or a constraint needs them).
    max_mre_one_lost : float, optional
        Constraint ``mre_one_lost_pool − max_mre_one_lost ≤ 0`` (%).
    min_update_hz : float, optional
        Constraint ``min_update_hz − update_hz ≤ 0`` (Hz).
    update_speed_kmh : float
        Speed of ``update_hz`` and of the radio rates.
    energy : mapping, optional
        ``radio_mode``, ``bits_per_feature`` and ``harvest_uW`` of the study's
        ``energy:`` section: adds :func:`placement.power.energy_metrics` to every trial.
    """

    one_lost: bool = False
    max_mre_one_lost: float | None = None
    min_update_hz: float | None = None
    update_speed_kmh: float = 100.0
    energy: Mapping[str, Any] | None = None
    n_revolutions: int = 1

    @classmethod
    def from_config(cls, config: Any) -> "SearchExtras":
        s = config.search
        return cls(
            one_lost=s.max_mre_one_lost is not None or "mre_one_lost" in config.metric_names(),
            max_mre_one_lost=s.max_mre_one_lost,
            min_update_hz=s.min_update_hz,
            update_speed_kmh=s.update_speed_kmh,
            n_revolutions=config.data.n_revolutions,
            energy={"radio_mode": config.energy.radio_mode, "bits_per_feature": config.energy.bits_per_feature, "harvest_uW": dict(config.energy.harvest_uW)},
        )

    def metrics(self, evaluator: Any, sensor_set: SensorSet, result: Any) -> dict[str, float]:
        """``update_hz`` always, the one-lost errors when needed (floats; the pool stand-in capped)."""
        out = {"update_hz": update_hz(sensor_set, result.features, speed_kmh=self.update_speed_kmh, catalog=evaluator.catalog, n_revolutions=self.n_revolutions)}
        if self.energy is not None:
            out.update(energy_of(sensor_set, result, out["update_hz"], catalog=evaluator.catalog, speed_kmh=self.update_speed_kmh, **self.energy))
        if self.one_lost:
            lost = one_lost(evaluator, sensor_set)
            out["mre_one_lost"] = lost["mre_one_lost"]
            out["mre_one_lost_mean"] = lost["mre_one_lost_mean"]
            pool = lost["mre_one_lost_pool"]
            out["mre_one_lost_pool"] = pool if math.isfinite(pool) else NO_ESTIMATE_MRE_PCT
            out[NO_ESTIMATE_FLAG] = 0.0 if math.isfinite(pool) else 1.0  # issue 22: the constraint reads inf, whatever the bound
        return out

    def constraints(self, metrics: Mapping[str, float]) -> dict[str, float]:
        """The robustness constraints (``≤ 0`` is feasible); a NaN rate counts as 0 Hz."""
        out: dict[str, float] = {}
        if self.max_mre_one_lost is not None:
            # A loss that leaves no estimate is infeasible under any bound (not 100 %, which a bound ≥ 100 lets through).
            lost = math.inf if metrics.get(NO_ESTIMATE_FLAG, 0.0) else float(metrics.get("mre_one_lost_pool", math.inf))
            out["max_mre_one_lost"] = lost - self.max_mre_one_lost
        if self.min_update_hz is not None:
            rate = float(metrics.get("update_hz", math.nan))
            out["min_update_hz"] = self.min_update_hz - (rate if math.isfinite(rate) else 0.0)
        return out


def energy_of(
    sensor_set: SensorSet,
    result: Any,
    rate_hz: float,
    *,
    catalog: SensorCatalog | None,
    speed_kmh: float,
    radio_mode: str = "features",
    bits_per_feature: int = 32,
    harvest_uW: Mapping[float, float] | None = None,
) -> dict[str, float]:
    """:func:`placement.power.energy_metrics` of an evaluated set: its distinct selected features, sent at ``rate_hz``."""
    n_features = len({f for names in result.features.values() for f in names})
    return energy_metrics(
        sensor_set,
        catalog,
        speed_kmh=speed_kmh,
        mode=radio_mode,  # type: ignore[arg-type]
        n_features=n_features,
        update_hz=rate_hz,
        bits_per_feature=bits_per_feature,
        harvest_uW=DEFAULT_HARVEST_UW if harvest_uW is None else harvest_uW,
    )


# ---------------------------------------------------------------------- reports


def _frame_sets(frame: pd.DataFrame) -> dict[Any, SensorSet]:
    """The sensor set of every row of a report table that names one, by row label."""
    if frame.empty or "config_key" not in frame.columns:
        return {}
    sets = {}
    for i, key in zip(frame.index, frame["config_key"]):
        if not key or key == "empty" or (isinstance(key, float) and math.isnan(key)):
            continue
        sets[i] = set_from_key(str(key))
    return sets


def annotate(
    frame: pd.DataFrame,
    evaluator: Any,
    *,
    speed_kmh: float = 100.0,
    variants: Sequence[Mapping[str, float] | LineVariant] = (),
    model: Any = None,
    progress: Callable[[str], None] | None = None,
    scores: Mapping[str, Mapping[str, float]] | None = None,
    matched: Mapping[str, Mapping[str, float]] | None = None,
    n_revolutions: int = 1,
) -> pd.DataFrame:
    """``frame`` (pareto.csv or baselines.csv) with :data:`ROBUSTNESS_COLUMNS` filled per row.

    ``transfer_verdict``, empty without variants: with ``matched`` (a line study,
    :func:`matched_reference`'s results for the frame's sets) ``keeps`` where the mean
    transfer error is within the interval an estimator trained on the stress test's own
    tires reaches (``mre_transfer ≤ mre_transfer_matched_hi``), ``line-fit`` where it is
    not (the set was fitting the training line's tires); without it (a nominal study)
    ``keeps`` where it stays within the set's validated interval (``mre_transfer ≤
    mre_validation_hi``), ``nominal-fit`` where it does not.  ``scores`` are
    :func:`transfer`'s results on these ``variants`` for (at least) the frame's sets,
    when computed already; by default they are computed here.
    """
    out = frame.copy()
    for c in ROBUSTNESS_COLUMNS:
        out[c] = "" if c in ("lost_worst", "transfer_verdict") else math.nan
    sets = _frame_sets(out)
    if not sets:
        return out
    for i, s in sets.items():
        result = evaluator.evaluate(s)
        out.at[i, "update_hz"] = update_hz(s, result.features, speed_kmh=speed_kmh, catalog=evaluator.catalog, n_revolutions=n_revolutions)
        lost = one_lost(evaluator, s)
        out.at[i, "mre_one_lost"] = lost["mre_one_lost"]
        out.at[i, "mre_one_lost_mean"] = lost["mre_one_lost_mean"]
        out.at[i, "lost_worst"] = lost["lost_worst"]
    if variants and sets:
        if scores is None:
            if progress:
                progress(f"robustness: {len(variants)} tire variants x {len(sets)} sets")
            scores = transfer(evaluator, sets.values(), variants, model=model)
        for i, s in sets.items():
            out.at[i, "mre_transfer"] = scores[s.key]["mre_transfer"]
            out.at[i, "mre_transfer_worst"] = scores[s.key]["mre_transfer_worst"]
            if matched is not None:
                for c, v in matched[s.key].items():
                    out.at[i, c] = v
                hi, fit = matched[s.key]["mre_transfer_matched_hi"], "line-fit"
            else:
                hi = float(pd.to_numeric(out.at[i, "mre_validation_hi"], errors="coerce")) if "mre_validation_hi" in out.columns else math.nan
                fit = "nominal-fit"
            t = scores[s.key]["mre_transfer"]
            if math.isfinite(hi) and math.isfinite(t):
                out.at[i, "transfer_verdict"] = "keeps" if t <= hi else fit
    return out


def annotate_front_and_baselines(
    config: Any,
    evaluator: Any,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame,
    *,
    log: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, Any]]:
    """The front and the baselines with the robustness columns, and the facts for ``summary.md``.

    Tire variants are drawn (``robustness.variants`` from ``robustness.spread``, the
    ``tire_variants`` seed stream) only for a model-source study.  The baselines'
    verdicts are the reports' to recompute afterwards (their validated one-lost
    column may be new: :func:`placement.report.tables.remark_dominance`).

    Returns
    -------
    pareto, baselines : DataFrame
    facts : dict
        ``speed_kmh``, ``variants`` (drawn), ``transfer`` (why not, when not
        computed, else ``""``), ``max_mre_one_lost``, ``min_update_hz``.
    """
    n = int(config.robustness.variants)
    why = ""
    variants: list[Any] = []
    line = config.data.tire_line() if config.data.source == "model" else None
    if config.data.source != "model":
        why = "a dataset study has no model of its tire to vary (tire-to-tire transfer needs the embedded model)"
    elif n == 0:
        why = "robustness.variants is 0"
    elif not evaluator.validation.size:
        why = "the study keeps no validation block (evaluation.validation_fraction: 0)"
    elif line is not None:
        # A line study's stress test: fresh tires from twice the training spread, disturbances on.
        variants = line_variants(line[0], line[1].n_revolutions, n, study_seeds(config.seed)["tire_variants"])
    else:
        variants = draw_variants(config.robustness.tolerances(), n, study_seeds(config.seed)["tire_variants"])
    speed = float(config.search.update_speed_kmh)
    n_rev = config.data.n_revolutions
    scores = matched = None
    if variants:
        # One pass over the variants for the front and the baselines together: each variant
        # is simulated and its validation block measured once.
        union = {s.key: s for frame in (pareto, baselines) for s in _frame_sets(frame).values()}
        if union:
            if log:
                log(f"robustness: {len(variants)} tire variants x {len(union)} sets")
            scores = transfer(evaluator, union.values(), variants, processes=available_cores())
            if line is not None:
                if log:
                    log(f"robustness: the design on tires of twice the spread, {len(union)} sets trained on them")
                matched = matched_reference(evaluator, union.values(), stress_variant(line[0], n_rev, study_seeds(config.seed)["stress_line"]))
    kw = dict(speed_kmh=speed, variants=variants, scores=scores, matched=matched, n_revolutions=n_rev)
    pareto = annotate(pareto, evaluator, **kw)
    if len(baselines):
        baselines = annotate(baselines, evaluator, **kw)
    tolerances = widened_line(line[0]).spread if line is not None else config.robustness.tolerances()
    facts = {
        "speed_kmh": speed,
        "variants": len(variants),
        "transfer": why,
        "spread": {k: (t.low, t.high) if t.distribution == "uniform" else ("sd", t.sd) for k, t in tolerances.items()},
        "line": None if line is None else {"factor": TRANSFER_WIDENING, "leak": widened_line(line[0]).leak, "wear": line[0].wear, "temperature_C": line[0].temperature_C},
        "n_revolutions": n_rev,
        "max_mre_one_lost": config.search.max_mre_one_lost,
        "min_update_hz": config.search.min_update_hz,
    }
    return pareto, baselines, facts
