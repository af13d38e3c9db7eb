"""The factory of the study file's samplers (``search.sampler``), each seeded per worker."""

from __future__ import annotations

import optuna

from ...errors import ConfigError
from ...sensors import SensorCatalog
from ..space import SearchSpace
from .local import LocalSearchSampler

__all__ = ["make_sampler", "default_population"]


def default_population(n_trials: int) -> int:
    """NSGA-II population for a budget: about a tenth of it, within [8, 50].

    Small enough for about ten generations within the budget, large enough to
    hold the front of a cost–error trade-off (why: ``docs/performance.md``,
    "Outer loop (search)").
    """
    return int(min(50, max(8, n_trials // 10)))


def make_sampler(
    name: str,
    *,
    seed: int,
    n_trials: int,
    population_size: int | None = None,
    space: SearchSpace | None = None,
    catalog: SensorCatalog | None = None,
) -> optuna.samplers.BaseSampler:
    """A seeded sampler: ``nsga2`` (default), ``tpe``, ``random``, ``gp`` or ``local``.

    ``local`` is :class:`placement.search.samplers.local.LocalSearchSampler` (greedy cost-efficiency
    path, then Pareto local search by sparse moves); it orders its moves by the
    costs of ``catalog`` and reads ``space`` from the study's trials when not given.

    Raises
    ------
    ConfigError
        Unknown name, or ``gp`` without PyTorch.
    """
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(population_size=population_size or default_population(n_trials), seed=seed)
    if name == "tpe":
        # multivariate TPE models the count/axes interactions; startup kept short
        # because the enqueued baselines and sparse layouts already seed it.
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, n_startup_trials=10)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "gp":
        try:
            import torch  # noqa: F401  - lazy: PyTorch takes seconds to import and only gp needs it
        except ImportError:
            raise ConfigError("search.sampler: 'gp' needs PyTorch; pip install torch, or use nsga2/tpe/random") from None
        return optuna.samplers.GPSampler(seed=seed, n_startup_trials=10)
    if name == "local":
        return LocalSearchSampler(space, catalog, seed=seed)
    raise ConfigError(f"search.sampler: unknown {name!r}; use nsga2, tpe, random, gp or local")
