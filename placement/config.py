"""The study file (``study.yaml``): schema, defaults and validation.

A study file is read once (:func:`load_config`), validated completely — keys,
types, ranges, cross-references such as baselines against the allowed sensor
space, and the dataset file if one is named — and turned into a frozen
:class:`StudyConfig`.  Nothing is written before this succeeds.

Every problem is reported as a :class:`~placement.errors.ConfigError` with a
single line ``<key.path>: <problem>, got <value>; <fix>``; an unknown key gets
the closest valid name (``search: unknown key 'trails'; did you mean
'n_trials'?``).  The pydantic models check every key on its own, and the line
is pydantic's own error put into words (:func:`_describe_error`); what needs
other keys or other modules (baselines against the sensor space, the
estimator's and the design's options, the dataset) is checked after them
(:func:`_check_semantics`).  Every key, its type, default and meaning is
documented in ``docs/study-file.md``; the models below are the source of truth
and the tests check that the two agree.

Only ``name`` is needed in practice: every other key has a default a new user
would not know to pick (the paper's sensitivity inputs, the extended training
design, the three sensor sets of the paper as baselines, an NSGA-II search).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import reprlib
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Callable, Literal, Mapping, Sequence, Union

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    RootModel,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from .data import load_dataset, load_datasets, tire_groups
from .designs import make_design
from .errors import ConfigError, DataError
from .estimator import RBFNetworkRegressor
from .outputs import check_out_path
from .paper import PAPER_BASELINES
from .names import CONDITION_COLUMNS, FORCES, POSITIONS, RESPONSES
from .sensitivity import LogNormal, Normal, Uniform, design, match_design_runs
from .sensors import Placement, SensorCatalog, SensorSet, SensorType, default_catalog
from .power import DEFAULT_BITS_PER_FEATURE, DEFAULT_HARVEST_UW, harvest_curve_problem, harvest_speed_kmh, placement_power_uW, radio_kbps
from .tire import PER_CONDITION_KEYS, Disturbances, TireLine, TireModel
from .tire.line import LINE_SPREAD
from .tire.variants import CONDITION_KEYS, DEFAULT_SPREAD, Tolerance, variant_model

__all__ = [
    "StudyConfig",
    "DataConfig",
    "DesignConfig",
    "SensitivityConfig",
    "SensorOverride",
    "SpaceConfig",
    "EvaluationConfig",
    "SearchConfig",
    "EnergyConfig",
    "ReportConfig",
    "RobustnessConfig",
    "UniformInput",
    "NormalInput",
    "LogNormalInput",
    "BaselineSpec",
    "BaselineGroup",
    "AXIS_SUBSETS",
    "load_config",
    "parse_config",
    "config_warnings",
    "StudyLoader",
    "LIMITS",
]

#: The non-empty axis subsets a sensor may read, as the strings the study file and the
#: search space use ("13" = radial and lateral).
AXIS_SUBSETS: tuple[str, ...] = ("1", "2", "3", "12", "13", "23", "123")

_SENSOR_TYPES: tuple[str, ...] = tuple(default_catalog().names())
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


#: Bounds on a study file, checked before anything is built from it (docs/study-file.md,
#: "Limits").  They keep a mistaken or hostile file from taking the machine's memory or
#: time, or from filling a results folder: every limit is far above any real study.
LIMITS: dict[str, int] = {
    "file_bytes": 1_000_000,  # a study file holds settings, not data
    "depth": 32,  # nesting levels of mappings and lists
    "aliases": 1_000,  # YAML aliases (*name) in one file
    "nodes": 100_000,  # values in the document once every alias is expanded
    "name_chars": 100,  # the results folder and the storage's study name
    "description_chars": 10_000,
    "baselines": 100,
    "design_n": 100_000,  # conditions the embedded model simulates
    "n_samples": 16_384,  # samples per revolution
    "n_nodes": 25,  # Gauss nodes per sensitivity input
}

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlevel = 3


def _preview(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to about ``limit`` characters, for error messages.

    Every message of this module shows user values through it: a value can be a
    megabyte string or an alias bomb, and a message must stay one short line.
    Built with :mod:`reprlib`, so a huge or recursive value is never walked whole.
    """
    if isinstance(value, str):
        if len(value) <= limit:
            return repr(value)
        return f"{value[:limit]!r}… ({len(value):,} characters)"
    text = _REPR.repr(value)
    if isinstance(value, (list, tuple, dict, set)) and len(value) > 6:
        text += f" ({len(value):,} items)"
    return text if len(text) <= limit + 20 else text[:limit] + "…"


def _key(key: Any, limit: int = 40) -> str:
    """A key as it appears in a key path (``baselines.<key>``), cut like :func:`_preview`."""
    text = str(key) if isinstance(key, (str, int, float, bool)) or key is None else _preview(key, limit)
    return text if len(text) <= limit else text[:limit] + "…"


def _clip(message: str, limit: int = 300) -> str:
    """The first line of another module's message, cut: it may quote a user value in full."""
    first = message.splitlines()[0] if message else ""
    return first if len(first) <= limit else first[:limit] + "…"


def _closest(word: Any, options: typing.Iterable[str]) -> str:
    """``; did you mean 'x'?`` or the list of valid names when nothing is close."""
    options = list(options)
    match = difflib.get_close_matches(str(word)[:100], options, n=1, cutoff=0.5)
    if match:
        return f"did you mean {match[0]!r}?"
    return f"valid: {', '.join(options)}"


class _Model(BaseModel):
    # strict: YAML gives native types, so "3" for an integer or `yes` for a count is a
    # mistake worth a message, not something to coerce silently.  extra="forbid": an
    # unknown key is pydantic's `extra_forbidden`, which _describe_error names with the
    # closest valid key.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


#: The schema's tagged unions, by the error type pydantic raises when a value's tag is
#: missing or unknown: the key the tag is read from (None when the value's shape is the
#: tag) and an example of a valid value for the message (see :func:`_describe_error`).
_TAGGED: dict[str, tuple[str | None, str]] = {}


def _tagged(error: str, choices: Mapping[str, Any], tag: str | Callable[[Any], str | None], problem: str, example: str) -> Any:
    """A union pydantic validates as the one of ``choices`` (tag → type) a value's tag names.

    Parameters
    ----------
    error : str
        pydantic's error type when no choice is named; a key of :data:`_TAGGED`.
    choices : mapping
        Tag → type.  pydantic puts the tag into an error's location
        (``inputs.slip_ratio.uniform.low``); :func:`_locate` drops it again.
    tag : str or callable
        The key holding the tag (``distribution``), or a function of the value
        giving it (the value's shape); it also gets model instances, when pydantic
        serialises.
    problem, example : str
        The message's problem (no braces: pydantic formats it) and a valid value.
    """
    if isinstance(tag, str):
        key = tag

        def tag_of(value: Any) -> str | None:
            found = value.get(key) if isinstance(value, Mapping) else getattr(value, key, None)
            return found if isinstance(found, str) else None  # a list is no tag (and unhashable)

    else:
        key, tag_of = None, tag
    _TAGGED[error] = (key, example)
    union = Union[tuple(Annotated[t, Tag(name)] for name, t in choices.items())]
    return Annotated[union, Discriminator(tag_of, custom_error_type=error, custom_error_message=problem)]


# ----------------------------------------------------------------------------- data


class DesignConfig(_Model):
    """Which training design the embedded model simulates (``placement.designs``).

    ``name`` selects the design; every other key is passed to it as an option
    (e.g. ``n``, ``ranges``, ``method``, ``seed`` for ``extended``; ``n``,
    ``include_zero`` for ``paper``).  Options are checked against the design's
    signature when the study file is loaded.
    """

    model_config = ConfigDict(extra="allow", frozen=True, strict=True)

    name: str = "extended"

    @property
    def options(self) -> dict[str, Any]:
        """The design's keyword options (everything but ``name``)."""
        return dict(self.model_extra or {})


class DataConfig(_Model):
    """Where the training data comes from."""

    source: Literal["model", "dataset"] = "model"
    design: DesignConfig = DesignConfig()
    n_samples: int = Field(512, ge=64)
    #: One dataset file, or a list of them, one per tire (each condition labelled by its file's stem).
    path: str | list[str] | None = None
    # Forward reference: the tolerance schema is defined with the robustness section below.
    tires: "TiresSpec | None" = None

    def default_tires(self) -> "TiresConfig | str":
        """What a study file without ``data.tires`` gets: the default line for ``source: model``,
        the nominal tire for ``source: dataset`` (the data is what it is)."""
        return "nominal" if self.source == "dataset" else TiresConfig()

    def tire_line(self) -> "tuple[TireLine, Disturbances] | None":
        """The line and disturbances every training condition is simulated with; None for the one nominal tire.

        Without ``data.tires``: :meth:`default_tires`.
        """
        tires = self.tires if self.tires is not None else self.default_tires()
        return None if tires == "nominal" else tires.build()

    @property
    def n_revolutions(self) -> int:
        """Passages averaged into one measured curve (1 for the nominal tire: today's single passage)."""
        line = self.tire_line()
        return 1 if line is None else int(line[1].n_revolutions)


# ---------------------------------------------------------------------- sensitivity


class UniformInput(_Model):
    distribution: Literal["uniform"]
    low: float
    high: float


class NormalInput(_Model):
    distribution: Literal["normal"]
    mean: float
    sd: float = Field(gt=0)


class LogNormalInput(_Model):
    """A lognormal input given by the mean and standard deviation of the input itself."""

    distribution: Literal["lognormal"]
    mean: float = Field(gt=0)
    sd: float = Field(gt=0)


