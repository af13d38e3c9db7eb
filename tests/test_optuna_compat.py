"""The private optuna parts placement.optuna_compat uses are still there, with the signatures it calls."""

from __future__ import annotations

import optuna
from optuna.trial import TrialState

from placement import optuna_compat as compat


def test_the_private_parts_are_there() -> None:
    problems = compat.check()
    assert not problems, f"optuna {optuna.__version__} moved what placement.optuna_compat uses: " + "; ".join(problems)


def test_the_adapter_reads_and_writes_as_optuna_does() -> None:
    study = optuna.create_study(storage=optuna.storages.InMemoryStorage(), directions=["minimize", "minimize"])
    trial = study.ask()
    storage = compat.study_storage(study)
    compat.set_trial_system_attr(storage, trial, "x", 1)
    compat.set_study_system_attr(study, "y", 2)
    assert compat.study_system_attrs(study)["y"] == 2
    trial.set_constraint("max_mre", 0.5)
    trial.set_constraint("budget", -1.0)
    compat.set_legacy_constraints(trial, {"max_mre": 0.5, "budget": -1.0})
    frozen = compat.tell(trial, [1.0, 2.0], None)
    assert frozen.state == TrialState.COMPLETE and frozen.values == [1.0, 2.0]
    assert compat.trial_id(frozen) == compat.trial_id(trial)
    assert frozen.system_attrs["x"] == 1
    assert frozen.system_attrs[compat.LEGACY_CONSTRAINTS_ATTR] == [-1.0, 0.5]  # budget first, as the dashboard expects
    assert compat.LEGACY_CONSTRAINTS_ATTR not in compat.without_legacy_constraints(frozen).system_attrs
    assert study.trials[0].values == [1.0, 2.0]
