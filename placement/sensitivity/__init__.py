"""Global sensitivity analysis: input distributions, cut-line designs, MDRM and additive-DRM
indices, and sensitivity maps of the tire.

The paper's method is variance-based GSA with the multiplicative dimension-reduction
method (MDRM): a handful of runs on Gauss-quadrature cut lines through the mean point
instead of thousands of Monte Carlo runs.  No library implements it; this one is
checked against closed-form indices and SALib's Saltelli estimator (tests/test_sensitivity.py).

Typical use::

    from placement.sensitivity import Uniform, Normal, design, analyze, mdrm, sensitivity_map

    d = design({"slip_ratio": Uniform(0, 0.10), "slip_angle_deg": Uniform(0, 8)}, n_nodes=5)
    res = analyze(d, Y)             # Y: (d.n_runs,) or (d.n_runs, n_outputs)
    res.S, res.S_total, res.S_additive, res.to_frame()

    smap = sensitivity_map(TireModel())   # 189 areas × responses, classes high/moderate/low
    smap.to_frame()

Submodules: ``distributions`` (inputs and quadrature rules), ``mdrm`` (designs and
indices), ``maps`` (tire sub-areas and maps).
"""

from __future__ import annotations

from .distributions import Distribution, Frozen, LogNormal, Normal, Uniform, as_distribution
from .maps import (
    CLASS_THRESHOLDS,
    EXTRA_INPUTS,
    STATISTICS,
    SensitivityMap,
    area_angles,
    area_statistics,
    area_windows,
    classify,
    sensitivity_map,
    match_design_runs,
    simulate_design,
    tire_inputs,
)
from .mdrm import STATUS_REASONS, Design, MDRMResult, analyze, design, mdrm

__all__ = [
    "Distribution",
    "Uniform",
    "Normal",
    "LogNormal",
    "Frozen",
    "as_distribution",
    "Design",
    "design",
    "analyze",
    "mdrm",
    "MDRMResult",
    "STATUS_REASONS",
    "CLASS_THRESHOLDS",
    "EXTRA_INPUTS",
    "STATISTICS",
    "SensitivityMap",
    "area_angles",
    "match_design_runs",
    "area_windows",
    "area_statistics",
    "simulate_design",
    "classify",
    "sensitivity_map",
    "tire_inputs",
]
