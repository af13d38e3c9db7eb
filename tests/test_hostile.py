"""Hostile and mistaken input: one line, exit status 2, nothing written, nothing run.

Each case goes through the command line (``placement.run.main`` in-process, or a
real ``python -m placement.run`` where a traceback or the process's own limits
matter) and checks the exit status, that stderr is exactly one line without a
traceback, and that nothing was written.  The property tests feed random bytes,
random YAML and random nested structures to the loader and the validator.
"""

from __future__ import annotations

import errno
import os
import shutil
import string
import subprocess
import sys
import tracemalloc
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import tiny_spec, write_study

from placement import outputs
from placement.config import LIMITS, config_warnings, load_config, parse_config
from placement.errors import ConfigError, DataError
from placement.run import main

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------- helpers


def snapshot(folder: Path) -> dict[str, int]:
    """Every file and folder under ``folder`` with its size: what "nothing written" compares."""
    return {str(p.relative_to(folder)): (p.stat().st_size if p.is_file() else -1) for p in folder.rglob("*")}


def refused(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run the CLI, assert exit status 2 and one error line without a traceback; return the line."""
    status = main([*argv, "--no-progress", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("placement: error: ")
    return lines[0]


def run_process(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "placement.run", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def assert_one_line_error(proc: subprocess.CompletedProcess[str], status: int = 2) -> str:
    assert proc.returncode == status, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    return lines[0]


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh working directory (the default ``results/`` lands here)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def billion_laughs(key: str, levels: int = 9) -> str:
    """A few-kB YAML document whose ``key`` expands to 10**levels strings."""
    lines = ["name: bomb", 'l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 10)}]" for i in range(1, levels + 1)]
    value = f"*l{levels}" if key == "description" else f"{{paper_model_1: {{sidewall_r: *l{levels}}}}}"
    return "\n".join(lines + [f"{key}: {value}"]) + "\n"


# ------------------------------------------------------------------------- YAML


def test_a_duplicate_key_names_the_key_and_both_lines(workdir: Path, capsys) -> None:
    path = write_study(workdir, "name: dup\nsearch:\n  n_trials: 3\nseed: 1\nsearch:\n  n_trials: 5\n")
    before = snapshot(workdir)
    line = refused(capsys, [str(path)])
    assert line == f"placement: error: {path}: key 'search' appears twice (lines 2 and 5); keep one of them"
    assert snapshot(workdir) == before


def test_a_duplicate_key_deeper_down_is_refused_too(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"key 'n_trials' appears twice \(lines 3 and 4\)"):
        load_config(write_study(tmp_path, "name: x\nsearch:\n  n_trials: 3\n  n_trials: 4\n"))


def test_merge_keys_may_override_without_being_duplicates(tmp_path: Path) -> None:
    text = "name: merged\nbase: &b {n_trials: 3, n_sparse: 2}\n"
    # `base` is not a study key: the merge itself must load, then the schema refuses `base`.
    with pytest.raises(ConfigError, match="unknown key 'base'"):
        load_config(write_study(tmp_path, text + "search: {<<: *b, n_trials: 4}\n"), check_data=False)
    config = load_config(write_study(tmp_path, "name: merged\nsearch: {<<: {n_trials: 3, n_sparse: 2}, n_trials: 4}\n"), check_data=False)
    assert (config.search.n_trials, config.search.n_sparse) == (4, 2)


@pytest.mark.parametrize("key", ["description", "baselines"])
def test_a_billion_laughs_is_refused_without_expanding_it(tmp_path: Path, key: str) -> None:
    path = write_study(tmp_path, billion_laughs(key))
    assert path.stat().st_size < 4_000
    tracemalloc.start()
    try:
        with pytest.raises(ConfigError) as info:
            load_config(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = str(info.value)
    # l4 (line 6) is the first anchor past the limit: 10**5 strings plus its lists
    assert message == f"{path}: aliases expand to more than {LIMITS['nodes']:,} values (from line 6); write the values out instead"
    assert peak < 20_000_000  # the expansion would be 10**9 strings


def test_a_billion_laughs_through_the_command_line(workdir: Path) -> None:
    path = write_study(workdir, billion_laughs("description"))
    before = snapshot(workdir)
    line = assert_one_line_error(run_process(str(path), cwd=workdir))
    assert "aliases expand to more than" in line and len(line) < 200
    assert snapshot(workdir) == before


def test_an_alias_that_contains_itself_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="refers to a value that contains it"):
        load_config(write_study(tmp_path, "name: loop\ndescription: &a [1, *a]\n"))


def test_too_many_aliases_are_refused(tmp_path: Path) -> None:
    n = LIMITS["aliases"] + 1
    text = "name: many\na: &a 1\nb: [" + ", ".join(["*a"] * n) + "]\n"
    with pytest.raises(ConfigError, match=f"more than {LIMITS['aliases']:,} aliases"):
        load_config(write_study(tmp_path, text))


def test_twenty_thousand_nested_brackets_are_one_line_not_a_recursion_error(workdir: Path) -> None:
    path = write_study(workdir, "name: deep\ndescription: " + "[" * 20_000 + "]" * 20_000 + "\n")
    line = assert_one_line_error(run_process(str(path), cwd=workdir))
    assert line == f"placement: error: {path}: nested deeper than {LIMITS['depth']} levels at line 2; a study file needs a few"
    assert sorted(p.name for p in workdir.iterdir()) == ["study.yaml"]


def test_a_study_file_over_the_size_limit_is_refused_before_reading(workdir: Path, capsys) -> None:
    path = write_study(workdir, "name: big\ndescription: " + "x" * (LIMITS["file_bytes"] + 10) + "\n")
    line = refused(capsys, [str(path)])
    assert line == f"placement: error: {path}: study file is 1.0 MB, over the 1 MB limit; a study file holds settings (data goes in a dataset file, data.path)"
    assert sorted(p.name for p in workdir.iterdir()) == ["study.yaml"]


def test_a_long_description_is_refused_with_a_short_message(workdir: Path, capsys) -> None:
    n = LIMITS["description_chars"] + 1
    path = write_study(workdir, tiny_spec(description="y" * n))
    line = refused(capsys, [str(path)])
    assert line == f"placement: error: description: {n:,} characters, over the {LIMITS['description_chars']:,} limit; it is one paragraph at the top of summary.md"
    assert not (workdir / "results").exists()


def test_too_many_baselines_are_refused(workdir: Path, capsys) -> None:
    n = LIMITS["baselines"] + 50
    path = write_study(workdir, tiny_spec(baselines={f"b{i}": {"crown": ["A1"]} for i in range(n)}))
    line = refused(capsys, [str(path)])
    assert line.startswith(f"placement: error: baselines: {n} sensor sets, over the {LIMITS['baselines']} limit")
    assert not (workdir / "results").exists()


def test_a_huge_baselines_mapping_is_refused_before_it_is_walked() -> None:
    raw = {"name": "x", "baselines": dict.fromkeys(range(200_000), {"crown": ["A1"]})}
    with pytest.raises(ConfigError, match="baselines: 200,000 sensor sets"):
        parse_config(raw)


def test_a_300_character_name_is_refused_before_results_exist(workdir: Path, capsys) -> None:
    path = write_study(workdir, tiny_spec(name="n" * 300))
    line = refused(capsys, [str(path)])
    assert line.startswith(f"placement: error: name: 300 characters, over the {LIMITS['name_chars']} limit (it names the results folder)")
    assert len(line) < 200
    assert not (workdir / "results").exists()


@pytest.mark.parametrize(
    ("where", "value"),
    [
        (("data", "design"), {"name": "paper", "n": LIMITS["design_n"] + 1}),
        (("data", "n_samples"), LIMITS["n_samples"] + 1),
        (("sensitivity", "n_nodes"), LIMITS["n_nodes"] + 1),
    ],
)
def test_sizes_that_would_blow_up_the_run_are_refused(where: tuple[str, str], value: object) -> None:
    raw: dict = {"name": "x", where[0]: {where[1]: value}}
    with pytest.raises(ConfigError, match=r"over the [\d,]+ limit; lower it"):
        parse_config(raw)


def test_error_messages_show_a_short_preview_of_long_values() -> None:
    long_type = "z" * 100_000
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", "space": {"types": [long_type]}})
    message = str(info.value)
    assert message.startswith("space.types: unknown sensor type 'zzz") and "(100,000 characters)" in message
    assert len(message) < 250
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", "search": {"n_trials": list(range(100_000))}})
    assert len(str(info.value)) < 250 and "100,000 items" in str(info.value)
    with pytest.raises(ConfigError) as info:
        parse_config({"name": "x", "baselines": {"k" * 5_000: {"crown": ["A9"]}}})
    assert len(str(info.value)) < 250


# ----------------------------------------------------------------------- outputs


def test_out_on_a_folder_of_someone_elses_files_is_refused_and_left_alone(workdir: Path, capsys) -> None:
    theirs = workdir / "thesis"
    theirs.mkdir()
    (theirs / "chapter1.tex").write_text("\\section{Intro}\n")
    (theirs / "data.csv").write_text("a,b\n1,2\n")
    study = write_study(workdir, tiny_spec())
    before = snapshot(workdir)
    line = refused(capsys, [str(study), "--out", str(theirs)])
    assert line == (
        f"placement: error: results folder {theirs} holds files placement did not write ('chapter1.tex', 'data.csv'); "
        "choose another folder with --out (or report.out): a new or empty one, or a results folder of placement's"
    )
    assert snapshot(workdir) == before


def test_out_on_an_existing_file_is_one_line(workdir: Path, capsys) -> None:
    target = workdir / "notes.txt"
    target.write_text("mine\n")
    line = refused(capsys, [str(write_study(workdir, tiny_spec())), "--out", str(target)])
    assert line == f"placement: error: results folder {target} is a file, not a folder; choose another folder with --out (or report.out)"
    assert target.read_text() == "mine\n"


def test_out_under_a_file_is_one_line(workdir: Path, capsys) -> None:
    (workdir / "notes.txt").write_text("mine\n")
    line = refused(capsys, [str(write_study(workdir, tiny_spec())), "--out", str(workdir / "notes.txt" / "res")])
    assert "cannot be created: " in line and "notes.txt is a file, not a folder" in line


@pytest.mark.parametrize("out", ["/", "~", "/.", "~/"])
def test_report_out_on_the_root_or_home_is_refused_at_validation(out: str) -> None:
    with pytest.raises(ConfigError, match=r"^report\.out: .* is the (root of the file system|home folder itself)"):
        parse_config({"name": "x", "report": {"out": out}}, check_data=False)


def test_out_on_the_root_is_refused_before_anything(workdir: Path, capsys) -> None:
    line = refused(capsys, [str(write_study(workdir, tiny_spec())), "--out", "/"])
    assert line.startswith("placement: error: --out: '/' is the root of the file system")


def test_a_long_folder_name_in_out_is_one_line(workdir: Path, capsys) -> None:
    line = refused(capsys, [str(write_study(workdir, tiny_spec())), "--out", str(workdir / ("d" * 300))])
    assert "is longer than the 255 bytes the file system holds" in line
    assert sorted(p.name for p in workdir.iterdir()) == ["study.yaml"]


def _readonly_command(folder: Path, argv: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run the CLI with ``folder`` read-only: chmod for a user, a private read-only mount for root."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cli = [sys.executable, "-m", "placement.run", *argv]
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            return subprocess.run(cli, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
        finally:
            folder.chmod(0o755)
    # root ignores permissions: mount a read-only tmpfs over the folder, in a mount
    # namespace of the child's own (nothing changes for the rest of the machine).
    unshare = shutil.which("unshare")
    mount_ro = [str(unshare), "--mount", "sh", "-c", 'mount -t tmpfs -o ro tmpfs "$0" && exec "$@"', str(folder)]
    if unshare is None or subprocess.run([*mount_ro, "true"], capture_output=True).returncode != 0:
        pytest.skip("running as root without mount namespaces (unshare --mount): no way to make a read-only folder here")
    return subprocess.run([*mount_ro, *cli], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("storage", [None, "memory"])
def test_a_read_only_results_folder_is_found_before_the_search(workdir: Path, storage: str | None) -> None:
    folder = workdir / "ro"
    folder.mkdir()
    study = write_study(workdir, tiny_spec())
    argv = [str(study), "--out", str(folder / "res"), "--no-progress"] + (["--storage", storage] if storage else [])
    proc = _readonly_command(folder, argv, workdir)
    line = assert_one_line_error(proc)
    assert line.startswith(f"placement: error: results folder {folder / 'res'} cannot be created in {folder}: ")
    assert line.split(": ")[-1].split(";")[0] in ("read-only file system", "permission denied")
    assert "storage" not in line
    assert "data:" not in proc.stderr  # refused before the data was simulated
    assert not (folder / "res").exists()


def test_a_read_only_existing_results_folder_names_the_cause(workdir: Path) -> None:
    folder = workdir / "res"
    folder.mkdir()
    proc = _readonly_command(folder, [str(write_study(workdir, tiny_spec())), "--out", str(folder)], workdir)
    line = assert_one_line_error(proc)
    assert line.startswith(f"placement: error: results folder {folder} is not writable: ")
    assert "read-only file system" in line or "permission denied" in line


def test_results_folder_rule(tmp_path: Path) -> None:
    new = tmp_path / "a" / "b"
    outputs.check_results_dir(new)  # new: fine, and nothing created by the check
    assert not (tmp_path / "a").exists()
    assert outputs.prepare_results_dir(new) is True and (new / outputs.MARKER).is_file()
    (new / "notes.txt").write_text("the user's own, beside the results\n")
    outputs.check_results_dir(new)  # placement's (marker): fine
    assert outputs.prepare_results_dir(new) is False
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    (legacy / "trials.csv").write_text("number\n")
    outputs.check_results_dir(legacy)  # written by a version before the marker
    outputs.prepare_results_dir(legacy)
    assert (legacy / outputs.MARKER).is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    outputs.check_results_dir(empty)
    other = tmp_path / "other"
    other.mkdir()
    for i in range(5):
        (other / f"f{i}.txt").write_text("x")
    with pytest.raises(ConfigError, match=r"holds files placement did not write \('f0.txt', 'f1.txt', 'f2.txt' and 2 more\)"):
        outputs.check_results_dir(other)
    outputs.discard_results_dir(new)  # not only the marker: kept
    assert new.exists()
    fresh = tmp_path / "fresh"
    outputs.prepare_results_dir(fresh)
    outputs.discard_results_dir(fresh)
    assert not fresh.exists()


def test_a_finished_run_marks_its_folder_and_may_run_there_again(workdir: Path, capsys) -> None:
    study = write_study(workdir, tiny_spec())
    out = workdir / "out"
    assert main([str(study), "--out", str(out), "--n-trials", "3", "--no-progress", "--quiet"]) == 0
    assert (out / outputs.MARKER).is_file()
    assert main([str(study), "--out", str(out), "--n-trials", "4", "--no-progress", "--quiet"]) == 0


def test_a_fault_of_the_machine_is_exit_1_in_one_line(workdir: Path, capsys, monkeypatch) -> None:
    import placement.report.summary as summary

    def disk_full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "summary.md")

    monkeypatch.setattr(summary, "write_summary", disk_full)
    out = workdir / "out"
    status = main([str(write_study(workdir, tiny_spec())), "--out", str(out), "--n-trials", "2", "--storage", "memory", "--no-progress", "--quiet"])
    err = capsys.readouterr().err
    assert status == 1
    assert err.strip() == "placement: error: the machine failed the run: No space left on device (summary.md); --debug shows the traceback"
    assert sorted(p.name for p in out.iterdir()) == [outputs.MARKER]  # no half report


# ------------------------------------------------------------------- budget, max_mre


def test_a_budget_below_the_cheapest_set_is_refused(workdir: Path, capsys) -> None:
    # tiny.yaml: accelerometers (25 + 10 per axis) and displacement sensors: 35 € at least
    path = write_study(workdir, tiny_spec(search={"n_trials": 3, "budget": 20}))
    line = refused(capsys, [str(path)])
    assert line == (
        "placement: error: search.budget: 20 € is below the cheapest sensor set of the space (one 1-axis accelerometer at sidewall_l, 35 €), "
        "so no trial can be feasible; raise it to at least 35 or widen space"
    )
    assert not (workdir / "results").exists()


def test_the_cheapest_set_follows_the_allowed_axes_and_overrides() -> None:
    raw = {"name": "x", "space": {"types": ["displacement"], "axes": {"displacement": ["12"]}}, "search": {"budget": 100}}
    with pytest.raises(ConfigError, match=r"one 2-axis displacement at rim_l, 120 €"):
        parse_config(raw | {"baselines": {}})
    cheap = raw | {"baselines": {}, "sensors": {"displacement": {"unit_cost": 10, "axis_cost": 5}}}
    assert parse_config(cheap).search.budget == 100  # 20 € now


def test_an_implausible_max_mre_is_warned_before_the_search(workdir: Path, capsys) -> None:
    path = write_study(workdir, tiny_spec(search={"n_trials": 2, "max_mre": 0.001}))
    # Every trial infeasible: the front is empty, exit 3 (issue 22).
    assert main([str(path), "--out", str(workdir / "out"), "--storage", "memory", "--no-progress"]) == 3
    err = capsys.readouterr().err
    warning = (
        "placement: warning: search.max_mre: 0.001 % is below 0.01 %, which no set reaches, so every trial will be infeasible; "
        "it is in per cent (5 = 5 %), did you mean 0.1?"
    )
    assert warning in err.splitlines()
    assert err.index(warning) < err.index("search:")
    assert config_warnings(parse_config(tiny_spec(search={"max_mre": 5.0}))) == []


# ------------------------------------------------------------------ properties

_SCHEMA_WORDS = [
    "name", "description", "seed", "targets", "data", "source", "design", "n", "n_samples", "path", "sensitivity",
    "inputs", "distribution", "uniform", "low", "high", "sensors", "accelerometer", "unit_cost", "space", "positions",
    "types", "axes", "max_count", "crown", "estimator", "evaluation", "search", "budget", "max_mre", "n_trials",
    "sampler", "baselines", "report", "out", "figures", "A1", "U3", "sidewall_r", "paper",
]  # fmt: skip

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(_SCHEMA_WORDS),
    st.text(max_size=20),
)
_keys = st.one_of(st.sampled_from(_SCHEMA_WORDS), st.text(max_size=10), st.integers(min_value=-5, max_value=5))
_trees = st.recursive(_scalars, lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(_keys, inner, max_size=5)), max_leaves=25)

_yaml_tokens = st.sampled_from(
    ["name: x\n", "search:\n", "  ", "- ", ": ", "&a ", "*a", "[", "]", "{", "}", ", ", "!!int ", "!!timestamp ", "!!binary ",
     "!!python/object:os.system ", "<<: ", "? ", "|\n", "'", '"', "#", "\t", "\n", "2020-13-45", "0x", "1e999", "~", "...\n", "---\n"]
)  # fmt: skip


def _only_user_errors(call) -> None:
    try:
        call()
    except (ConfigError, DataError) as exc:
        assert "\n" not in str(exc).strip() and len(str(exc)) < 1_000, str(exc)[:2000]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400))
def test_random_bytes_give_only_user_errors(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "random.yaml"
    path.write_bytes(data)
    _only_user_errors(lambda: load_config(path))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tokens=st.lists(st.one_of(_yaml_tokens, st.text(alphabet=string.printable, max_size=8)), max_size=40))
def test_random_yaml_text_gives_only_user_errors(tmp_path: Path, tokens: list[str]) -> None:
    path = tmp_path / "random.yaml"
    path.write_text("".join(tokens), encoding="utf-8")
    _only_user_errors(lambda: load_config(path))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tree=_trees)
def test_random_yaml_documents_give_only_user_errors(tmp_path: Path, tree: object) -> None:
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(tree), encoding="utf-8")
    _only_user_errors(lambda: load_config(path))


@settings(max_examples=200, deadline=None)
@given(tree=st.dictionaries(_keys, _trees, max_size=6))
def test_random_structures_give_only_user_errors_from_parse_config(tree: dict) -> None:
    _only_user_errors(lambda: parse_config({"name": "x", **tree}))
