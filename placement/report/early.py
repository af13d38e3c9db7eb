"""Figures drawn in a child process while the parent works on.

The sensitivity maps (the paper's Figures 7-8, one file per input) and the signal
sweeps (Figures 9-12) need only the MDRM map and the tire, both known before the
first trial; drawing them takes seconds of one core that the search, which waits
on LAPACK and storage, does not fully use.  :class:`EarlyFigures` forks a child
that draws them into a private temporary folder; :meth:`ForkedFigures.collect`
waits for it and moves the files into the report being written.  The front's own
figures (cost against error, positions and types on the front) are drawn the same
way, by a :class:`ForkedFigures` started once the front is known, while the parent
refits the front for its robustness columns.  Where fork is not available (macOS
and Windows start processes by spawning, which would pickle the whole study), or
the child failed, the same figures are drawn in-process at collect time, so the
report is the same either way.
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing as mp
import os
import shutil
import tempfile
import traceback
import warnings
from pathlib import Path
from typing import Any, Callable

from ..errors import PlacementWarning

__all__ = ["EarlyFigures", "ForkedFigures", "draw_search_independent", "try_figure"]

_NOTES = "notes.json"


def try_figure(what: str, fn: Any, notes: list[str], *, debug: bool) -> None:
    """``fn()``; a figure that fails is a line in ``notes`` (raised with ``debug``), never the study's end."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            fn()
    except Exception as exc:  # a figure must not cost the engineer the study
        if debug:
            raise
        notes.append(f"figure {what} not drawn: {exc.__class__.__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
        traceback.clear_frames(exc.__traceback__)


def draw_search_independent(config: Any, smap: Any, signals: Any, folder: Path, notes: list[str], *, debug: bool) -> None:
    """The sensitivity maps and the signal sweeps into ``folder``; a figure that fails is noted.

    Parameters
    ----------
    config : StudyConfig
    smap : SensitivityMap
        The study's 21-area map.
    signals : Signals
        The study's data (drawn as they are for a dataset study; the embedded
        model simulates its own pure-slip sweeps).
    folder : Path
        Existing folder; ``signals/`` is made inside it.
    notes : list of str
        Receives one line per figure not drawn.
    debug : bool
        Raise a figure's error instead of noting it.
    """

    def attempt(what: str, fn: Any) -> None:
        try_figure(what, fn, notes, debug=debug)

    def sensitivity() -> None:
        from .sensitivity import plot_sensitivity

        # First-order index of the targets' main driving inputs (the paper's Figures 7-8),
        # which is what the feature selection reads; then every input's map, one file each.
        main_inputs = [config.sensitivity.driving_inputs[f][0] for f in config.targets if config.sensitivity.driving_inputs.get(f)]
        inputs = [i for i in dict.fromkeys(main_inputs) if i in config.sensitivity.inputs] or None
        plot_sensitivity(smap, folder / "sensitivity_S.png", value="S", inputs=inputs, title=f"{config.name}: first-order MDRM index S")
        for name in config.sensitivity.inputs:
            plot_sensitivity(smap, folder / f"sensitivity_S_{name}.png", value="S", inputs=[name], title=f"{config.name}: first-order MDRM index S of {name}")

    attempt("sensitivity", sensitivity)
    if config.report.signals:

        def signal_figures() -> None:
            from .signals import plot_signals

            # The paper's Figures 9-12 need pure slip sweeps: the model simulates them;
            # a dataset is drawn as it is (its sweep rows, if it has them).
            if config.data.source == "model":
                from ..tire import TireModel

                source: Any = TireModel()
            else:
                source = signals
            plot_signals(source, path=folder / "signals")

        attempt("signals", signal_figures)


#: ``draw(folder, notes, debug)``: draws into an existing folder, one line in ``notes`` per figure not drawn.
Draw = Callable[[Path, list[str], bool], None]


def _child(draw: Draw, folder: str, parent: int | None = None) -> None:
    if parent is not None:
        from ..lifeline import die_with_parent

        die_with_parent(parent)  # lifeline: a killed launcher takes its figures child with it
    code = 0
    notes: list[str] = []
    try:
        draw(Path(folder), notes, False)
        (Path(folder) / _NOTES).write_text(json.dumps(notes), encoding="utf-8")
    except BaseException:  # the parent draws them itself
        code = 1
    os._exit(code)  # no atexit handlers of the parent's libraries in a forked child


class ForkedFigures:
    """Figures drawn ahead in a forked child; drawn in-process at collect time where that is not possible.

    Parameters
    ----------
    draw : callable
        ``draw(folder, notes, debug)`` (:data:`Draw`); in the child it runs on a
        copy of the parent's memory, so it needs no pickling.
    wanted : bool
        Whether the study draws figures at all (``report.figures``).
    debug : bool
        Draw in-process at collect time, so that a figure's error is raised.

    Notes
    -----
    Use as a context manager around the work it overlaps and the report, so that
    an interrupted study stops the child and leaves no temporary folder behind.
    """

    def __init__(self, draw: Draw, *, wanted: bool = True, debug: bool = False) -> None:
        self.draw, self._wanted, self.debug = draw, bool(wanted), debug
        self._folder: Path | None = None
        self._process: Any = None

    def __enter__(self) -> "ForkedFigures":
        self.start(debug=self.debug)
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def wanted(self) -> bool:
        """Whether the study draws figures at all (``report.figures``)."""
        return self._wanted

    def start(self, *, debug: bool = False) -> None:
        """Fork the child (Linux); elsewhere, without figures or with ``debug``, do nothing until :meth:`collect`."""
        from ..fitting import can_fork

        if not self.wanted or debug or not can_fork():
            return
        self._folder = Path(tempfile.mkdtemp(prefix="placement-figures-"))
        try:
            self._process = mp.get_context("fork").Process(target=_child, args=(self.draw, str(self._folder), os.getpid()), daemon=True)
            self._process.start()
        except OSError:  # no process to spare: drawn at collect time
            self._process = None

    def collect(self, into: Path, notes: list[str], *, debug: bool = False) -> None:
        """The figures in ``into``: the child's, or drawn here if it did not finish them."""
        if not self.wanted:
            return
        done = False
        if self._process is not None and self._folder is not None:
            self._process.join()
            marker = self._folder / _NOTES
            if self._process.exitcode == 0 and marker.is_file():
                notes.extend(json.loads(marker.read_text(encoding="utf-8")))
                marker.unlink()
                for item in self._folder.iterdir():
                    shutil.move(str(item), str(into / item.name))
                done = True
            self._process = None
        if not done:
            self.draw(into, notes, debug)
        self.close()

    def close(self) -> None:
        """Stop a child still drawing and remove its folder."""
        if self._process is not None:
            with contextlib.suppress(Exception):
                self._process.terminate()
                self._process.join(5)
            self._process = None
        if self._folder is not None:
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None


class EarlyFigures(ForkedFigures):
    """The search-independent figures of a study (:func:`draw_search_independent`), drawn ahead.

    Parameters
    ----------
    config, smap, signals
        As for :func:`draw_search_independent`.
    debug : bool
        Draw in-process at collect time, so that a figure's error is raised.
    """

    def __init__(self, config: Any, smap: Any, signals: Any, *, debug: bool = False) -> None:
        self.config, self.smap, self.signals = config, smap, signals

        def draw(folder: Path, notes: list[str], debug: bool) -> None:
            draw_search_independent(config, smap, signals, folder, notes, debug=debug)

        super().__init__(draw, wanted=bool(config.report.figures), debug=debug)