_INPUT_CLASSES: dict[str, type[_Model]] = {"uniform": UniformInput, "normal": NormalInput, "lognormal": LogNormalInput}
InputSpec = _tagged(
    "input_distribution", _INPUT_CLASSES, "distribution", f"must be one of {', '.join(_INPUT_CLASSES)}", "{distribution: uniform, low: 0, high: 0.1}"
)


def _paper_inputs() -> dict[str, Any]:
    # The paper's GSA (its conditions table): slip ratio U(0, 10 %), slip angle U(0, 8°).
    return {
        "slip_ratio": UniformInput(distribution="uniform", low=0.0, high=0.10),
        "slip_angle_deg": UniformInput(distribution="uniform", low=0.0, high=8.0),
    }


class SensitivityConfig(_Model):
    """MDRM sensitivity inputs and the feature-selection rule of the inner loop.

    ``source`` says whose tire the MDRM runs are of: ``model`` simulates the
    Gauss-node runs with the embedded model, ``dataset`` reads the user's own FE or
    rig runs of the same nodes from ``path`` (a dataset ``.npz``; ``placement
    design`` writes the list of runs to make).  A study on a dataset must say which
    (no silent substitution of the embedded tire's indices for the user's).
    """

    source: Literal["model", "dataset"] | None = None
    #: One MDRM-run dataset, or a list of them, one per tire (labelled by the file stems).
    path: str | list[str] | None = None
    #: With a list of paths: the tire (file stem) whose runs give the indices, or
    #: ``pooled`` (the default): each tire's indices on its own runs, averaged over tires.
    tire: str | None = None
    inputs: dict[str, InputSpec] = Field(default_factory=_paper_inputs)
    n_nodes: int = Field(5, ge=2)
    statistic: Literal["mean", "peak", "rms"] = "mean"
    selection: Literal["mdrm", "none"] = "mdrm"
    threshold: float = Field(0.6, ge=0.0, le=1.0)
    fallback_k: int = Field(8, ge=1)
    driving_inputs: dict[str, list[str]] = Field(
        default_factory=lambda: {"Fx": ["slip_ratio"], "Fy": ["slip_angle_deg"], "Fz": ["load_N"]}
    )

    @field_validator("inputs")
    @classmethod
    def _known_inputs(cls, value: dict[str, Any]) -> dict[str, Any]:
        for name, spec in value.items():
            if name not in CONDITION_COLUMNS:
                raise ValueError(f"unknown input {_preview(name)}; {_closest(name, CONDITION_COLUMNS)}")
            if isinstance(spec, UniformInput) and not spec.high > spec.low:
                raise ValueError(f"{_key(name)}: high must be > low, got low={spec.low}, high={spec.high}")
        if not value:
            raise ValueError(f"needs at least one input, got none; add e.g. slip_ratio: {{distribution: uniform, low: 0, high: 0.1}}")
        return value

    @field_validator("driving_inputs")
    @classmethod
    def _known_driving(cls, value: dict[str, list[str]]) -> dict[str, list[str]]:
        for force, inputs in value.items():
            if force not in FORCES:
                raise ValueError(f"unknown force {_preview(force)}; {_closest(force, FORCES)}")
            for name in inputs:
                if name not in CONDITION_COLUMNS:
                    raise ValueError(f"{_key(force)}: unknown input {_preview(name)}; {_closest(name, CONDITION_COLUMNS)}")
        return value


def _fz_driving(sensitivity: Mapping[str, Any]) -> list[str] | None:
    """Fz's driving inputs in a raw ``sensitivity`` mapping: ``[load_N]`` by default, None when
    a ``driving_inputs`` map is given without Fz (it replaces the default map)."""
    driving = sensitivity.get("driving_inputs")
    if not isinstance(driving, dict):
        return ["load_N"]
    value = driving.get("Fz")
    return list(value) if isinstance(value, list) and value else None


# -------------------------------------------------------------------------- sensors


class SensorOverride(_Model):
    """Catalog fields a study may change for one sensor type (see ``placement.sensors``)."""

    unit_cost: float | None = Field(None, ge=0)
    axis_cost: float | None = Field(None, ge=0)
    noise: float | None = Field(None, ge=0)
    noise_rel_centripetal: float | None = Field(None, ge=0)
    range: float | None = Field(None, gt=0)
    sample_rate_hz: float | None = Field(None, gt=0)
    gravity: bool | None = None
    power_uW: float | None = Field(None, ge=0)
    power_rate_exponent: float | None = Field(None, ge=0, le=3)
    bits_per_sample: int | None = Field(None, ge=1, le=64)
    duty: float | None = Field(None, gt=0, le=1)
    power_per_axis: bool | None = None

    def changes(self) -> dict[str, Any]:
        return {k: v for k, v in self.model_dump().items() if v is not None}


def _known_position(position: str) -> str:
    if position not in POSITIONS:
        raise ValueError(f"unknown position {_preview(position)}; {_closest(position, POSITIONS)}")
    return position


#: Highest rate ``space.sample_rates`` may list, Hz (above any in-tire front end).
MAX_SAMPLE_RATE_HZ = 100_000.0


class SpaceConfig(_Model):
    """The sensor space the search explores."""

    positions: list[str] = Field(default_factory=lambda: list(POSITIONS))
    types: list[str] = Field(default_factory=lambda: list(_SENSOR_TYPES))
    axes: dict[str, list[str]] = Field(default_factory=dict)
    max_count: Union[int, dict[str, int]] = 1
    #: Rates the search may give a type's placements, Hz; a type not listed keeps its catalog rate.
    sample_rates: dict[str, list[float]] = Field(default_factory=dict)

    @field_validator("sample_rates")
    @classmethod
    def _rates(cls, value: dict[str, list[float]]) -> dict[str, list[float]]:
        for t, rates in value.items():
            if t not in _SENSOR_TYPES:
                raise ValueError(f"unknown sensor type {_preview(t)}; {_closest(t, _SENSOR_TYPES)}")
            if not rates or any(not 0 < r <= MAX_SAMPLE_RATE_HZ for r in rates) or any(b <= a for a, b in zip(rates, rates[1:])):
                raise ValueError(f"{t}: rates must be Hz in (0, {MAX_SAMPLE_RATE_HZ:g}], each once, ascending, got {_preview(rates)}; e.g. [2000, 5000, 10000]")
        return value

    @field_validator("positions")
    @classmethod
    def _known_positions(cls, value: list[str]) -> list[str]:
        for p in value:
            _known_position(p)
        if len(set(value)) != len(value):
            raise ValueError(f"lists a position twice, got {_preview(value)}; list each once")
        return [p for p in POSITIONS if p in value]

    @field_validator("types")
    @classmethod
    def _known_types(cls, value: list[str]) -> list[str]:
        for t in value:
            if t not in _SENSOR_TYPES:
                raise ValueError(f"unknown sensor type {_preview(t)}; {_closest(t, _SENSOR_TYPES)}")
        if len(set(value)) != len(value):
            raise ValueError(f"lists a type twice, got {_preview(value)}; list each once")
        return [t for t in _SENSOR_TYPES if t in value]

    @field_validator("axes", mode="before")
    @classmethod
    def _axes_as_strings(cls, value: Any) -> Any:
        # YAML reads 13 as an integer; accept it as the subset "13".
        if isinstance(value, dict):
            return {k: [str(a) if isinstance(a, int) and not isinstance(a, bool) else a for a in v] if isinstance(v, list) else v for k, v in value.items()}
        return value

    @field_validator("axes")
    @classmethod
    def _known_axes(cls, value: dict[str, list[str]]) -> dict[str, list[str]]:
        out = {}
        for t, subsets in value.items():
            if t not in _SENSOR_TYPES:
                raise ValueError(f"unknown sensor type {_preview(t)}; {_closest(t, _SENSOR_TYPES)}")
            canon = []
            for s in subsets:
                c = "".join(sorted(set(s)))
                if c not in AXIS_SUBSETS or len(c) != len(s):
                    raise ValueError(f"{t}: {_preview(s)} is not an axis subset; use digits of 1 2 3 each once, e.g. '13'")
                canon.append(c)
            if not canon:
                raise ValueError(f"{t}: needs at least one axis subset, got []; remove the key to allow all")
            out[t] = [c for c in AXIS_SUBSETS if c in canon]
        return out

    @field_validator("max_count")
    @classmethod
    def _counts(cls, value: int | dict[str, int]) -> int | dict[str, int]:
        items = value.items() if isinstance(value, dict) else [("", value)]
        for p, n in items:
            if p:
                _known_position(p)
            if not 0 <= n <= 8:
                raise ValueError(f"{p + ' ' if p else ''}must be in 0..8, got {n}; it counts sensors around the circumference at one position")
        return value

    def count_limit(self, position: str) -> int:
        """Largest count allowed at ``position``."""
        if isinstance(self.max_count, dict):
            return int(self.max_count.get(position, 1))
        return int(self.max_count)

    def axis_options(self, sensor: str) -> list[str]:
        """The axis subsets allowed for ``sensor`` (all seven by default)."""
        return list(self.axes.get(sensor, AXIS_SUBSETS))

    def cells(self) -> list[tuple[str, str]]:
        """The (position, type) pairs the search may fill, in vocabulary order."""
        return [(p, t) for p in self.positions for t in self.types if self.count_limit(p) > 0]


# ----------------------------------------------------------------------- evaluation


