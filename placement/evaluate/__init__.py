"""The inner loop: one :class:`~placement.sensors.SensorSet` in, accuracy and cost out.

An :class:`Evaluator` is built once per study from the training/test signals, the
sensor catalog and :class:`EvaluatorSettings`.  :meth:`Evaluator.evaluate` then

1. **gathers** the features of the set's channels: each sensor's measurement
   (range and clipping, noise, sampling rate; :func:`placement.sensors.measure`)
   is applied to the clean channel, and the characteristic values of the
   measured curve are extracted (:func:`placement.features.extract_channel`) on
   windows of ``settings.windows``: by default each curve's own contact-length
   estimate, from what a car measures only (the measured spin Ω, or Ω from wheel
   speed with the nominal rolling radius, and the nominal liner radius;
   :func:`placement.features.measurable_geometry`); ``"oracle"`` reads the
   simulator's true contact length instead;
2. **selects**, per target force, the features whose first-order MDRM index for
   the force's driving inputs reaches ``threshold`` (``selection="mdrm"``), or
   keeps them all (``selection="none"``);
3. **fits** one estimator per target force (the paper trains separate networks)
   and scores its held-out predictions on every train/test split of the pool
   with :func:`placement.metrics.split_metrics`; metrics are averaged over
   splits.  With the study default network (``fold_models="pool"``) the split
   predictions come from the one pool fit in closed form, each split's test
   targets withheld from its output layer; other estimators, and
   ``fold_models="refit"``, fit once per split.  The fits of one set are
   independent and run side by side in ``settings.threads`` threads
   (:mod:`placement.fitting`).

Search pool and validation block
--------------------------------
With ``validation_fraction > 0`` the conditions are split once
(:func:`placement.designs.validation_block`, the validation stream) into the
search pool, which every split, fit and usable-feature test reads, and the
validation block, which only the fit of each target on the whole pool is
scored on (``mre_validation`` with a bootstrap interval over validation
conditions; with ``fold_models="pool"`` it is the same fit whose layer, blind
to each split's test targets in turn, gives the pool score).  The pool score ``mre`` comes with ``mre_pool_sd`` (its
spread over folds) and ``mre_pool_lo``/``mre_pool_hi``, the range it predicts for
the validated error
(:meth:`~placement.evaluate.validation.BlockValidation.pool_interval`).

Measurement model
-----------------
A placement of ``count`` sensors at one position puts them evenly around the
circumference, so one revolution gives ``count`` passages through the contact
patch.  The tire is in steady state over a revolution, so every passage sees the
same clean curve (gravity, where modelled, has the same phase at each passage
because each sensor is at the bottom when it passes the contact centre); the
passages differ by their sensor's independent noise.  Passage ``k`` of channel
(position, response) is therefore the clean channel measured with its own noise
realisation, its features are extracted, and the ``count`` passages' feature
vectors are averaged (NaN-aware: a feature found on some passages only is the mean
of those; found on none, it is NaN).  Averaging features, not curves, is what an
on-board unit that reduces each passage to characteristic values would do; for
smooth features it divides the noise variance by ``count``.

Common random numbers
---------------------
The noise of passage ``k`` of a channel is drawn from a generator seeded with
``(settings.seed, position index, response index, k)``, not from one generator
advanced in call order.  So a channel has the same realisation in every sensor set
that reads it, whatever the order of evaluation; two sets differ only by their
channels, which makes their scores comparable with much less noise, and a cached
channel is exactly what a recomputation would give.  ``count = 2`` shares passage
0 with ``count = 1``.

What is computed once
---------------------
The splits; per target the selection score of every feature (the sum over the
force's driving inputs of the first-order indices, computed once per study on
clean features at the MDRM design runs by :func:`feature_indices`); the features of
each passage of each channel, on first use; and the result of each sensor set,
keyed by :attr:`SensorSet.key`.  The fit of one target is also cached by its
selected columns (feature names and the sensor count behind each): two sets that
differ only in channels whose features a target does not use share that target's
fit, exactly (features, splits and the estimator are deterministic).

Selection details
-----------------
Features with NaN in any condition (their curve point could not be found) or with
zero range over the conditions carry no information and are dropped before
selection (counted in the metric ``n_dropped_features``).  A feature's score for a
target is the sum of its first-order indices over the target's driving inputs —
the share of its variance those inputs explain alone (first-order indices sum to
at most one, so the score is a fraction too).  When no usable feature reaches the
threshold, the ``fallback_k`` best-scored ones are used and ``fallback`` says so;
when no usable feature has a defined score at all, every usable feature is used
(still flagged as a fallback).  A missing or NaN index is counted under
``SensitivityWarning`` in the result's ``warnings``.

Layout
------
One file per job; each imports only the files above it, none the facade:

* :mod:`.settings` -- :class:`EvaluatorSettings` and the checks of its values;
* :mod:`.measured` -- the measurement (sensor noise on the set's channels), the
  feature cache of every passage, :meth:`Evaluator.extract_passages` and the
  feature source of :meth:`Evaluator.with_signals`;
* :mod:`.selection` -- :func:`feature_indices` and the selection by index;
* :mod:`.scoring` -- the cross-validated pool score and its fit cache;
* :mod:`.validation` -- the validation block's score, the bootstrap intervals,
  and :meth:`Evaluator.score_on`'s scoring;
* :mod:`.evaluator` -- the :class:`Evaluator` facade composing them, and
  :class:`EvaluationResult`.

How fast the inner loop is, and the commands that measure it:
``docs/performance.md``, "Inner loop (evaluate)".
"""

from ..paper import PAPER_FEATURE_KINDS, PAPER_MODELS, PAPER_TABLE5_MRE_PCT  # noqa: F401 - re-exported for callers of the inner loop
from .evaluator import EvaluationResult, Evaluator
from .selection import feature_indices, pooled_indices
from .settings import FOLD_MODELS, EvaluatorSettings

__all__ = [
    "FOLD_MODELS",
    "EvaluatorSettings",
    "EvaluationResult",
    "Evaluator",
    "feature_indices",
    "pooled_indices",
]
