"""Where a study's results go: checks on the results folder before anything runs.

A results folder must be one of

- **new** (it does not exist yet; its parent folders are created),
- **empty**, or
- **placement's**: it holds the marker file ``.placement`` that placement writes
  when it creates or first uses a results folder, or, for folders written by
  versions before the marker, one of ``study.db``, ``study.journal``,
  ``trials.csv`` or ``summary.md`` (the marker is added on the next run).

Anything else (a folder of someone else's files, a file, the filesystem root, the
home folder) is refused with one line saying why, and so is a folder that cannot
be written (read-only, permission denied, a file in the way, a name the file
system cannot hold) — before the data is simulated, so a refused run costs
nothing and writes nothing.

This module is a leaf: it imports nothing of placement but the errors.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import tempfile
from pathlib import Path

from .errors import ConfigError

__all__ = ["MARKER", "LEGACY_FILES", "check_out_path", "check_results_dir", "prepare_results_dir", "discard_results_dir", "marker_study"]

#: The file that marks a folder as a placement results folder.
MARKER = ".placement"

#: Files that earlier versions (before the marker) wrote in every results folder.
LEGACY_FILES: tuple[str, ...] = ("study.db", "study.journal", "trials.csv", "summary.md")

_MARKER_TEXT = "This folder holds the results of a placement study; placement may write into it.\n"
#: The marker's line naming the folder's study (one study per results folder).
_STUDY_LINE = "study: "
_FIX = "choose another folder with --out (or report.out)"


def _shown(text: str, limit: int = 80) -> str:
    """``repr(text)`` cut to ``limit`` characters: a path in a message may be user input of any length."""
    return repr(text) if len(text) <= limit else f"{text[:limit]!r}… ({len(text):,} characters)"


def _name_max(folder: Path) -> int:
    """Longest file name (bytes) the file system of ``folder`` holds; 255 where unknown."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def check_out_path(out: str | Path, key: str = "report.out") -> None:
    """Refuse a results path that names the filesystem root or the home folder itself.

    A pure check on the path (nothing on disk is touched), done when the study
    file is validated and when ``--out`` overrides it.

    Parameters
    ----------
    out : path
        ``report.out`` or ``--out`` as given (``~`` is expanded).
    key : str
        The key or option named in the message.

    Raises
    ------
    ConfigError
        The path is empty, the root of a file system or the user's home folder.
    """
    text = str(out)
    if not text.strip():
        raise ConfigError(f"{key}: must name a folder, got an empty path; e.g. results/my_study")
    if "\x00" in text:
        raise ConfigError(f"{key}: a folder name cannot contain a NUL character; e.g. results/my_study")
    try:
        resolved = Path(text).expanduser().resolve()
        home = Path.home().resolve()
    except (OSError, RuntimeError) as exc:  # a symlink loop, an unknown ~user
        raise ConfigError(f"{key}: {_shown(text)} cannot be resolved ({exc.__class__.__name__}); give a plain folder path") from None
    if resolved == Path(resolved.anchor):
        raise ConfigError(f"{key}: {_shown(text)} is the root of the file system; give the study a folder of its own, e.g. results/my_study")
    if resolved == home:
        raise ConfigError(f"{key}: {_shown(text)} is the home folder itself; give the study a folder of its own, e.g. ~/results/my_study")


def _nearest_existing(path: Path) -> Path:
    """``path`` or its closest ancestor that exists (the folder a mkdir would write in)."""
    here = path
    while not os.path.lexists(here) and here != here.parent:
        here = here.parent
    return here


def _strerror(exc: OSError) -> str:
    return os.strerror(exc.errno).lower() if exc.errno else str(exc)


