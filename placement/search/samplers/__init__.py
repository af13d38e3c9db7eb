"""The outer loop's samplers: one per file, and the factory the study file names them by.

``local`` (:mod:`.local`, the default) walks the greedy cost-efficiency path
(:mod:`.greedy`) and then a Pareto local search by sparse moves; ``nsga2``,
``tpe``, ``random`` and ``gp`` are optuna's own (:func:`make_sampler`).
"""

from __future__ import annotations

from .factory import default_population, make_sampler
from .greedy import EMPTY_MRE_PCT, GreedyState, added_channels, added_channels_by_key, efficiency, greedy_forward_state
from .local import PROPOSAL_ATTR, LocalSearchSampler

__all__ = [
    "make_sampler",
    "default_population",
    "LocalSearchSampler",
    "PROPOSAL_ATTR",
    "EMPTY_MRE_PCT",
    "GreedyState",
    "efficiency",
    "added_channels",
    "added_channels_by_key",
    "greedy_forward_state",
]
