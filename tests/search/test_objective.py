"""The objective's answer cache (placement.search.objective.AnswerCache)."""

from __future__ import annotations

import optuna
from optuna.trial import TrialState

from placement.columns import ATTR_DUPLICATE, ATTR_ENQUEUED, ATTR_KEY
from placement.search.objective import Answer, AnswerCache


def test_store_lookup_and_forget_by_the_trial_that_answered() -> None:
    cache = AnswerCache()
    assert cache.lookup("crown:accelerometer:1x1") is None
    answer = Answer(3, (10.0, 2.5), {"budget": -1.0}, {ATTR_KEY: "crown:accelerometer:1x1"})
    cache.store("crown:accelerometer:1x1", answer)
    assert cache.lookup("crown:accelerometer:1x1") is answer and "crown:accelerometer:1x1" in cache and len(cache) == 1
    cache.forget("crown:accelerometer:1x1", 4)  # another trial's key: kept
    assert cache.lookup("crown:accelerometer:1x1") is answer
    cache.forget(None, 3)
    cache.forget("crown:accelerometer:1x1", 3)
    assert cache.lookup("crown:accelerometer:1x1") is None and len(cache) == 0


def test_an_only_writer_claims_by_looking_up() -> None:
    study = optuna.create_study(storage=optuna.storages.InMemoryStorage())
    trial = study.ask()
    cache = AnswerCache({"k": Answer(0, (1.0,), {}, {})})
    assert cache.claim("k", trial) is cache.lookup("k")
    assert cache.claim("other", trial) is None
    assert "other" not in cache


def test_prime_takes_the_first_answer_of_each_set_without_trial_own_attributes() -> None:
    study = optuna.create_study(storage=optuna.storages.InMemoryStorage(), directions=["minimize", "minimize"])
    for number, (key, extra, state) in enumerate(
        [("a", {ATTR_ENQUEUED: "paper"}, TrialState.COMPLETE), ("a", {}, TrialState.COMPLETE), ("b", {ATTR_DUPLICATE: 0}, TrialState.COMPLETE), ("c", {}, TrialState.FAIL)]
    ):
        t = study.ask()
        t.set_user_attr(ATTR_KEY, key)
        for k, v in extra.items():
            t.set_user_attr(k, v)
        study.tell(t, [float(number), 1.0] if state == TrialState.COMPLETE else None, state=state)
    cache = AnswerCache()
    assert cache.prime(study.get_trials(deepcopy=False)) == 2
    a, c = cache.lookup("a"), cache.lookup("c")
    assert a is not None and a.number == 0 and a.values == (0.0, 1.0) and ATTR_ENQUEUED not in a.attrs
    assert cache.lookup("b") is None  # a duplicate answers nothing of its own
    assert c is not None and c.values is None
    assert cache.prime(study.get_trials(deepcopy=False)) == 0