class ValidationConfig(_Model):
    """What the validation block holds out (``evaluation.validation``).

    ``by: tire`` holds out whole tires (the default when ``data.path`` lists several
    tires): ``hold_out`` names them, else a seeded ``validation_fraction`` of the
    tires (at least one); the pool's folds then group by tire too.  ``by:
    condition`` is the condition split of one tire.
    """

    by: Literal["tire", "condition"] | None = None
    hold_out: list[str] | None = Field(None, min_length=1)


class EvaluationConfig(_Model):
    """How one sensor set is scored (passed to ``placement.evaluate.EvaluatorSettings``).

    ``validation_fraction`` of the conditions is held out once (from the study
    seed) as the validation block; ``split``/``n_folds``/``n_repeats`` describe how
    the search scores a set inside the remaining pool.
    """

    split: Literal["holdout", "kfold"] = "kfold"
    test_fraction: float = Field(0.2, gt=0.0, lt=1.0)
    n_repeats: int = Field(1, ge=1)
    n_folds: int = Field(5, ge=2)
    mre_threshold: float = Field(0.05, ge=0.0, lt=1.0)
    noise: bool = True
    validation_fraction: float = Field(0.2, ge=0.0, lt=0.9)
    validation: ValidationConfig = ValidationConfig()
    n_bootstrap: int = Field(2000, ge=100, le=100_000)
    confidence: float = Field(0.95, ge=0.5, lt=1.0)
    #: ``pool``: the folds' held-out predictions come from the pool network with each
    #: fold's targets withheld, in closed form from the one pool fit; ``refit``: a
    #: network fitted from scratch per fold (see ``EvaluatorSettings.fold_models``).
    fold_models: Literal["pool", "refit"] = "pool"
    #: Fits of one set run side by side in this many threads; ``auto``: the cores
    #: this process may use, shared among the study's worker processes.
    threads: Union[Literal["auto"], Annotated[int, Field(ge=1, le=64)]] = "auto"


class FeaturesConfig(_Model):
    """How characteristic values are cut from the measured curves (``placement.features``).

    ``windows: estimated`` (default) takes the contact length from each channel's
    own curve, ``rated`` uses the rated geometry for every condition, and
    ``oracle`` the simulator's true contact length, which no car knows: an
    explicitly labelled upper bound, never a verdict.
    """

    windows: Literal["estimated", "rated", "oracle"] = "estimated"


# --------------------------------------------------------------------------- search


#: Objectives a list in ``search.objectives`` may name besides ``cost`` and ``mre_<F>``.
LIST_OBJECTIVES: tuple[str, ...] = ("mre", "mre_one_lost", "power_uW", "radio_kbps")


class SearchConfig(_Model):
    """The outer optuna search.

    ``objectives`` is ``combined`` (cost and ``mre``), ``per_force`` (cost and one
    ``mre_<F>`` per target) or a list starting with ``cost``, e.g. ``[cost, mre,
    mre_one_lost]`` (a three-way front; ``placement.robustness``).
    """

    sampler: Literal["nsga2", "tpe", "random", "gp", "local"] = "local"
    n_trials: int = Field(200, ge=1)
    population_size: int | None = Field(None, ge=2)
    objectives: Union[Literal["combined", "per_force"], list[str]] = "combined"
    budget: float | None = Field(None, gt=0)
    max_mre: float | None = Field(None, gt=0)
    max_mre_one_lost: float | None = Field(None, gt=0)
    min_update_hz: float | None = Field(None, gt=0)
    max_power_uW: float | None = Field(None, gt=0)
    max_radio_kbps: float | None = Field(None, gt=0)
    max_harvest_speed_kmh: float | None = Field(None, gt=0)
    update_speed_kmh: float = Field(100.0, gt=0)
    n_sparse: int = Field(6, ge=0)
    storage: str | None = None

    @field_validator("objectives")
    @classmethod
    def _known_objectives(cls, value: Any) -> Any:
        if isinstance(value, str):
            return value
        if len(value) < 2 or value[0] != "cost" or len(set(value)) != len(value):
            raise ValueError(f"a list must start with cost and name at least one distinct error after it, got {_preview(value)}; e.g. [cost, mre, mre_one_lost]")
        for name in value[1:]:
            if name not in LIST_OBJECTIVES and not re.fullmatch(r"mre_F[xyz]", name):
                raise ValueError(f"unknown objective {_preview(name)}; {_closest(name, (*LIST_OBJECTIVES, 'mre_Fx', 'mre_Fy', 'mre_Fz'))}")
        return value


def _number(text: str) -> float | str:
    """``text`` as a float where it is one (``"30.0"`` → 30.0), else unchanged (pydantic names it)."""
    try:
        return float(text)
    except ValueError:
        return text


class EnergyConfig(_Model):
    """The module's energy source and radio payload (``placement.power``)."""

    #: Harvester output, µW, by speed, km/h (an order of magnitude by default; docs/study-file.md).
    harvest_uW: dict[float, float] = Field(default_factory=lambda: dict(DEFAULT_HARVEST_UW))
    radio_mode: Literal["features", "raw"] = "features"
    bits_per_feature: int = Field(DEFAULT_BITS_PER_FEATURE, ge=1, le=64)

    @field_validator("harvest_uW", mode="before")
    @classmethod
    def _speeds_as_numbers(cls, value: Any) -> Any:
        # JSON has only string keys and a YAML dump sorts them as text: the study.yaml a run
        # writes holds {"100.0": …, "30.0": …}.  A mapping's order means nothing, so the
        # curve is read by ascending speed.
        if not isinstance(value, dict):
            return value
        points = {(_number(k) if isinstance(k, str) else k): v for k, v in value.items()}
        if len(points) == len(value) and all(isinstance(k, (int, float)) and not isinstance(k, bool) for k in points):
            return dict(sorted(points.items()))
        return points

    @field_validator("harvest_uW")
    @classmethod
    def _curve(cls, value: dict[float, float]) -> dict[float, float]:
        problem = harvest_curve_problem(value)
        if problem is not None:
            raise ValueError(problem)
        return value


class UniformTolerance(_Model):
    """A uniform relative deviation from the nominal value (``low: -0.05, high: 0.05`` = ±5 %)."""

    distribution: Literal["uniform"]
    low: float = Field(ge=-0.5, le=0.5)
    high: float = Field(ge=-0.5, le=0.5)


class NormalTolerance(_Model):
    """A normal relative deviation from the nominal value (``sd: 0.03`` = 3 %)."""

    distribution: Literal["normal"]
    sd: float = Field(ge=0.0, le=0.1)


_TOLERANCE_CLASSES: dict[str, type[_Model]] = {"uniform": UniformTolerance, "normal": NormalTolerance}
ToleranceSpec = _tagged(
    "tolerance_distribution",
    _TOLERANCE_CLASSES,
    "distribution",
    f"must be one of {', '.join(_TOLERANCE_CLASSES)}",
    "{distribution: uniform, low: -0.05, high: 0.05}",
)


def _default_spread() -> dict[str, Any]:

    return {
        k: UniformTolerance(distribution="uniform", low=t.low, high=t.high)
        if t.distribution == "uniform"
        else NormalTolerance(distribution="normal", sd=t.sd)
        for k, t in DEFAULT_SPREAD.items()
    }


class RobustnessConfig(_Model):
    """Tire variants of the same line for the transfer error (``placement.robustness``).

    ``variants`` tires are drawn from ``spread``: per parameter of the embedded
    ``TireModel`` (or ``pressure_MPa``, an inflation drift of the conditions) a
    relative tolerance.  Only a model-source study has a tire to vary.
    """

    variants: int = Field(0, ge=0, le=100)
    spread: dict[str, ToleranceSpec] = Field(default_factory=_default_spread)

    @field_validator("spread")
    @classmethod
    def _known_parameters(cls, value: dict[str, Any]) -> dict[str, Any]:

        names = [f.name for f in dataclasses.fields(TireModel) if f.type in ("float", float)] + list(CONDITION_KEYS)
        for k, spec in value.items():
            if k not in names:
                raise ValueError(f"unknown tire parameter {_preview(k)}; {_closest(k, names)}")
            if isinstance(spec, UniformTolerance) and spec.high < spec.low:
                raise ValueError(f"{_key(k)}: high must be >= low, got low={spec.low}, high={spec.high}")
        return value

    def tolerances(self) -> dict[str, Any]:
        """``spread`` as :class:`placement.robustness.Tolerance` objects."""

        return {
            k: Tolerance("uniform", v.low, v.high) if isinstance(v, UniformTolerance) else Tolerance("normal", sd=v.sd)
            for k, v in self.spread.items()
        }


def _default_line_spread() -> dict[str, Any]:
    return {k: UniformTolerance(distribution="uniform", low=t.low, high=t.high) if t.distribution == "uniform" else NormalTolerance(distribution="normal", sd=t.sd) for k, t in LINE_SPREAD.items()}


def _range_of(name: str, low: float, high: float) -> Callable[[list[float]], list[float]]:
    def check(value: list[float]) -> list[float]:
        if len(value) != 2 or not all(math.isfinite(v) for v in value) or not low <= value[0] <= value[1] <= high:
            raise ValueError(f"must be a [low, high] pair with {low:g} <= low <= high <= {high:g}, got {_preview(value)}")
        return value

    return check


class DisturbanceSwitches(_Model):
    """Which of the road's, the tread's and the sensor's disturbances are on (``placement.tire.Disturbances``)."""

    pitch: bool = True
    road: bool = True
    scatter: bool = True
    mounting: bool = True
    gain: bool = True
    offset: bool = True
    thermal: bool = True


