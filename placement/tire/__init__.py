"""Embedded physics data source: a reduced-order 205/55 R16 tire (see PHYSICS.md).

``TireModel().simulate(conditions)`` returns :class:`placement.data.Signals` with
the 9 responses at the 7 liner positions over one revolution and the true forces.

Modules: :mod:`.geometry` (frames, positions, condition checks), :mod:`.contact`
(patch and brush-model forces), :mod:`.belt` (ring, string and the inextensible
flattened belt), :mod:`.responses` (kinematics to responses), :mod:`.model`
(:class:`TireModel`), :mod:`.variants` (tolerances and whole-tire variants),
:mod:`.line` (the tire line and the disturbances: :func:`simulate_line`).
"""

from __future__ import annotations

from .geometry import CONDITION_LIMITS, POSITION_GEOMETRY, as_conditions
from .line import Disturbances, TireLine, line_draws, simulate_line
from .model import PER_CONDITION_KEYS, TireModel

__all__ = [
    "TireModel",
    "as_conditions",
    "CONDITION_LIMITS",
    "POSITION_GEOMETRY",
    "PER_CONDITION_KEYS",
    "TireLine",
    "Disturbances",
    "simulate_line",
    "line_draws",
]
