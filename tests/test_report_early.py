"""Search-independent figures drawn ahead in a child process: the same files, no leftovers."""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import warnings
from pathlib import Path

import pytest

from placement.config import parse_config
from placement.errors import SensitivityWarning
from placement.report.early import EarlyFigures, ForkedFigures, draw_search_independent
from placement.sensitivity import sensitivity_map
from placement.tire import TireModel


@pytest.fixture(scope="module")
def study():
    config = parse_config({"name": "early", "report": {"signals": False}}, check_data=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensitivityWarning)
        smap = sensitivity_map(TireModel(), n_samples=256)
    return config, smap


#: Where the child is forked; elsewhere the figures are drawn at collect time (tested below too).
forks = pytest.mark.skipif(
    not (sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()), reason="figures are forked ahead on Linux only"
)


def _names(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


@forks
def test_child_draws_what_the_report_would(study, tmp_path: Path):
    config, smap = study
    here = tmp_path / "here"
    here.mkdir()
    notes_here: list[str] = []
    draw_search_independent(config, smap, None, here, notes_here, debug=True)
    ahead = tmp_path / "ahead"
    ahead.mkdir()
    notes: list[str] = []
    with EarlyFigures(config, smap, None) as early:
        assert early._process is not None  # Linux: forked
        folder = early._folder
        early.collect(ahead, notes)
    assert _names(ahead) == _names(here) and _names(here)  # sensitivity_S.png and one per input
    assert notes == notes_here == []
    assert not folder.exists()  # its temporary folder is gone


@forks
def test_a_killed_child_is_replaced_by_drawing_in_process(study, tmp_path: Path):
    config, smap = study
    early = EarlyFigures(config, smap, None)
    early.start()
    early._process.kill()
    notes: list[str] = []
    early.collect(tmp_path, notes)
    assert "sensitivity_S.png" in _names(tmp_path)
    assert early._folder is None


@forks
def test_leaving_early_stops_the_child_and_cleans_up(study):
    config, smap = study
    with pytest.raises(KeyboardInterrupt):
        with EarlyFigures(config, smap, None) as early:
            process, folder = early._process, early._folder
            raise KeyboardInterrupt
    process.join(5)
    assert not process.is_alive()
    assert not folder.exists()


def test_no_figures_no_child(study, tmp_path: Path):
    config, smap = study
    config = config.model_copy(update={"report": config.report.model_copy(update={"figures": False})})
    with EarlyFigures(config, smap, None) as early:
        assert early._process is None
        early.collect(tmp_path, [])
    assert _names(tmp_path) == []


def test_debug_draws_in_process(study, tmp_path: Path):
    """With --debug a figure's error must surface, so nothing is drawn ahead."""
    config, smap = study
    with EarlyFigures(config, smap, None, debug=True) as early:
        assert early._process is None
        early.collect(tmp_path, [], debug=True)
    assert "sensitivity_S.png" in _names(tmp_path)


def _pid_figure(folder: Path, notes: list[str], debug: bool) -> None:
    """A stand-in figure: which process drew it, and a note."""
    (folder / "who.txt").write_text(str(os.getpid()), encoding="utf-8")
    notes.append("figure x not drawn: a note from the drawing")


@forks
def test_forked_figures_are_drawn_in_another_process_with_their_notes(tmp_path: Path):
    notes: list[str] = []
    with ForkedFigures(_pid_figure) as front:
        front.collect(tmp_path, notes)
    assert int((tmp_path / "who.txt").read_text(encoding="utf-8")) != os.getpid()
    assert notes == ["figure x not drawn: a note from the drawing"]


def test_forked_figures_unwanted_or_debug_draw_in_process_or_not_at_all(tmp_path: Path):
    notes: list[str] = []
    with ForkedFigures(_pid_figure, debug=True) as front:
        assert front._process is None
        front.collect(tmp_path, notes, debug=True)
    assert int((tmp_path / "who.txt").read_text(encoding="utf-8")) == os.getpid()
    (tmp_path / "who.txt").unlink()
    with ForkedFigures(_pid_figure, wanted=False) as front:
        front.collect(tmp_path, notes)
    assert not (tmp_path / "who.txt").exists() and len(notes) == 1