class TiresConfig(_Model):
    """``data.tires``: the tire line every training condition is drawn from, one tire per condition.

    See docs/study-file.md; the magnitudes are docs/physics.md's.
    """

    spread: dict[str, ToleranceSpec] = Field(default_factory=_default_line_spread)
    wear: Annotated[list[float], AfterValidator(_range_of("wear", 0.0, 1.0))] = Field(default_factory=lambda: [0.0, 1.0])
    temperature_C: Annotated[list[float], AfterValidator(_range_of("temperature_C", -40.0, 120.0))] = Field(default_factory=lambda: [10.0, 60.0])
    leak: Annotated[list[float], AfterValidator(_range_of("leak", -0.5, 0.5))] = Field(default_factory=lambda: [-0.05, 0.0])
    tpms_error_kPa: float = Field(7.0, ge=0.0, le=50.0)
    disturbances: DisturbanceSwitches = DisturbanceSwitches()
    n_revolutions: int = Field(8, ge=1, le=1000)

    @field_validator("spread")
    @classmethod
    def _line_parameters(cls, value: dict[str, Any]) -> dict[str, Any]:
        for k, spec in value.items():
            if k == "pressure_MPa":
                raise ValueError("pressure_MPa: inflation is data.tires.leak (and the gas law), not a spread key; remove it")
            if k not in PER_CONDITION_KEYS:
                raise ValueError(f"unknown tire parameter {_preview(k)}; {_closest(k, PER_CONDITION_KEYS)}")
            if isinstance(spec, UniformTolerance) and spec.high < spec.low:
                raise ValueError(f"{_key(k)}: high must be >= low, got low={spec.low}, high={spec.high}")
        return value

    def build(self) -> "tuple[TireLine, Disturbances]":
        """The :class:`~placement.tire.TireLine` and :class:`~placement.tire.Disturbances` these settings give."""
        spread = {k: Tolerance("uniform", v.low, v.high) if isinstance(v, UniformTolerance) else Tolerance("normal", sd=v.sd) for k, v in self.spread.items()}
        line = TireLine(spread=spread, wear=tuple(self.wear), temperature_C=tuple(self.temperature_C), leak=tuple(self.leak), tpms_error_kPa=self.tpms_error_kPa)
        return line, Disturbances(n_revolutions=self.n_revolutions, **self.disturbances.model_dump())


def _tires_form(value: Any) -> str | None:
    if isinstance(value, str):
        return "nominal"
    return "line" if isinstance(value, (Mapping, TiresConfig)) else None


TiresSpec = _tagged(
    "tires_form",
    {"nominal": Literal["nominal"], "line": TiresConfig},
    _tires_form,
    "must be 'nominal' or a mapping of the line's keys",
    "nominal, or {wear: [0, 1], n_revolutions: 8}",
)


class ReportConfig(_Model):
    """What the reports contain and where they go."""

    out: str | None = None
    figures: bool = True
    signals: bool = True


# ------------------------------------------------------------------------ baselines


# A study's `sensors:` overrides change costs, noise and rates, never which type measures
# a response (name and symbol are not editable), so the default catalog reads every
# study's baselines.
_CATALOG = default_catalog()
_KEY_PART = re.compile(r"^([a-z_]+):([A-Za-z_]+):([123]+)x([1-9][0-9]*)$")


def _baseline_from_key(key: str) -> SensorSet:
    """A ``config_key`` as trials.csv writes it (``crown:displacement:2x1|sidewall_r:accelerometer:13x1``) → SensorSet.

    The type may also be given by its symbol (``crown:U:2x1``).  Any set the search
    can reach can be replayed this way, whatever counts its types have at one
    position.

    Raises
    ------
    ValueError
        The problem and its fix, without the key path (pydantic adds it).
    """
    names = {n: n for n in _CATALOG.names()} | {_CATALOG[n].symbol: n for n in _CATALOG.names()}
    placements = []
    for part in key.split("|"):
        m = _KEY_PART.match(part.strip())
        if m is None:
            raise ValueError(
                f"{_preview(part)} is not a placement key position:type:AXESxCOUNT; copy a config_key from trials.csv, "
                "e.g. crown:displacement:2x1|sidewall_r:accelerometer:13x1"
            )
        position, kind, axes, count = m.groups()
        _known_position(position)
        if kind not in names:
            raise ValueError(f"unknown sensor type {_preview(kind)}; {_closest(kind, list(names))}")
        if len(set(axes)) != len(axes):
            raise ValueError(f"{_preview(part)} lists an axis twice; list each once")
        placements.append(Placement(position, names[kind], tuple(int(a) for a in sorted(axes)), int(count)))
    keys = [(p.position, p.sensor) for p in placements]
    if len(set(keys)) != len(keys):
        raise ValueError(f"{_preview(key)} names one sensor type twice at one position; give it once with all its axes")
    return SensorSet(tuple(placements))


class BaselineGroup(_Model):
    """Sensors of one type at one position: the responses each reads, and how many sit around the circumference."""

    responses: list[str]
    count: int = Field(1, ge=1)


def _entry_form(entry: Any) -> str | None:
    """Which form a position's entry takes: ``[A1, A3]``, ``{responses: ..., count: ...}`` or a list of those."""
    if isinstance(entry, (Mapping, BaselineGroup)):
        return "group"
    if isinstance(entry, list):
        return "groups" if entry and all(isinstance(g, (Mapping, BaselineGroup)) for g in entry) else "responses"
    return None


def _entry_sensors(entry: list[str] | BaselineGroup | list[BaselineGroup]) -> list[tuple[str, tuple[int, ...], int]]:
    """(type, axes, count) of each sensor a validated position entry names.

    Responses of one type in one group are one sensor reading those axes.

    Raises
    ------
    ValueError
        An empty or unknown response, one listed twice, or two groups of one type.
    """
    if isinstance(entry, BaselineGroup):
        groups = [(entry.responses, entry.count)]
    elif entry and isinstance(entry[0], BaselineGroup):
        groups = [(g.responses, g.count) for g in entry]
    else:
        groups = [(entry, 1)]
    sensors: list[tuple[str, tuple[int, ...], int]] = []
    seen_types: set[str] = set()
    for responses, count in groups:
        if not responses:
            raise ValueError(f"must be a non-empty list of responses, got {_preview(responses)}; e.g. [A1, A3]")
        by_type: dict[str, list[int]] = {}
        for r in responses:
            if r not in RESPONSES:
                raise ValueError(f"unknown response {_preview(r)}; {_closest(r, RESPONSES)}")
            by_type.setdefault(_CATALOG.type_of_response(r).name, []).append(int(r[-1]))
        for t, axes in by_type.items():
            if len(set(axes)) != len(axes):
                raise ValueError(f"lists a response twice, got {_preview(responses)}; list each once")
            if t in seen_types:
                raise ValueError(f"two groups of {t}; give one sensor type once per position")
            seen_types.add(t)
            sensors.append((t, tuple(axes), count))
    return sensors


def _checked_entry(entry: Any) -> Any:
    _entry_sensors(entry)
    return entry  # kept as written, so that a dump validates to the same set


_PositionEntry = Annotated[
    _tagged(
        "baseline_position",
        {"responses": list[str], "group": BaselineGroup, "groups": list[BaselineGroup]},
        _entry_form,
        "must be a list of responses, a group or a list of groups",
        "[A1, A3] or {responses: [A1, A3], count: 2}",
    ),
    AfterValidator(_checked_entry),
]
_BaselineForm = _tagged(
    "baseline",
    {"key": str, "positions": dict[Annotated[str, AfterValidator(_known_position)], _PositionEntry]},
    lambda spec: "key" if isinstance(spec, str) else "positions" if isinstance(spec, Mapping) else None,
    "must map positions to responses or be a config_key from trials.csv",
    "{sidewall_r: [A1, A3]}",
)


class BaselineSpec(RootModel):
    """One entry of ``baselines``: a sensor set as the study file writes it.

    Either a ``config_key`` string as trials.csv has it
    (``sidewall_l:displacement:3x1|sidewall_l:strain_gauge:12x2``, a type by name
    or symbol), or a map position → ``[responses]``, a :class:`BaselineGroup`
    (``{responses: [A1, A2], count: 2}``) or a list of groups, one per sensor type,
    so that types at one position may have different counts.

    The value is kept as written, so that a dump validates again to the same set;
    :attr:`sensor_set` is the set it names, parsed once when validated.  Whether the
    set lies inside ``space`` is checked with the other keys (:func:`_check_semantics`).
    """

    model_config = ConfigDict(frozen=True, strict=True)

    root: _BaselineForm
    _sensor_set: SensorSet = PrivateAttr()

    @model_validator(mode="after")
    def _parse(self) -> "BaselineSpec":
        if isinstance(self.root, str):
            self._sensor_set = _baseline_from_key(self.root)
        elif not self.root:
            raise ValueError("must map positions to responses, got {}; e.g. {sidewall_r: [A1, A3]}")
        else:
            entries = self.root.items()
            self._sensor_set = SensorSet(tuple(Placement(p, t, axes, n) for p, entry in entries for t, axes, n in _entry_sensors(entry)))
        return self

    @property
    def sensor_set(self) -> SensorSet:
        """The sensor set this baseline names."""
        return self._sensor_set


def _paper_baselines() -> dict[str, BaselineSpec]:
    # Validated like a study file's own: pydantic does not validate defaults.
    return {name: BaselineSpec.model_validate({p: list(r) for p, r in spec.items()}) for name, spec in PAPER_BASELINES.items()}


# ---------------------------------------------------------------------------- study


