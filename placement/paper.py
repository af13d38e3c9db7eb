"""The reference paper's constants, in one place (``paper/zhang2025-sensor-targeting-rbf.txt``).

The sensor models of Table 4 (the study's default baselines and the benchmarks'
reference sets), the test errors of Table 5 that the reports print beside them,
and the characteristic values of a curve of §5.1–5.2.
"""

from __future__ import annotations

from .sensors import SensorSet

__all__ = ["PAPER_MODEL_RESPONSES", "PAPER_MODELS", "PAPER_BASELINES", "PAPER_TABLE5_MRE_PCT", "PAPER_FEATURE_KINDS", "paper_model_of"]

#: The paper's three sensor-targeting models (Table 4) as responses per position, one
#: sensor per position.  Model 2 puts the displacement sensor in the left sidewall and
#: the accelerometer in the right one (§6: "displacement and acceleration sensors in
#: the left and right sidewall areas, respectively"); Model 3 adds a crown
#: displacement sensor (U2).
PAPER_MODEL_RESPONSES: dict[str, dict[str, tuple[str, ...]]] = {
    "Model 1": {"sidewall_r": ("A1", "A3")},
    "Model 2": {"sidewall_l": ("U3",), "sidewall_r": ("A1", "A3")},
    "Model 3": {"sidewall_l": ("U3",), "crown": ("U2",), "sidewall_r": ("A1", "A3")},
}

#: The same models as sensor sets.
PAPER_MODELS: dict[str, SensorSet] = {name: SensorSet.from_responses({p: list(r) for p, r in spec.items()}) for name, spec in PAPER_MODEL_RESPONSES.items()}

#: The study file's default ``baselines``: the paper's models under study-file names.
PAPER_BASELINES: dict[str, dict[str, list[str]]] = {
    f"paper_model_{name.split()[-1]}": {p: list(r) for p, r in spec.items()} for name, spec in PAPER_MODEL_RESPONSES.items()
}

#: The paper's Table 5: test MRE in per cent, per model and force.
PAPER_TABLE5_MRE_PCT: dict[str, dict[str, float]] = {
    "Model 1": {"Fx": 9.59, "Fy": 8.73},
    "Model 2": {"Fx": 5.83, "Fy": 3.69},
    "Model 3": {"Fx": 1.42, "Fy": 1.10},
}

#: The paper's characteristic values of a curve (§5.1–5.2): baseline, extremum
#: amplitudes and the distances between extrema (Table 4 counts 7 for A1, 9 for A3).
PAPER_FEATURE_KINDS: tuple[str, ...] = ("h0", "h1", "h2", "h3", "h4", "h5", "S", "S1", "S2")


def paper_model_of(sensor_set: SensorSet) -> str | None:
    """The name of the paper's model that ``sensor_set`` is (``"Model 2"``), or None."""
    return next((name for name, s in PAPER_MODELS.items() if s.key == sensor_set.key), None)
