"""Every random stream of a study, spawned from the study seed in one place.

``numpy.random.SeedSequence(seed).spawn`` gives statistically independent child
streams; each consumer gets one of them by name, so that changing the seed
changes every stream, and adding a consumer never shifts another's numbers
(streams are spawned in the fixed order of :data:`STREAMS`, new names go last).
"""

from __future__ import annotations

import numpy as np

__all__ = ["STREAMS", "study_seeds", "worker_seed"]

#: The named streams, in spawn order (append only).
#: ``design``: the training design's sampling; ``evaluation``: the search pool's
#: splits and sensor noise; ``validation``: the pool/validation split, the
#: validation block's own sensor noise and the bootstrap resamples; ``tire_variants``:
#: the tolerances drawn for the tires of the same line (``placement.robustness``);
#: ``sampler``: the outer loop's sampler (a one-process run, and worker 0 of a
#: parallel one); ``workers``: the parent of the samplers of workers 1, 2, … (one
#: child each); ``tire_line``: the tires of the line and their disturbances, one per
#: condition (``placement.tire.simulate_line``); ``stress_line``: the training design
#: simulated again on tires of the transfer stress test's wider line, for the error an
#: estimator trained on those tires reaches (``placement.robustness.matched_reference``).
STREAMS: tuple[str, ...] = ("design", "evaluation", "validation", "tire_variants", "sampler", "workers", "tire_line", "stress_line")


def study_seeds(seed: int) -> dict[str, int]:
    """One 32-bit integer seed per stream of :data:`STREAMS`.

    Parameters
    ----------
    seed : int
        The study seed (``seed`` in study.yaml), >= 0.

    Returns
    -------
    dict
        ``{stream name: seed}``; the same study seed always gives the same dict.
    """
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return {name: int(child.generate_state(1)[0]) for name, child in zip(STREAMS, children)}


def worker_seed(seed: int, serial: int) -> int:
    """Sampler seed of worker ``serial`` of a study (a 32-bit int).

    Worker 0 takes the ``sampler`` stream, so a one-process run and the first
    worker of a parallel one propose the same sequence; worker ``k >= 1`` takes
    child ``k - 1`` of the ``workers`` stream.  ``serial`` counts every worker
    the study ever had, on any machine, so no two workers share a seed.

    Parameters
    ----------
    seed : int
        The study seed.
    serial : int
        The worker's serial number in the study, >= 0.

    Raises
    ------
    ValueError
        A negative serial.
    """
    if serial < 0:
        raise ValueError(f"serial: must be >= 0, got {serial}")
    if serial == 0:
        return study_seeds(seed)["sampler"]
    parent = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))[STREAMS.index("workers")]
    child = np.random.SeedSequence(parent.entropy, spawn_key=(*parent.spawn_key, serial - 1))
    return int(child.generate_state(1)[0])