class StudyConfig(_Model):
    """A whole study; see ``docs/study-file.md`` for every key."""

    name: str
    description: str = ""
    seed: int = Field(0, ge=0)
    targets: list[str] = Field(default_factory=lambda: ["Fx", "Fy"])
    data: DataConfig = DataConfig()
    sensitivity: SensitivityConfig = SensitivityConfig()
    sensors: dict[str, SensorOverride] = Field(default_factory=dict)
    space: SpaceConfig = SpaceConfig()
    estimator: dict[str, Any] = Field(default_factory=dict)
    evaluation: EvaluationConfig = EvaluationConfig()
    features: FeaturesConfig = FeaturesConfig()
    search: SearchConfig = SearchConfig()
    energy: EnergyConfig = EnergyConfig()
    baselines: dict[str, BaselineSpec] = Field(default_factory=_paper_baselines)
    report: ReportConfig = ReportConfig()
    robustness: RobustnessConfig = RobustnessConfig()

    @model_validator(mode="before")
    @classmethod
    def _default_targets(cls, raw: Any) -> Any:
        # Fz by default where it can be learnt: the extended design varies the load
        # (the paper's holds it at 4821 N), and MDRM selection needs the load among
        # the sensitivity inputs to score features for it (or no selection at all).
        if not isinstance(raw, dict) or "targets" in raw:
            return raw
        data = raw.get("data") if isinstance(raw.get("data"), dict) else {}
        design = data.get("design") if isinstance(data.get("design"), dict) else {}
        sens = raw.get("sensitivity") if isinstance(raw.get("sensitivity"), dict) else {}
        inputs = sens.get("inputs") if isinstance(sens.get("inputs"), dict) else {}
        extended = data.get("source", "model") == "model" and design.get("name", "extended") == "extended"
        fz = _fz_driving(sens)
        learnable = sens.get("selection", "mdrm") == "none" or (fz is not None and all(i in inputs for i in fz))
        return {**raw, "targets": ["Fx", "Fy", "Fz"] if extended and learnable else ["Fx", "Fy"]}

    @field_validator("name")
    @classmethod
    def _safe_name(cls, value: str) -> str:
        if not _NAME_RE.match(value):
            raise ValueError(f"must be a folder-safe name (letters, digits, _ . -), got {_preview(value)}; e.g. my_study")
        return value

    @field_validator("targets")
    @classmethod
    def _known_targets(cls, value: list[str]) -> list[str]:
        for f in value:
            if f not in FORCES:
                raise ValueError(f"unknown force {_preview(f)}; {_closest(f, FORCES)}")
        if not value or len(set(value)) != len(value):
            raise ValueError(f"must list each force at most once and at least one, got {_preview(value)}; e.g. [Fx, Fy]")
        return [f for f in FORCES if f in value]

    @field_validator("sensors")
    @classmethod
    def _known_sensors(cls, value: dict[str, Any]) -> dict[str, Any]:
        for t in value:
            if t not in _SENSOR_TYPES:
                raise ValueError(f"unknown sensor type {_preview(t)}; {_closest(t, _SENSOR_TYPES)}")
        return value

    # ------------------------------------------------------------------ derived
    def catalog(self) -> SensorCatalog:
        """The default catalog with this study's overrides applied."""
        return default_catalog().with_overrides({t: o.changes() for t, o in self.sensors.items() if o.changes()})

    def baseline_sets(self) -> dict[str, SensorSet]:
        """The named baselines as sensor sets (parsed when the file was validated)."""
        return {name: spec.sensor_set for name, spec in self.baselines.items()}

    def distributions(self) -> dict[str, Any]:
        """The sensitivity inputs as ``placement.sensitivity`` distributions."""
        out: dict[str, Any] = {}
        for name, spec in self.sensitivity.inputs.items():
            if isinstance(spec, UniformInput):
                out[name] = Uniform(spec.low, spec.high)
            elif isinstance(spec, NormalInput):
                out[name] = Normal(spec.mean, spec.sd)
            else:
                out[name] = LogNormal.from_moments(spec.mean, spec.sd)
        return out

    def metric_names(self) -> list[str]:
        """Objective names in order: ``cost`` then ``mre``, one ``mre_<F>`` per target, or the listed ones."""
        if isinstance(self.search.objectives, list):
            return list(self.search.objectives)
        if self.search.objectives == "combined":
            return ["cost", "mre"]
        return ["cost"] + [f"mre_{f}" for f in self.targets]

    def with_overrides(self, *, n_trials: int | None = None, seed: int | None = None, out: str | None = None, storage: str | None = None) -> "StudyConfig":
        """A copy with command-line overrides applied (None leaves a value as it is).

        The copy is validated by the same pydantic models as the study file
        (``model_validate``), so an override obeys every rule a key of the file
        does; an error names the command-line option.

        Raises
        ------
        ConfigError
            An override the study file would not accept either (``--n-trials 0``).
        """
        raw = self.model_dump(mode="python", round_trip=True)
        flags = {("search", "n_trials"): "--n-trials", ("seed",): "--seed", ("report", "out"): "--out", ("search", "storage"): "--storage"}
        for path, value in ((("search", "n_trials"), n_trials), (("seed",), seed), (("report", "out"), out), (("search", "storage"), storage)):
            if value is None:
                continue
            node = raw
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = value
        try:
            new = type(self).model_validate(raw)
        except ValidationError as exc:
            err = _first_error(exc)
            line = _describe_error(err)
            flag = flags.get(tuple(str(p) for p in err["loc"][:2])) or flags.get(tuple(str(p) for p in err["loc"][:1]))
            if flag is not None:
                line = flag + ":" + line.split(":", 1)[1]
            raise ConfigError(line) from None
        if out:
            check_out_path(out, "--out")
        return new

    def results_dir(self) -> Path:
        """``report.out`` or ``results/<name>`` under the current directory."""
        return Path(self.report.out).expanduser() if self.report.out else Path("results") / self.name


# ----------------------------------------------------------------------- validation


_TYPE_WORDS = {
    "int": "an integer",
    "float": "a number",
    "bool": "true or false",
    "string": "a string",
    "dict": "a mapping (key: value)",
    "list": "a list",
    "model": "a mapping (key: value)",
}


def _union_head(choice: Any) -> str:
    """How pydantic names ``choice`` as a branch of a plain union: its head (``dict`` for ``dict[str,int]``)."""
    if isinstance(choice, type) and issubclass(choice, BaseModel):
        return choice.__name__
    origin = typing.get_origin(choice) or choice
    return str(getattr(origin, "__name__", origin)).lower()


def _unwrap(node: Any) -> tuple[Any, dict[str, Any] | None]:
    """``node`` without ``Annotated``, ``None`` options and a root model's wrapper; for a
    union, None and its choices by the name pydantic gives each in a location."""
    while True:
        if isinstance(node, type) and issubclass(node, RootModel):
            node = typing.get_type_hints(node, include_extras=True)["root"]
            continue
        origin = typing.get_origin(node)
        if origin is Annotated:
            inner, *meta = typing.get_args(node)
            if any(isinstance(m, Discriminator) for m in meta):  # a tagged union: each choice carries its tag
                return None, {typing.get_args(c)[1].tag: typing.get_args(c)[0] for c in typing.get_args(inner)}
            node = inner
            continue
        if origin is Union or origin is types.UnionType:
            choices = [a for a in typing.get_args(node) if a is not type(None)]
            if len(choices) == 1:  # X | None: pydantic validates X without a branch name
                node = choices[0]
                continue
            return None, {_union_head(a): a for a in choices}
        return node, None


def _locate(loc: Sequence[Any]) -> tuple[list[str], Any]:
    """The key path a user wrote for pydantic's error location ``loc``, and the schema type there.

    The location also holds parts the user never wrote: the tag of a tagged union
    (``uniform`` in ``sensitivity.inputs.slip_ratio.uniform.low``), the branch of a
    plain union (``int`` in ``space.max_count.int``) and ``[key]`` after a mapping key
    that failed.  Following the schema drops exactly those, where a pattern would also
    drop a user's key that happens to read ``int`` or ``uniform``.  The type is None
    below a key the schema does not describe.
    """
    node: Any = StudyConfig
    path: list[str] = []
    for part in loc:
        node, choices = _unwrap(node)
        if choices is not None:  # this part names the branch
            node = choices.get(str(part).split("[")[0])
            continue
        if part == "[key]":
            continue
        path.append(_key(part))
        origin = typing.get_origin(node)
        if isinstance(node, type) and issubclass(node, BaseModel):
            node = typing.get_type_hints(node, include_extras=True).get(part) if part in node.model_fields else None
        elif origin is dict:
            node = typing.get_args(node)[1]
        elif origin is list:
            node = typing.get_args(node)[0]
        else:
            node = None
    return path, _unwrap(node)[0]


def _unknown_key(err: Mapping[str, Any]) -> str | None:
    """``path: unknown key 'x'; did you mean 'y'?`` for an unknown key of a model, else None.

    pydantic reports the key (``extra_forbidden``, or ``invalid_key`` for one that is
    no string) but not the valid names; they are the fields of the model the error's
    location leads to.
    """
    if err["type"] not in ("extra_forbidden", "invalid_key"):
        return None
    path, model = _locate(err["loc"][:-1])
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        return None
    key = err["loc"][-1] if err["type"] == "extra_forbidden" else err.get("input")
    return f"{'.'.join(path) or 'study file'}: unknown key {_preview(key)}; {_closest(key, model.model_fields)}"


def _first_error(exc: ValidationError) -> Mapping[str, Any]:
    """The error to tell the user about: an unknown key if there is one, else pydantic's first.

    pydantic lists errors in the order of the fields, and a misspelt key usually
    causes the others (``hi`` for ``high`` also leaves ``high`` missing).
    """
    errors = exc.errors()
    return next((e for e in errors if _unknown_key(e) is not None), errors[0])


