"""Every random stream of a study, spawned from the study seed in one place.

``numpy.random.SeedSequence(seed).spawn`` gives statistically independent child
streams; each consumer gets one of them by name, so that changing the seed
changes every stream, and adding a consumer never shifts another's numbers
(streams are spawned in the fixed order of :data:`STREAMS`, new names go last).
"""

from __future__ import annotations

import numpy as np

__all__ = ["STREAMS", "study_seeds"]

#: The named streams, in spawn order (append only).
#: ``design``: the training design's sampling; ``evaluation``: the search pool's
#: splits and sensor noise; ``validation``: the pool/validation split, the
#: validation block's own sensor noise and the bootstrap resamples; ``tire_variants``:
#: the tolerances drawn for the tires of the same line (``placement.robustness``).
STREAMS: tuple[str, ...] = ("design", "evaluation", "validation", "tire_variants")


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
