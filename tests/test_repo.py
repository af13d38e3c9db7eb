"""Checks of the repository itself: the README quick start and CI stay in step."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", quick, flags=re.S)]


def test_readme_quick_start_has_install_run_and_test_commands() -> None:
    commands = _readme_commands()
    assert any("pip install" in c and "python -m placement.run studies/default.yaml" in c for c in commands)
    assert any("pip install" in c and "python -m pytest" in c for c in commands)


def test_ci_runs_the_readme_test_command_verbatim() -> None:
    test_command = next(c for c in _readme_commands() if "python -m pytest" in c)
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in ci_lines


def test_results_folder_holds_only_its_readme_and_gitignore() -> None:
    ignore = (ROOT / "results" / ".gitignore").read_text().split()
    assert ignore == ["*", "!README.md", "!.gitignore"]


def test_the_variant_studies_differ_from_the_default_study_only_where_they_say() -> None:
    """studies/nominal.yaml and studies/power.yaml are default.yaml with a few keys changed: the README compares them."""
    from placement.config import load_config

    def flat(path: Path) -> dict:
        config = load_config(path)
        dump = config.model_dump(exclude={"name": True, "description": True, "data": {"tires"}})
        dump["tire_line"] = config.data.tire_line()  # the tires as resolved: written out or by default
        return dump

    default = flat(ROOT / "studies" / "default.yaml")
    changed = {
        "nominal.yaml": {("tire_line",)},
        "power.yaml": {("space", "sample_rates"), ("search", "max_power_uW")},
    }
    for name, expected in changed.items():
        other = flat(ROOT / "studies" / name)
        found = {(k,) for k in default if not isinstance(default[k], dict) and default[k] != other[k]}
        found |= {(k, j) for k in default if isinstance(default[k], dict) for j in default[k] if default[k][j] != other[k][j]}
        assert found == expected, name