def _describe_error(err: Mapping[str, Any]) -> str:
    """One line for a pydantic error: ``path: problem, got value; fix``."""
    unknown = _unknown_key(err)
    if unknown is not None:
        return unknown
    loc, _ = _locate(err["loc"])
    path = ".".join(loc) or "study file"
    kind = err["type"]
    value = err.get("input")
    ctx = err.get("ctx") or {}
    got = f"got {_preview(value)}"
    if kind in _TAGGED:  # no tag, or an unknown one (see _tagged)
        key, example = _TAGGED[kind]
        if key is not None:
            if not isinstance(value, Mapping):
                return f"{path}: must be a mapping (key: value), {got}; e.g. {example}"
            path, got = f"{path}.{key}", f"got {_preview(value[key])}" if key in value else "got none"
        return f"{path}: {err['msg']}, {got}; e.g. {example}"
    if kind == "value_error":
        message = str(ctx.get("error", err["msg"]))
        return f"{path}: {message}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[kind]
        bound = next(iter(ctx.values()))
        return f"{path}: must be {op} {bound:g}, {got}"
    if kind == "missing":
        return f"{path}: required key is missing; add it to the study file"
    if kind == "literal_error":
        return f"{path}: must be one of {ctx.get('expected', '')}, {got}"
    for word, phrase in _TYPE_WORDS.items():
        if kind.startswith(word) or kind.endswith(f"_{word}") or f"{word}_" in kind:
            return f"{path}: must be {phrase}, {got}"
    return f"{path}: {err['msg'].lower()}, {got}"


def _check_semantics(config: StudyConfig) -> None:
    """Cross-key checks pydantic cannot express; each raises one line naming the key."""
    space = config.space
    catalog = config.catalog()
    for t, o in config.sensors.items():
        if catalog[t].unit_cost + catalog[t].axis_cost <= 0:
            raise ConfigError(f"sensors.{t}: unit_cost + axis_cost must be > 0, got 0; a free sensor makes the cost objective meaningless")
    if isinstance(space.max_count, dict):
        for p in space.max_count:
            if p not in space.positions:
                raise ConfigError(f"space.max_count.{_key(p)}: position is not in space.positions; add it there or remove this entry")
    if not space.cells():
        raise ConfigError(
            f"space: the sensor space is empty (positions={space.positions}, types={space.types}, max_count={_preview(space.max_count)}); "
            "allow at least one position and type with max_count >= 1"
        )
    if config.search.budget is not None:
        cheapest, what = _cheapest_set(config)
        if config.search.budget < cheapest:
            raise ConfigError(
                f"search.budget: {config.search.budget:g} € is below the cheapest sensor set of the space ({what}, {cheapest:g} €), "
                f"so no trial can be feasible; raise it to at least {cheapest:g} or widen space"
            )
    for t in space.axes:
        if t not in space.types:
            raise ConfigError(f"space.axes.{t}: type is not in space.types; add it there or remove this entry")
    for t in space.sample_rates:
        if t not in space.types:
            raise ConfigError(f"space.sample_rates.{t}: type is not in space.types; add it there or remove this entry")
    _check_energy_budgets(config)
    for force in config.targets:
        if config.sensitivity.selection == "mdrm" and not config.sensitivity.driving_inputs.get(force):
            raise ConfigError(f"sensitivity.driving_inputs.{force}: no driving input for target {force}; e.g. {force}: [slip_ratio]")
        if config.sensitivity.selection == "mdrm":
            driving = config.sensitivity.driving_inputs[force]
            missing = [i for i in driving if i not in config.sensitivity.inputs]
            if missing:
                raise ConfigError(
                    f"sensitivity.driving_inputs.{force}: input {_preview(missing[0])} is not in sensitivity.inputs; add it there "
                    f"(e.g. {missing[0]}: {{distribution: uniform, low: ..., high: ...}}) or choose from {list(config.sensitivity.inputs)}"
                )
    if config.search.sampler == "gp":
        try:
            import torch  # noqa: F401
        except ImportError:
            raise ConfigError("search.sampler: 'gp' needs PyTorch, which is not installed; pip install torch, or use nsga2/tpe/random") from None
    if config.search.population_size is not None and config.search.sampler != "nsga2":
        raise ConfigError(f"search.population_size: only used by the nsga2 sampler, got sampler {config.search.sampler!r}; remove it")
    # Baselines against the space here, not in the models: the space is another key.
    for name, spec in config.baselines.items():
        where = f"baselines.{_key(name)}"
        for p in spec.sensor_set:
            if p.position not in space.positions:
                raise ConfigError(f"{where}.{p.position}: position is not in space.positions; add it there or change the baseline")
            if p.sensor not in space.types:
                raise ConfigError(f"{where}.{p.position}: sensor type {p.sensor} is not in space.types; add it there or change the baseline")
            axes = "".join(map(str, p.axes))
            if axes not in space.axis_options(p.sensor):
                raise ConfigError(f"{where}.{p.position}: axes {axes} of {p.sensor} are not in space.axes.{p.sensor}; allow them or change the baseline")
            if p.count > space.count_limit(p.position):
                raise ConfigError(f"{where}.{p.position}.count: {p.count} exceeds space.max_count {space.count_limit(p.position)} there; raise max_count")
    for name in config.metric_names()[1:]:
        if name.startswith("mre_F") and name[4:] not in config.targets:
            raise ConfigError(f"search.objectives: {name} is not an error of a target ({config.targets}); add {name[4:]} to targets or drop it")
    _check_robustness(config)
    _check_estimator(config.estimator)
    _check_data(config)
    _check_sensitivity_runs(config)


def _check_robustness(config: StudyConfig) -> None:
    """Every variant the tolerances allow must be a tire the model accepts (checked at the extremes)."""
    if not config.robustness.variants or config.data.source != "model":
        return
    line = config.data.tire_line()
    if line is not None:
        from .robustness import TRANSFER_WIDENING, widened_line

        if "spread" in config.robustness.model_fields_set:
            raise ConfigError(
                "robustness.spread: not used across the tire line (the stress test draws from twice data.tires.spread); "
                "remove it, or set data.tires: nominal for whole-tire variants"
            )

        try:
            widened_line(line[0])  # the stress test's tires: twice the tolerances must still be tires
        except ConfigError as exc:
            raise ConfigError(
                f"data.tires.spread: twice this spread (the robustness stress test, {TRANSFER_WIDENING:g}x) is no tire the model accepts "
                f"({_clip(str(exc)).split(': ', 1)[-1]}); narrow the tolerance or set robustness.variants: 0"
            ) from None
        return

    tolerances = config.robustness.tolerances()
    for k, t in tolerances.items():
        for d in t.extremes():
            try:
                variant_model({k: d})
            except ConfigError as exc:
                raise ConfigError(f"robustness.spread.{k}: {str(exc).split(': ', 1)[-1]}") from None


def _check_estimator(params: Mapping[str, Any]) -> None:
    if not params:
        return
    valid = RBFNetworkRegressor().get_params()
    for key in params:
        if key not in valid:
            raise ConfigError(f"estimator: unknown key {_preview(key)}; {_closest(key, valid)}")
    try:
        # The estimator checks its values only in fit(); run that check now so a bad
        # value is reported before the sensitivity runs and before the storage exists.
        RBFNetworkRegressor(**params)._check_params()
    except (TypeError, ValueError) as exc:
        raise ConfigError(_clip(f"estimator.{exc}")) from None


def _check_data(config: StudyConfig) -> None:
    data = config.data
    if data.source == "dataset":
        if data.tires is not None and data.tires != "nominal":
            raise ConfigError("data.tires: a dataset's tires are what was measured, so only 'nominal' (or no key) fits source: dataset; remove data.tires")
        if not data.path:
            raise ConfigError("data.path: required when data.source is 'dataset'; give the .npz file written by Signals.save()")
        if "name" in data.model_fields_set or data.design.options:
            pass  # a design next to a dataset is ignored; documented, not an error
        try:
            signals = load_datasets(data.path)
        except DataError as exc:
            raise ConfigError(_clip(f"data.path: {exc}")) from None
        _check_tire_split(config, signals)
        have = set(signals.channels)
        catalog = config.catalog()
        missing = [
            (p, f"{catalog[t].symbol}{a}")
            for p, t in config.space.cells()
            for a in sorted({int(c) for s in config.space.axis_options(t) for c in s})
            if (p, f"{catalog[t].symbol}{a}") not in have
        ]
        if missing:
            raise ConfigError(
                f"space: the dataset {_key(data.path, 80)} lacks channel {missing[0][0]}.{missing[0][1]} "
                f"({len(missing)} missing in all); restrict space.positions, space.types or space.axes to what it carries"
            )
        if config.features.windows == "oracle" and not np.isfinite(signals.derived["contact_half_length_m"].to_numpy(dtype=float)).all():
            raise ConfigError(
                "features.windows: oracle needs the true contact length of every condition (contact_half_length_m), "
                "which the dataset lacks; use windows: estimated (the default) or rated"
            )
        lacking = [f for f in config.targets if not signals.forces[f].notna().all()]
        if lacking:
            raise ConfigError(f"targets: the dataset has no values for {lacking[0]}; remove it from targets")
        if config.sensitivity.source is None and (config.sensitivity.selection == "mdrm" or config.report.figures):
            raise ConfigError(
                "sensitivity.source: a dataset study must say whose MDRM runs to use: source: dataset with path: "
                "your runs of the nodes `placement design` lists, or source: model for the embedded tire's indices"
            )
    else:
        if data.path is not None:
            raise ConfigError("data.path: only used when data.source is 'dataset', got a path with source 'model'; set source: dataset or remove path")
        if config.evaluation.validation.hold_out is not None:
            raise ConfigError(
                "evaluation.validation.hold_out: names tires of your own datasets (data.path: [one file per tire]); remove it for a model study"
            )
        try:
            data.tire_line()
        except ConfigError as exc:
            raise ConfigError(_clip(f"data.tires: {str(exc).split(': ', 1)[-1]}")) from None
        try:
            make_design(data.design.name, **data.design.options)
        except ConfigError as exc:
            # designs.py names its own functions ("extended_design.n", "design.paper:");
            # the study file's key is data.design.<option>.
            message = re.sub(r"^(?:paper_design|extended_design|design\.\w+|design)(?=[.:])", "design", str(exc))
            raise ConfigError(_clip(f"data.{message}")) from None