def _probe_writable(folder: Path, path: Path) -> None:
    """Create and delete a file in ``folder``: the only test that root and read-only mounts answer truly."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".placement-probe-", dir=folder)
    except OSError as exc:
        if folder == path:
            raise ConfigError(f"results folder {path} is not writable: {_strerror(exc)}; {_FIX}, or fix its permissions") from None
        raise ConfigError(f"results folder {path} cannot be created in {folder}: {_strerror(exc)}; {_FIX}") from None
    os.close(fd)
    os.unlink(probe)


def _foreign_entries(folder: Path) -> list[str] | None:
    """None when ``folder`` is empty or placement's; else a few of the names that make it someone else's."""
    names = sorted(os.listdir(folder))
    # A storage file's companions (its lock, a file moved aside as corrupt, a torn tail kept) are placement's too.
    ours = tuple(f"{n}." for n in ("study.db", "study.journal"))
    if not names or MARKER in names or any(n in names for n in LEGACY_FILES) or any(n.startswith(ours) for n in names):
        return None
    return names


def marker_study(path: str | Path) -> str | None:
    """The study name the marker of results folder ``path`` records, or None (no marker, or an older one)."""
    try:
        text = (Path(path) / MARKER).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith(_STUDY_LINE):
            try:
                name = json.loads(line[len(_STUDY_LINE):])
            except ValueError:
                return None
            return name if isinstance(name, str) else None
    # A marker of an older version: the copy of the study file the reports keep names it.
    try:
        import yaml

        copy = Path(path) / "study.yaml"
        if copy.is_file() and copy.stat().st_size <= 1 << 20:
            name = (yaml.safe_load(copy.read_text(encoding="utf-8")) or {}).get("name")
            return name if isinstance(name, str) else None
    except Exception:  # noqa: BLE001 - an unreadable copy names no study
        return None
    return None


def check_results_dir(path: str | Path, *, study: str | None = None, fresh: bool = False) -> None:
    """Refuse a results folder placement must not or cannot write, before anything runs.

    Parameters
    ----------
    path : path
        The results folder (``StudyConfig.results_dir()``).
    study : str, optional
        The study's name: a folder whose marker names another study is refused
        (a results folder holds one study), unless ``fresh``.
    fresh : bool
        ``--fresh``: the folder may be taken over by this study.

    Raises
    ------
    ConfigError
        One line saying why: a file is in the way, the folder holds files placement
        did not write, a folder name is longer than the file system holds, or the
        folder (or the one it would be created in) is not writable.
    """
    path = Path(path)
    check_out_path(path, "results folder")
    existing = _nearest_existing(path)
    if existing == path and not path.is_dir():
        raise ConfigError(f"results folder {path} is a file, not a folder; {_FIX}")
    if existing != path:
        if not existing.is_dir():
            raise ConfigError(f"results folder {path} cannot be created: {existing} is a file, not a folder; {_FIX}")
        limit = _name_max(existing)
        for part in path.relative_to(existing).parts:
            if len(os.fsencode(part)) > limit:
                raise ConfigError(f"results folder: the name {_shown(part, 40)} is longer than the {limit} bytes the file system holds; {_FIX}")
    else:
        try:
            foreign = _foreign_entries(path)
        except OSError as exc:
            raise ConfigError(f"results folder {path} cannot be read: {_strerror(exc)}; {_FIX}") from None
        if foreign is not None:
            shown = ", ".join(_shown(n, 40) for n in foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
            raise ConfigError(
                f"results folder {path} holds files placement did not write ({shown}); "
                f"{_FIX}: a new or empty one, or a results folder of placement's"
            )
        owner = marker_study(path)
        if study is not None and owner is not None and owner != study and not fresh:
            raise ConfigError(
                f"results folder {path} holds the study {owner!r}, not {study!r}; "
                f"give this study its own folder with --out, or rerun with --fresh to replace the reports of {owner!r} there"
            )
    _probe_writable(existing, path)


def prepare_results_dir(path: str | Path, *, study: str | None = None) -> bool:
    """Check ``path`` (:func:`check_results_dir`), create it and write the marker.

    ``study`` is recorded in the marker (the folder then holds that study; the
    caller has refused another one, or was told ``--fresh``).

    Returns
    -------
    bool
        True when the folder was created by this call (so a failure right after
        may remove it again with :func:`discard_results_dir`).

    Raises
    ------
    ConfigError
        As :func:`check_results_dir`, or the folder cannot be created.
    """
    path = Path(path)
    check_results_dir(path, study=study, fresh=True)
    made = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
        marker = path / MARKER
        text = _MARKER_TEXT + (f"{_STUDY_LINE}{json.dumps(study)}\n" if study is not None else "")
        if not marker.exists() or (study is not None and marker_study(path) != study):
            marker.write_text(text, encoding="utf-8")
    except OSError as exc:
        reason = "not writable" if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS) else "cannot be created"
        raise ConfigError(f"results folder {path} {reason}: {_strerror(exc)}; {_FIX}") from None
    return made


def discard_results_dir(path: str | Path) -> None:
    """Remove a results folder :func:`prepare_results_dir` just created, if it holds only the marker."""
    path = Path(path)
    try:
        if sorted(os.listdir(path)) in ([], [MARKER]):
            shutil.rmtree(path)
    except OSError:
        pass  # best effort: the run is failing already, with its own message
