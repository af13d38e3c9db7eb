"""Helpers shared by the inner loop's tests (sets, settings and indices)."""

from __future__ import annotations

import pandas as pd

from placement.evaluate import EvaluatorSettings
from placement.paper import PAPER_MODELS
from placement.sensors import Placement, SensorSet

__all__ = ["M3", "N_SAMPLES", "_indices", "_none", "_set"]

N_SAMPLES = 256
M3 = PAPER_MODELS["Model 3"]


def _none(**kw) -> EvaluatorSettings:
    return EvaluatorSettings(selection="none", **kw)


def _indices(names: list[str], fx: dict[str, float], fy: dict[str, float]) -> pd.DataFrame:
    return pd.DataFrame(
        {"slip_ratio": [fx.get(n, 0.05) for n in names], "slip_angle_deg": [fy.get(n, 0.05) for n in names]}, index=names
    )


def _set(count: int) -> SensorSet:
    return SensorSet((Placement("sidewall_r", "accelerometer", (1,), count),))