def _check_tire_split(config: StudyConfig, signals: Any) -> None:
    """``evaluation.validation`` against the dataset's tires (one line naming the key and the fix)."""
    v = config.evaluation.validation
    groups = tire_groups(signals)
    labels = [] if groups is None else list(dict.fromkeys(groups.tolist()))
    if v.by == "condition" and v.hold_out is not None:
        raise ConfigError("evaluation.validation.hold_out: names held-out tires, which only by: tire holds out; set by: tire or remove hold_out")
    if groups is None and (v.by == "tire" or v.hold_out is not None):
        n = 1 if signals.tires is None else len(np.unique(signals.tires))
        raise ConfigError(
            f"evaluation.validation.by: tire needs several tires, and the data has {n}; list one dataset file per tire "
            "in data.path (data.path: [tire_a.npz, tire_b.npz, ...]) or use by: condition"
        )
    if v.hold_out is not None:
        unknown = [t for t in v.hold_out if t not in labels]
        if unknown:
            raise ConfigError(f"evaluation.validation.hold_out: unknown tire {_preview(unknown[0])}; the tires are {labels}")
        if len(set(v.hold_out)) >= len(labels):
            raise ConfigError(f"evaluation.validation.hold_out: holds out every tire ({labels}); leave at least one to search on")
    e = config.evaluation
    if groups is not None and v.by != "condition" and e.split == "kfold":
        # The block's tire count is known before the draw (placement.folds.tire_block): refuse here, costing nothing.
        n_val = len(set(v.hold_out)) if v.hold_out else 0 if e.validation_fraction == 0 else min(max(1, round(e.validation_fraction * len(labels))), len(labels) - 1)
        if e.n_folds > len(labels) - n_val:
            raise ConfigError(
                f"evaluation.n_folds: {e.n_folds} folds for {len(labels) - n_val} tires in the search pool (a fold holds out whole tires); "
                f"use n_folds: {len(labels) - n_val} or fewer, add tires, or use evaluation.validation.by: condition"
            )


def sensitivity_paths(config: StudyConfig) -> list[str]:
    """``sensitivity.path`` as a list (one entry per tire's runs)."""
    path = config.sensitivity.path
    return [] if path is None else [path] if isinstance(path, str) else list(path)


def _check_sensitivity_runs(config: StudyConfig) -> None:
    """The user's MDRM runs: a readable dataset holding every design node (per tire, with a list)."""
    sens = config.sensitivity
    if sens.source != "dataset":
        if sens.path is not None:
            raise ConfigError("sensitivity.path: only used with sensitivity.source: dataset; set the source or remove the path")
        if sens.tire is not None:
            raise ConfigError("sensitivity.tire: only used with sensitivity.source: dataset and a list of paths; remove it")
        return
    if not sens.path:
        raise ConfigError("sensitivity.path: required with source: dataset; give the .npz of your runs of the nodes in mdrm_runs.csv (placement design)")
    paths = sensitivity_paths(config)
    stems = [Path(p).stem for p in paths]
    if len(set(stems)) < len(stems):
        twice = next(s for i, s in enumerate(stems) if s in stems[:i])
        raise ConfigError(f"sensitivity.path: two files are named {twice!r}, which labels the tire; rename one")
    if sens.tire is not None and isinstance(sens.path, str):
        raise ConfigError("sensitivity.tire: picks among the tires of a list of paths; give sensitivity.path as a list or remove tire")
    if sens.tire is not None and sens.tire != "pooled" and sens.tire not in stems:
        raise ConfigError(f"sensitivity.tire: unknown tire {_preview(sens.tire)}; use pooled or one of {stems} (the stems of sensitivity.path)")
    for path in paths:
        try:
            runs = load_dataset(path)
            match_design_runs(runs, design(config.distributions(), n_nodes=sens.n_nodes), source=path)
        except DataError as exc:
            raise ConfigError(_clip(f"sensitivity.path: {exc}")) from None


def _size_of(raw: Mapping[str, Any], *keys: str) -> Any:
    """``raw[k1][k2]…`` or None when a level is missing or not a mapping."""
    value: Any = raw
    for k in keys:
        if not isinstance(value, Mapping):
            return None
        value = value.get(k)
    return value


def _check_sizes(raw: Mapping[str, Any]) -> None:
    """Refuse sizes that would blow up memory, time or the results folder (:data:`LIMITS`).

    Runs on the raw mapping before anything walks it whole (1.5 million baselines
    would take gigabytes in validation alone); types are left to the schema.
    """
    name = raw.get("name")
    if isinstance(name, str) and len(name) > LIMITS["name_chars"]:
        raise ConfigError(
            f"name: {len(name):,} characters, over the {LIMITS['name_chars']} limit (it names the results folder); "
            f"shorten it, got {_preview(name, 30)}"
        )
    description = raw.get("description")
    if isinstance(description, str) and len(description) > LIMITS["description_chars"]:
        raise ConfigError(
            f"description: {len(description):,} characters, over the {LIMITS['description_chars']:,} limit; "
            "it is one paragraph at the top of summary.md"
        )
    baselines = raw.get("baselines")
    if isinstance(baselines, Mapping) and len(baselines) > LIMITS["baselines"]:
        raise ConfigError(
            f"baselines: {len(baselines):,} sensor sets, over the {LIMITS['baselines']} limit; keep the sets worth comparing "
            "(the search explores the rest of the space)"
        )
    bounded = (
        (("data", "design", "n"), "design_n", "conditions"),
        (("data", "n_samples"), "n_samples", "samples per revolution"),
        (("sensitivity", "n_nodes"), "n_nodes", "Gauss nodes per input"),
    )
    for keys, limit_key, what in bounded:
        value = _size_of(raw, *keys)
        if isinstance(value, int) and not isinstance(value, bool) and value > LIMITS[limit_key]:
            raise ConfigError(f"{'.'.join(keys)}: {value:,} {what}, over the {LIMITS[limit_key]:,} limit; lower it")


def _cheapest_set(config: StudyConfig) -> tuple[float, str]:
    """Cost and description of the cheapest non-empty sensor set of the space: one sensor, one axis."""
    catalog = config.catalog()
    best: tuple[float, str] | None = None
    for position, sensor in config.space.cells():
        n_axes = min(len(s) for s in config.space.axis_options(sensor))
        cost = catalog[sensor].cost(n_axes, 1)
        if best is None or cost < best[0]:
            best = (cost, f"one {n_axes}-axis {sensor} at {position}")
    assert best is not None  # _check_semantics refuses an empty space first
    return best


def _single_sensors(config: StudyConfig) -> list[tuple[Placement, str]]:
    """Every one-sensor set of the space at its fewest axes and lowest searched rate, with words for it."""
    out = []
    for position, sensor in config.space.cells():
        subset = min(config.space.axis_options(sensor), key=len)
        rates = config.space.sample_rates.get(sensor)
        p = Placement(position, sensor, tuple(int(a) for a in subset), 1, min(rates) if rates else None)
        rate = f" at {min(rates):g} Hz" if rates else ""
        out.append((p, f"one {len(subset)}-axis {sensor} at {position}{rate}"))
    return out


def _at_least(x: float) -> str:
    """``x`` rounded up to 4 significant digits: a fix that quotes it is never just below the minimum."""
    if not math.isfinite(x) or x <= 0:
        return f"{x:g}"
    step = 10.0 ** (math.floor(math.log10(x)) - 3)
    return f"{math.ceil(x / step - 1e-9) * step:.6g}"


