"""The bottom floor's vocabulary of trials and tables: attribute keys, columns, warning classes.

The search writes these names into every trial, the reports read them back, and
the robustness columns qualify them; one definition here lets each of those
rooms import the names without importing each other.  The format of a sensor
set's key (``crown:accelerometer:13x1|…``) is built and parsed by
:class:`placement.sensors.SensorSet` (``key`` and ``from_key``).
"""

from __future__ import annotations

__all__ = [
    "ATTR_KEY",
    "ATTR_DESCRIPTION",
    "ATTR_COST",
    "ATTR_FEASIBLE",
    "ATTR_DUPLICATE",
    "ATTR_RESULT",
    "ATTR_REASON",
    "ATTR_ENQUEUED",
    "TRIAL_OWN_ATTRS",
    "VALIDATION_ATTRS",
    "ROBUSTNESS_ATTRS",
    "SEARCH_VALUES",
    "ROBUSTNESS_COLUMNS",
    "ENERGY_COLUMNS",
    "WARNING_CLASSES",
]

#: User-attribute names of a trial (shared by the search and the reports).
ATTR_KEY = "config_key"
ATTR_DESCRIPTION = "description"
ATTR_COST = "cost"
ATTR_FEASIBLE = "feasible"
ATTR_DUPLICATE = "duplicate_of"
ATTR_RESULT = "result"
ATTR_REASON = "reason"
ATTR_ENQUEUED = "enqueued_as"
#: Attributes that describe one trial rather than its configuration's answer: a
#: duplicate of a cached answer must not inherit them (a resumed study would
#: otherwise mark sampler repeats of a baseline as that baseline).
TRIAL_OWN_ATTRS: frozenset[str] = frozenset({ATTR_DUPLICATE, ATTR_ENQUEUED})
#: Top-level user attributes copied from the evaluation for optuna-dashboard.
VALIDATION_ATTRS: tuple[str, ...] = ("mre_pool_lo", "mre_pool_hi", "mre_pool_sd", "mre_validation", "mre_validation_lo", "mre_validation_hi")
#: Robustness attributes copied likewise (placement.robustness).
ROBUSTNESS_ATTRS: tuple[str, ...] = ("update_hz", "mre_one_lost", "mre_one_lost_pool")

#: A set's power (µW), radio rates (kbit/s; ``radio_kbps`` the study's mode) and the
#: lowest speed its harvester supplies it at (km/h): trial attributes and columns of
#: every table, in this order (placement.power.energy_metrics).
ENERGY_COLUMNS: tuple[str, ...] = ("power_uW", "harvest_speed_kmh", "radio_kbps", "radio_kbps_features", "radio_kbps_raw")

#: Objective names of the study file whose value the search reads from another
#: metric: the pool score, never the validated one (the search never sees the block).
SEARCH_VALUES: dict[str, str] = {"mre_one_lost": "mre_one_lost_pool"}

#: Columns :func:`placement.robustness.annotate` adds to ``pareto.csv`` and ``baselines.csv``.
ROBUSTNESS_COLUMNS: tuple[str, ...] = (
    "update_hz",
    "mre_one_lost",
    "mre_one_lost_mean",
    "lost_worst",
    "mre_transfer",
    "mre_transfer_worst",
    "mre_transfer_matched",
    "mre_transfer_matched_lo",
    "mre_transfer_matched_hi",
    "transfer_verdict",
)

#: The project's own warning classes (placement.errors) an evaluation counts, in column order.
WARNING_CLASSES: tuple[str, ...] = ("FeatureWarning", "SensitivityWarning", "MeasurementWarning")
