"""The outer loop: an optuna multi-objective study over sensor sets, one engine for one worker or many.

Rooms, bottom to top (a room imports only rooms below it):

``space``
    :class:`SearchSpace`, the flat encoding every trial sees in full.
``moves``
    The sparse moves: the sets one elementary change away from another.
``samplers/``
    One sampler per file (``greedy``, ``local``) and the factory :func:`make_sampler`.
``objective``
    :class:`Objective` (one trial's set in, its objective values, constraints and
    attributes out) and its answer cache.
``study``
    Open or create a study, its fingerprint, worker serials, lost trials.
``engine``
    :func:`work`, the trial loop one worker runs.
``workers``
    :func:`supervise`, the worker processes of one run.
``session``
    :func:`run_search`, the session around the engine; :func:`open_stored_study`.

The public names are re-exported here.
"""

from __future__ import annotations

from .engine import TRIAL_DELAY_ENV, Best, EngineJob, EngineStats, WorkerOptions, work
from .objective import Answer, AnswerCache, Objective, SharedAnswerCache, counted_trials
from .samplers import LocalSearchSampler, default_population, make_sampler
from .session import SearchOutcome, open_stored_study, run_search
from .space import SearchSpace
from .study import claim_serials, config_fingerprint, local_owner_dead, open_study, prepare_study, sparse_layouts
from .workers import supervise

__all__ = [
    "SearchSpace",
    "Objective",
    "Answer",
    "AnswerCache",
    "SharedAnswerCache",
    "make_sampler",
    "default_population",
    "LocalSearchSampler",
    "open_study",
    "sparse_layouts",
    "run_search",
    "work",
    "supervise",
    "prepare_study",
    "claim_serials",
    "local_owner_dead",
    "open_stored_study",
    "WorkerOptions",
    "EngineJob",
    "EngineStats",
    "SearchOutcome",
    "Best",
    "counted_trials",
    "config_fingerprint",
    "TRIAL_DELAY_ENV",
]