def _check_energy_budgets(config: StudyConfig) -> None:
    """Refuse power, radio and harvest-speed limits no one-sensor set of the space meets."""
    search, energy, catalog = config.search, config.energy, config.catalog()
    singles = _single_sensors(config)
    power = [(placement_power_uW(p, catalog), what) for p, what in singles]
    least, what = min(power, key=lambda x: x[0])
    if search.max_power_uW is not None and search.max_power_uW < least:
        raise ConfigError(
            f"search.max_power_uW: {search.max_power_uW:g} µW is below the least-power sensor of the space ({what}, {least:.4g} µW), "
            f"so no trial can be feasible; raise it to at least {_at_least(least)}, or lower sensors.<type>.power_uW or space.sample_rates"
        )
    if search.max_harvest_speed_kmh is not None:
        speed = harvest_speed_kmh(least, energy.harvest_uW)
        if speed > search.max_harvest_speed_kmh:
            head = f"search.max_harvest_speed_kmh: energy.harvest_uW supplies the least-power sensor of the space ({what}, {least:.4g} µW)"
            if math.isfinite(speed):
                raise ConfigError(f"{head} only at {speed:.4g} km/h, so no trial can be feasible; raise it to at least {_at_least(speed)} or give a stronger energy.harvest_uW")
            raise ConfigError(
                f"{head} at no speed (its last point gives {list(energy.harvest_uW.values())[-1]:g} µW), so no trial can be feasible; "
                "give energy.harvest_uW a point at or above that power, or lower sensors.<type>.power_uW or duty"
            )
    if search.max_radio_kbps is not None:
        kbps = [
            (radio_kbps(SensorSet((p,)), catalog, search.update_speed_kmh, mode=energy.radio_mode, n_features=1, bits_per_feature=energy.bits_per_feature), w)
            for p, w in singles
        ]
        least_kbps, what = min(kbps, key=lambda x: x[0])
        if energy.radio_mode == "features":
            what = f"one feature of {energy.bits_per_feature} bits per passage of one sensor at {search.update_speed_kmh:g} km/h"
        if search.max_radio_kbps < least_kbps:
            raise ConfigError(
                f"search.max_radio_kbps: {search.max_radio_kbps:g} kbit/s is below the least radio rate of one sensor of the space ({what}, {least_kbps:.4g} kbit/s, "
                f"radio_mode {energy.radio_mode}), so no trial can be feasible; raise it to at least {_at_least(least_kbps)} or change energy.radio_mode / space.sample_rates"
            )


#: ``search.max_mre`` below this (per cent) draws a warning: no estimator of a real force
#: from noisy sensors gets there, so every trial would be infeasible (the usual cause is
#: a fraction, 0.05, written for a percentage, 5).
IMPLAUSIBLE_MAX_MRE_PCT = 0.01


def config_warnings(config: StudyConfig) -> list[str]:
    """Settings that are valid but almost surely mistaken, one line each (printed before the search).

    Returns
    -------
    list of str
        ``<key>: <problem>; <fix>`` lines; empty when nothing looks wrong.
    """
    out = []
    max_mre = config.search.max_mre
    if max_mre is not None and max_mre < IMPLAUSIBLE_MAX_MRE_PCT:
        out.append(
            f"search.max_mre: {max_mre:g} % is below {IMPLAUSIBLE_MAX_MRE_PCT:g} %, which no set reaches, so every trial "
            f"will be infeasible; it is in per cent (5 = 5 %), did you mean {max_mre * 100:g}?"
        )
    return out


def parse_config(raw: Any, *, base_dir: str | Path | None = None, check_data: bool = True) -> StudyConfig:
    """Validate an already-parsed study mapping.

    Parameters
    ----------
    raw : mapping
        What ``yaml.safe_load`` returned for the study file.
    base_dir : path, optional
        Relative ``data.path`` is resolved against it (the study file's folder).
    check_data : bool
        Load the dataset / build the design to check them (``load_config`` does).

    Raises
    ------
    ConfigError
        One line naming the key path and the fix.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"study file: must be a mapping of keys (name: ..., search: ...), got {type(raw).__name__}")
    raw = dict(raw)
    _check_sizes(raw)
    for section in ("data", "sensitivity"):
        block = raw.get(section)
        if base_dir is not None and isinstance(block, Mapping) and isinstance(block.get("path"), (str, list)):
            def resolved(text: Any) -> Any:
                if not isinstance(text, str):
                    return text  # the schema names a non-string entry
                path = Path(text).expanduser()
                return str(path if path.is_absolute() else (Path(base_dir) / path).resolve())

            given = block["path"]
            raw[section] = {**block, "path": [resolved(p) for p in given] if isinstance(given, list) else resolved(given)}
    try:
        config = StudyConfig.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_describe_error(_first_error(exc))) from None
    if config.report.out:  # empty: the default results/<name>
        check_out_path(config.report.out, "report.out")
    if check_data:
        _check_semantics(config)
    return config


class _Refused(yaml.YAMLError):
    """A study file :class:`StudyLoader` will not read; ``problem`` includes the fix."""

    def __init__(self, problem: str, mark: Any = None) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


def _line(mark: Any) -> int:
    return int(mark.line) + 1 if mark is not None else 0


class StudyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with the bounds of a study file (:data:`LIMITS`).

    It refuses, while composing and before any Python value is built: a key that
    appears twice in one mapping (YAML lets the last one win silently), nesting
    deeper than ``LIMITS["depth"]`` (which would otherwise end in a RecursionError),
    more than ``LIMITS["aliases"]`` aliases, and a document that would hold more
    than ``LIMITS["nodes"]`` values once its aliases are expanded (a "billion
    laughs" file).  The expanded size is counted on the node graph, where an
    alias is a shared node, so refusing a bomb costs time and memory in proportion
    to the file, never to its expansion.
    """

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0
        self._n_aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._n_aliases += 1
            if self._n_aliases > LIMITS["aliases"]:
                mark = self.peek_event().start_mark
                raise _Refused(f"more than {LIMITS['aliases']:,} aliases (*name), at line {_line(mark)}; write the values out", mark)
        self._depth += 1
        try:
            if self._depth > LIMITS["depth"]:
                mark = self.peek_event().start_mark
                raise _Refused(f"nested deeper than {LIMITS['depth']} levels at line {_line(mark)}; a study file needs a few", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_mapping_node(self, anchor: Any) -> Any:
        node = super().compose_mapping_node(anchor)
        seen: dict[tuple[str, str], int] = {}
        for key_node, _value in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = (key_node.tag, key_node.value)
            line = _line(key_node.start_mark)
            if key in seen:
                raise _Refused(f"key {_preview(key_node.value)} appears twice (lines {seen[key]} and {line}); keep one of them", key_node.start_mark)
            seen[key] = line
        return node

    def compose_document(self) -> Any:
        node = super().compose_document()
        _check_expanded_size(node)
        return node


def _children(node: Any) -> list[Any]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _check_expanded_size(root: Any) -> None:
    """Refuse a node graph whose expansion exceeds ``LIMITS["nodes"]`` or that contains itself.

    Sizes are memoised per node, so shared (aliased) nodes are counted once each
    while their expanded size is summed: work in proportion to the file.
    """
    limit = LIMITS["nodes"]
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        ident = id(node)
        if finished:
            on_path.discard(ident)
            size[ident] = 1 + sum(size[id(c)] for c in _children(node))
            if size[ident] > limit:
                raise _Refused(
                    f"aliases expand to more than {limit:,} values (from line {_line(node.start_mark)}); write the values out instead",
                    node.start_mark,
                )
            continue
        if ident in size:
            continue
        if ident in on_path:
            raise _Refused(f"an alias at line {_line(node.start_mark)} refers to a value that contains it; remove the loop", node.start_mark)
        on_path.add(ident)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in size)


def _read_study_text(path: Path) -> str:
    """The file's text, refusing files over ``LIMITS["file_bytes"]`` before reading them."""
    limit = LIMITS["file_bytes"]
    try:
        n_bytes = path.stat().st_size
        if n_bytes > limit:
            raise ConfigError(
                f"{path}: study file is {n_bytes / 1e6:.1f} MB, over the {limit / 1e6:g} MB limit; "
                "a study file holds settings (data goes in a dataset file, data.path)"
            )
        with path.open("rb") as f:
            data = f.read(limit + 1)  # the size can change between stat and read
        if len(data) > limit:
            raise ConfigError(f"{path}: study file is over the {limit / 1e6:g} MB limit; a study file holds settings")
        return data.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: unreadable study file ({exc.__class__.__name__}); save it as UTF-8 text") from None


def _parse_yaml(text: str, path: Path) -> Any:
    """``text`` parsed with :class:`StudyLoader`; every failure is one ConfigError line."""
    loader = None
    try:
        loader = StudyLoader(text)  # the reader refuses control characters already here
        return loader.get_single_data()
    except _Refused as exc:
        raise ConfigError(f"{path}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or _clip(str(exc)) or "invalid YAML"
        raise ConfigError(f"{path}: invalid YAML{where} ({_clip(str(problem), 120)}); check indentation and colons") from None
    except Exception as exc:  # a tag's constructor on a bad value (!!int x, !!timestamp 2020-13-45)
        raise ConfigError(f"{path}: invalid YAML value ({exc.__class__.__name__}: {_clip(str(exc), 120)}); check tagged values (!!…)") from None
    finally:
        if loader is not None:
            loader.dispose()


def load_config(path: str | Path, *, check_data: bool = True) -> StudyConfig:
    """Read and validate a study file.

    Parameters
    ----------
    path : path
        The YAML study file, read with :class:`StudyLoader` (``yaml.SafeLoader``
        with the bounds of :data:`LIMITS`).  A missing ``name`` takes the file's
        stem.
    check_data : bool
        Also check the data source (dataset loads and carries the channels the
        sensor space needs; the design exists and takes its options).

    Returns
    -------
    StudyConfig
        Frozen and fully validated.

    Raises
    ------
    ConfigError
        Missing, unreadable or oversized file, invalid YAML (a duplicate key,
        too deep, an alias bomb), or any invalid key (one line).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such study file; see studies/default.yaml for an example")
    raw = _parse_yaml(_read_study_text(path), path)
    if raw is None:
        raw = {}
    if isinstance(raw, dict) and "name" not in raw:
        raw = {"name": path.stem, **raw}
    return parse_config(raw, base_dir=path.parent, check_data=check_data)


# SensorType is re-exported for the docs test (editable fields of sensors.*).
_EDITABLE_SENSOR_FIELDS = tuple(k for k in SensorType.__dataclass_fields__ if k not in ("name", "symbol", "unit"))
