"""The one place that touches optuna's private parts; every other module uses optuna's public API.

optuna's public ``Study`` and ``Trial`` have no way to write a system attribute,
to fail a running trial or to read a study's storage, and ``Study.tell`` deep-copies
the trial it returns; the search engine, its samplers and the lost-trial recovery
need all four.  What they use of optuna's internals is named here, so an optuna
upgrade that moves any of it breaks one module, and :func:`check` (run by
``tests/test_optuna_compat.py``) says what moved, naming the installed version.

Also here: the legacy ``constraints`` system attribute, the constraint list
optuna-dashboard 0.21 reads beside optuna 5's named constraints.
"""

from __future__ import annotations

import copy
import inspect
from typing import Any, Mapping, Sequence

import optuna
from optuna.trial import FrozenTrial, TrialState

try:  # Study.tell without the deep copy of the trial it returns (see tell)
    from optuna.study._tell import _tell_with_warning
except ImportError:  # pragma: no cover - an optuna that moved it: tell as usual
    _tell_with_warning = None

__all__ = [
    "LEGACY_CONSTRAINTS_ATTR",
    "study_storage",
    "study_id",
    "trial_id",
    "set_trial_system_attr",
    "study_system_attrs",
    "set_study_system_attr",
    "tell",
    "legacy_constraints",
    "set_legacy_constraints",
    "without_legacy_constraints",
    "check",
]

#: optuna-dashboard 0.21's place for constraint values (a system attribute holding a list).
LEGACY_CONSTRAINTS_ATTR = "constraints"
# The legacy list's order: the study's own constraints first, then the others by name.
_CONSTRAINT_ORDER = ("budget", "max_mre")


def study_storage(study: optuna.Study) -> optuna.storages.BaseStorage:
    """The storage a study reads and writes (``Study`` has no public accessor)."""
    return study._storage  # noqa: SLF001


def study_id(study: optuna.Study) -> int:
    """The study's id in its storage."""
    return study._study_id  # noqa: SLF001


def trial_id(trial: optuna.Trial | FrozenTrial) -> int:
    """The trial's id in its storage (unique across studies, unlike its number)."""
    return trial._trial_id  # noqa: SLF001


def set_trial_system_attr(storage: optuna.storages.BaseStorage, trial: optuna.Trial | FrozenTrial, key: str, value: Any) -> None:
    """Write a system attribute of ``trial`` (optuna 5's ``Trial`` dropped ``set_system_attr``)."""
    storage.set_trial_system_attr(trial_id(trial), key, value)


def study_system_attrs(study: optuna.Study) -> dict[str, Any]:
    """The study's system attributes, read from its storage."""
    return study_storage(study).get_study_system_attrs(study_id(study))


def set_study_system_attr(study: optuna.Study, key: str, value: Any) -> None:
    """Write a study system attribute."""
    study_storage(study).set_study_system_attr(study_id(study), key, value)


def tell(trial: optuna.Trial, values: list[float] | None, state: TrialState | None) -> FrozenTrial:
    """``trial.study.tell(trial, values, state=state, skip_if_finished=True)`` without its copy.

    ``Study.tell`` returns a deep copy of the finished trial, and a trial's
    result attribute (metrics, features, timings) makes that copy cost more
    than the rest of writing it; the engine only reads the trial, so the
    storage's own record is returned instead: read it, never modify it.
    """
    study = trial.study
    if _tell_with_warning is None:
        return study.tell(trial, values, state=state, skip_if_finished=True)
    _tell_with_warning(study=study, trial=trial, value_or_values=values, state=state, skip_if_finished=True)
    return study_storage(study).get_trial(trial_id(trial))


def legacy_constraints(constraints: Mapping[str, float]) -> list[float]:
    """optuna 5's named constraints as the list optuna-dashboard 0.21 reads, in a fixed order."""
    order = [n for n in _CONSTRAINT_ORDER if n in constraints] + sorted(n for n in constraints if n not in _CONSTRAINT_ORDER)
    return [float(constraints[n]) for n in order]


def set_legacy_constraints(trial: optuna.Trial, constraints: Mapping[str, float]) -> None:
    """Write the legacy constraint list of ``trial`` (nothing for no constraint)."""
    if constraints:
        set_trial_system_attr(trial.storage, trial, LEGACY_CONSTRAINTS_ATTR, legacy_constraints(constraints))


def without_legacy_constraints(t: FrozenTrial) -> FrozenTrial:
    """A copy whose ``constraints`` are optuna 5's named ones only (no doubled list)."""
    if LEGACY_CONSTRAINTS_ATTR not in t.system_attrs:
        return t
    c = copy.copy(t)
    c.system_attrs = {k: v for k, v in t.system_attrs.items() if k != LEGACY_CONSTRAINTS_ATTR}
    return c


# The private parameters :func:`tell` passes to optuna's _tell_with_warning.
_TELL_PARAMETERS: Sequence[str] = ("study", "trial", "value_or_values", "state", "skip_if_finished")


def check() -> list[str]:
    """What of optuna's private parts this module uses is missing or changed (empty: all present).

    Each entry names the part and the installed optuna version.
    """
    problems: list[str] = []
    where = f"optuna {optuna.__version__}"
    if _tell_with_warning is None:
        problems.append(f"{where}: optuna.study._tell._tell_with_warning is gone")
    else:
        params = inspect.signature(_tell_with_warning).parameters
        missing = [p for p in _TELL_PARAMETERS if p not in params]
        if missing:
            problems.append(f"{where}: optuna.study._tell._tell_with_warning lost its parameters {missing}")
    storage = optuna.storages.InMemoryStorage()
    study = optuna.create_study(storage=storage)
    for name in ("_storage", "_study_id"):
        if not hasattr(study, name):
            problems.append(f"{where}: optuna.Study has no {name}")
    trial = study.ask()
    if not hasattr(trial, "_trial_id"):
        problems.append(f"{where}: optuna.Trial has no _trial_id")
    if getattr(trial, "storage", None) is not storage:
        problems.append(f"{where}: optuna.Trial.storage is not its study's storage")
    frozen = study.get_trials(deepcopy=False)[0]
    if not hasattr(frozen, "_trial_id"):
        problems.append(f"{where}: optuna.trial.FrozenTrial has no _trial_id")
    for method in ("set_trial_system_attr", "get_study_system_attrs", "set_study_system_attr", "get_trial", "set_trial_state_values", "get_trial_id_from_study_id_trial_number"):
        if not callable(getattr(storage, method, None)):
            problems.append(f"{where}: optuna storages have no {method}")
    return problems
