"""Where a study lives: storage URLs, locks between workers, recovery of lost trials.

Kinds of storage (:func:`resolve`)

``memory``
    Nothing kept; one process only.
``journal``
    An optuna journal file (``journal:///abs/path``, ``journal:rel/path`` or a path
    ending in ``.journal``): the default (``results/<name>/study.journal``), for
    one worker or several processes of one machine.  A run with one worker is
    the file's only writer (it holds the session lock) and writes it in batches
    (:class:`BufferedJournal`: one append per finished trial); several workers
    append log by log.  ``optuna-dashboard results/<name>/study.journal`` reads it.
``sqlite``
    ``sqlite:///path.db``: one worker only (and the storage of a study folder that
    already holds a ``study.db`` from an older run, so that it resumes).  SQLite
    serialises writers and answers "database is locked" under load (optuna
    issues #820, #4994), and costs a transaction per storage call.
``rdb``
    Any other SQLAlchemy URL (``postgresql+psycopg2://user@host/db``): workers on
    many machines, with heartbeats so that a trial of a worker that died is
    failed and retried by the others.

Locks (:class:`StudyLock`)
    One exclusive lock per study serialises the short critical sections that
    must be atomic across workers: creating the schema and the study (two
    workers racing to create PostgreSQL tables otherwise crash with
    ``UniqueViolation``), claiming a trial against the trial budget, and
    claiming a configuration for evaluation.  PostgreSQL: a transaction-level
    advisory lock; MySQL/MariaDB: ``GET_LOCK``; files: ``fcntl.flock`` on a
    sibling ``.placement-claim.lock`` file.  All are released by the operating
    system or the server when the holder dies, so a killed worker cannot wedge
    the others.

Lost trials
    A worker killed mid-trial leaves its trial RUNNING.  On RDB storage its
    heartbeat stops and the other workers fail it after the grace period
    (``RetryHeartbeatStaleTrialCallback`` enqueues the same parameters again).
    Journal and SQLite files have no heartbeats, so a run holds a *session*
    lock on the file (:class:`SessionLock`): while it is held no other run uses
    the file, hence every RUNNING trial not owned by a live worker of this
    session is lost, and :func:`fail_lost_trials` fails and retries it.

Passwords
    :func:`mask_url` is the only form of a URL that may be logged or written
    into a report; :func:`redact` removes a password from any text (an
    exception message).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import re
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Literal

import optuna
from optuna.storages.journal import BaseJournalBackend, JournalFileBackend
from optuna.trial import FrozenTrial, TrialState

from . import optuna_compat as compat
from .errors import ConfigError, StorageFault

__all__ = [
    "StorageSpec",
    "resolve",
    "pid_alive",
    "mask_url",
    "redact",
    "open_storage",
    "StudyLock",
    "SessionLock",
    "fail_lost_trials",
    "retried_numbers",
    "dispose",
    "flush",
    "discard_pending",
    "storage_fault",
    "BufferedJournal",
    "ATTR_WORKER",
    "ATTR_CLAIM",
    "DEFAULT_HEARTBEAT_S",
    "check_storage",
    "load_check",
    "set_aside",
    "repair_torn_tail",
]

Kind = Literal["memory", "sqlite", "journal", "rdb"]

#: Trial system attribute naming the worker that runs it (``host:pid:serial``).
ATTR_WORKER = "placement:worker"
#: Trial system attribute: the configuration key the trial is evaluating.
ATTR_CLAIM = "placement:claim"
#: Heartbeat interval of RDB workers (s); the grace period is three of them.
DEFAULT_HEARTBEAT_S = 20
_JOURNAL_SUFFIXES = (".journal", ".jsonl")


# --------------------------------------------------------------------------- URLs


def mask_url(url: str) -> str:
    """The URL with its password replaced by ``***`` (safe for logs and reports).

    Parameters
    ----------
    url : str
        A SQLAlchemy URL, a ``journal:`` URL, a path or ``memory``.

    Returns
    -------
    str
        ``postgresql+psycopg2://user:***@host:5432/db``; URLs without a password
        unchanged.  Passwords given as query parameters (``?password=…``) are
        masked too.
    """
    if "://" not in url:
        return url
    try:
        from sqlalchemy.engine import make_url

        u = make_url(url)
        if u.query:
            q = {k: ("***" if k.lower() in ("password", "passwd", "pwd") else v) for k, v in u.query.items()}
            u = u.set(query=q)
        text = u.render_as_string(hide_password=True)
        return text.replace("%2A%2A%2A", "***")
    except Exception:  # not parseable by SQLAlchemy: hide everything between scheme and '@'
        scheme, rest = url.split("://", 1)
        netloc, sep, tail = rest.partition("/")
        if "@" in netloc:
            user_pass, host = netloc.rsplit("@", 1)
            user = user_pass.split(":", 1)[0]
            netloc = f"{user}:***@{host}" if ":" in user_pass else netloc
        return f"{scheme}://{netloc}{sep}{tail}"


def _password(url: str) -> str | None:
    if "://" not in url:
        return None
    try:
        from sqlalchemy.engine import make_url

        u = make_url(url)
        pw = u.password
        for k, v in u.query.items():
            if k.lower() in ("password", "passwd", "pwd") and isinstance(v, str):
                pw = pw or v
        return str(pw) if pw else None
    except Exception:
        m = re.match(r"^[^:]+://[^:/@]*:([^@/]*)@", url)
        return m.group(1) if m else None


def redact(text: str, url: str | None) -> str:
    """``text`` with the password of ``url`` (raw and URL-quoted) replaced by ``***``."""
    pw = _password(url) if url else None
    if not pw:
        return text
    from urllib.parse import quote

    for form in {pw, quote(pw, safe="")}:
        if form:
            text = text.replace(form, "***")
    return text


@dataclass(frozen=True)
class StorageSpec:
    """A resolved storage location.

    Attributes
    ----------
    kind : {"memory", "sqlite", "journal", "rdb"}
    url : str
        The full URL (may hold a password: never log it; use ``display``).
        For a journal: the absolute file path.
    display : str
        The URL with the password masked.
    path : Path or None
        The file of a SQLite or journal storage.
    """

    kind: Kind
    url: str
    display: str
    path: Path | None = None

    @property
    def parallel(self) -> bool:
        """Whether several worker processes may share this storage."""
        return self.kind in ("journal", "rdb")

    @property
    def local_file(self) -> bool:
        """A file of this machine (SQLite, journal): one run at a time, no heartbeats."""
        return self.kind in ("sqlite", "journal")

    @property
    def dialect(self) -> str:
        """The SQLAlchemy dialect name (``postgresql``, ``mysql``, …), or the kind."""
        if self.kind != "rdb":
            return self.kind
        return self.url.split("://", 1)[0].split("+", 1)[0].lower()

    @property
    def dashboard_url(self) -> str | None:
        """What to give ``optuna-dashboard`` (password masked), or None for memory."""
        if self.kind == "memory":
            return None
        return str(self.path) if self.kind == "journal" else self.display


def resolve(url: str | None, *, results_dir: Path | str, workers: int = 1) -> StorageSpec:
    """Turn ``--storage`` / ``search.storage`` into a :class:`StorageSpec`.

    Parameters
    ----------
    url : str or None
        None for the default, ``memory``, ``journal:…`` or a ``*.journal`` path,
        ``sqlite:///…``, or any SQLAlchemy URL.
    results_dir : path
        The study's results folder (the default files go there).
    workers : int
        Worker processes that will share the storage; > 1 needs a parallel kind.

    Raises
    ------
    ConfigError
        An unknown form, or a storage that cannot take ``workers`` processes.
    """
    if workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {workers}")
    results_dir = Path(results_dir)
    if url is None or url == "":
        # A journal file, unless the folder holds a SQLite study of an older run,
        # which then resumes where it is.
        journal = (results_dir / "study.journal").resolve()
        db = (results_dir / "study.db").resolve()
        if journal.exists() or not db.exists():
            return StorageSpec("journal", str(journal), str(journal), journal)
        if workers > 1:
            raise ConfigError(
                f"--workers {workers}: {db} is a SQLite study, which parallel workers cannot share; resume it with --workers 1, or give --storage journal:///… for a new parallel study"
            )
        u = f"sqlite:///{db}"
        return StorageSpec("sqlite", u, u, db)
    url = str(url)
    if url == "memory":
        if workers > 1:
            raise ConfigError("--storage memory: not shared between processes; drop --storage (a journal file is the default for --workers) or give a journal/PostgreSQL URL")
        return StorageSpec("memory", "memory", "memory")
    if url.startswith("journal:") or ("://" not in url and url.endswith(_JOURNAL_SUFFIXES)):
        raw = url[len("journal:"):] if url.startswith("journal:") else url
        raw = raw[2:] if raw.startswith("//") else raw  # journal:///abs → /abs, journal:rel → rel
        if not raw:
            raise ConfigError("--storage journal: needs a file, e.g. journal:///data/study.journal")
        path = Path(raw).expanduser().resolve()
        return StorageSpec("journal", str(path), str(path), path)
    if "://" not in url:
        raise ConfigError(
            f"--storage {mask_url(url)!r}: not a storage URL; use sqlite:///file.db, journal:///file.journal, postgresql+psycopg2://user@host/db or memory"
        )
    if url.startswith("sqlite"):
        if workers > 1:
            raise ConfigError(
                f"--storage {mask_url(url)}: SQLite cannot take {workers} parallel workers; use a journal file (the default for --workers) or PostgreSQL"
            )
        raw = url.split(":///", 1)[1] if ":///" in url else ""
        path = Path(raw).resolve() if raw and raw != ":memory:" else None
        return StorageSpec("sqlite", url, mask_url(url), path)
    return StorageSpec("rdb", url, mask_url(url))


# ----------------------------------------------------------------------- opening


def _sqlite_pragmas(storage: optuna.storages.RDBStorage) -> None:
    """WAL and ``synchronous=NORMAL`` on every connection of a SQLite storage.

    WAL lets optuna-dashboard read the file while a run writes it, and NORMAL
    drops the fsync of every transaction (WAL stays consistent after a crash).
    """
    from sqlalchemy import event

    @event.listens_for(storage.engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:  # pragma: no cover - called by SQLAlchemy
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    storage.engine.dispose()  # the connection made while creating tables predates the pragmas


class BufferedJournal(BaseJournalBackend):
    """A journal file written in batches, for a run that is the file's only writer.

    optuna's ``JournalStorage`` appends one log line per storage call (a trial
    makes some sixty: its creation, every parameter, every attribute, its end)
    and ``JournalFileBackend`` takes a file lock and calls ``fsync`` for each one.
    Here appends wait in memory until :meth:`flush`, which writes them in one
    append (one lock, one ``fsync``); reads are served from memory, because no
    other process writes the file while the run holds its session lock
    (:class:`SessionLock`).

    What a kill costs: the logs not yet flushed.  The search engine flushes
    after every trial it finishes, so a killed run loses at most the trial it
    was running, which then never reached the file (not even as RUNNING); a
    rerun runs it again.  A flush cut short (disk full, a kill during the
    write) leaves a partial last line, which :meth:`__init__` cuts off.

    Parameters
    ----------
    path : Path
        The journal file (created if missing).
    """

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        _cut_partial_line(path)
        self._inner = JournalFileBackend(str(path))
        self._logs: list[dict[str, Any]] = list(self._inner.read_logs(0))
        self._n_written = len(self._logs)

    def read_logs(self, log_number_from: int) -> Iterable[dict[str, Any]]:
        """Logs from ``log_number_from`` on, written or not (optuna's backend interface)."""
        return list(self._logs[log_number_from:])

    def append_logs(self, logs: list[dict[str, Any]]) -> None:
        """Queue ``logs`` for the next :meth:`flush` (optuna's backend interface)."""
        self._logs.extend(logs)

    @property
    def pending(self) -> int:
        """Logs not yet in the file."""
        return len(self._logs) - self._n_written

    def flush(self) -> None:
        """Write every queued log in one append; on failure nothing counts as written.

        Raises
        ------
        OSError
            The write failed (disk full, permission); the queued logs stay queued
            but the run must stop (:func:`storage_fault`).
        """
        if not self.pending:
            return
        self._inner.append_logs(self._logs[self._n_written:])
        self._n_written = len(self._logs)

    def discard(self) -> None:
        """Forget the queued logs (the trial they describe will not be finished here)."""
        del self._logs[self._n_written:]


def _cut_partial_line(path: Path) -> None:
    """Truncate ``path`` after its last newline (a write cut short by a kill or a full disk).

    optuna's reader skips a last line without newline, but the next append would
    glue onto it and make a line no reader can parse.
    """
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return
    if size == 0:
        return
    with open(path, "rb+") as f:
        f.seek(max(0, size - 1))
        if f.read(1) == b"\n":
            return
        block = min(size, 1 << 20)
        f.seek(size - block)
        tail = f.read(block)
        keep = size - block + tail.rfind(b"\n") + 1 if b"\n" in tail else 0
        f.truncate(keep)


def flush(storage: optuna.storages.BaseStorage) -> None:
    """Write what a :class:`BufferedJournal` storage holds back; no-op for any other storage."""
    backend = getattr(storage, "_backend", None)
    if isinstance(backend, BufferedJournal):
        backend.flush()


def discard_pending(storage: optuna.storages.BaseStorage) -> None:
    """Drop what a :class:`BufferedJournal` storage holds back (a trial that will not finish)."""
    backend = getattr(storage, "_backend", None)
    if isinstance(backend, BufferedJournal):
        backend.discard()


def open_storage(
    spec: StorageSpec,
    *,
    heartbeat_interval: int | None = None,
    grace_period: int | None = None,
    max_retry: int | None = 3,
    exclusive: bool = False,
) -> optuna.storages.BaseStorage:
    """An optuna storage for ``spec``; the RDB schema is created once, under the study lock.

    Parameters
    ----------
    spec : StorageSpec
    heartbeat_interval : int, optional
        Seconds between heartbeats of a running trial (RDB other than SQLite only;
        ignored elsewhere).  None: no heartbeats (a reader, such as the report).
    grace_period : int, optional
        Seconds without a heartbeat after which a trial is stale; default three
        intervals.
    max_retry : int or None
        How often a stale trial's parameters are retried (None: no limit).
    exclusive : bool
        This process is the storage's only writer (one worker holding the
        session lock): a journal file is then written in batches
        (:class:`BufferedJournal`).

    Raises
    ------
    ConfigError
        The storage cannot be opened (bad URL, server down, driver missing); the
        message has the password masked.
    """
    if spec.kind == "memory":
        return optuna.storages.InMemoryStorage()
    if spec.kind == "sqlite":
        try:
            if spec.path is not None:
                spec.path.parent.mkdir(parents=True, exist_ok=True)
            storage = optuna.storages.RDBStorage(spec.url)
        except Exception as exc:
            fault = storage_fault(exc, spec)
            if fault.known:
                raise fault from None  # a full disk is the machine's fault, not the URL's
            raise ConfigError(f"--storage {spec.display}: cannot open ({exc.__class__.__name__}); check the path and its permissions") from None
        _sqlite_pragmas(storage)
        return storage
    if spec.kind == "journal":
        assert spec.path is not None
        try:
            spec.path.parent.mkdir(parents=True, exist_ok=True)
            backend: BaseJournalBackend = BufferedJournal(spec.path) if exclusive else JournalFileBackend(str(spec.path))
            return optuna.storages.JournalStorage(backend)
        except OSError as exc:
            raise ConfigError(f"--storage {spec.display}: cannot open the journal file ({exc.strerror}); check the folder and its permissions") from None
    kwargs: dict[str, Any] = {"engine_kwargs": {"pool_pre_ping": True}}
    if heartbeat_interval is not None:
        kwargs.update(
            heartbeat_interval=int(heartbeat_interval),
            grace_period=int(grace_period or 3 * heartbeat_interval),
            heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=max_retry),
        )
    lock = StudyLock(spec, name="schema")
    try:
        # Table creation is not safe against a concurrent creator on PostgreSQL
        # (UniqueViolation on pg_type): the lock makes it happen once.
        with lock, warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.storages.RDBStorage(spec.url, **kwargs)
    except ConfigError:
        raise
    except Exception as exc:
        detail = redact(str(exc).strip().splitlines()[0] if str(exc).strip() else "", spec.url)
        raise ConfigError(
            f"--storage {spec.display}: cannot open ({exc.__class__.__name__}: {detail[:160]}); check the URL, the server and the driver (pip install 'placement[postgres]')"
        ) from None
    finally:
        lock.close()


#: errno → the cause in words, for :func:`storage_fault`.
_ERRNO_CAUSE: dict[int, str] = {
    errno.ENOSPC: "disk full",
    errno.EDQUOT: "disk quota exceeded",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "read-only file system",
    errno.ENOENT: "file or folder removed",
    errno.EIO: "I/O error",
}
#: Phrases of SQLite and PostgreSQL driver messages → the cause in words.
_MESSAGE_CAUSE: tuple[tuple[str, str], ...] = (
    ("database or disk is full", "disk full"),
    ("disk i/o error", "I/O error"),
    ("readonly database", "permission denied (read-only database)"),
    ("unable to open database", "database file gone or not readable"),
    ("no such table", "database gone (its tables were removed)"),
    ("could not extend file", "disk full on the database server"),
    ("no space left", "disk full"),
    ("permission denied", "permission denied"),
    ("does not exist", "database gone"),
    ("server closed the connection", "database server gone"),
    ("terminating connection", "database server gone"),
    ("connection refused", "database server gone"),
    ("could not connect", "database server gone"),
)


def storage_fault(exc: BaseException, spec: StorageSpec) -> StorageFault:
    """A one-line :class:`~placement.errors.StorageFault` naming the cause of a failed storage call.

    Parameters
    ----------
    exc : BaseException
        What the storage raised (an ``OSError`` from a journal file, a SQLAlchemy
        error from SQLite or PostgreSQL).
    spec : StorageSpec
        The storage, named in the message with its password masked.
    """
    if isinstance(exc, StorageFault):
        return exc
    known = True
    cause = None
    chain: list[BaseException] = []
    e: BaseException | None = exc
    while e is not None and len(chain) < 8:
        chain.append(e)
        e = e.__cause__ or e.__context__
    for e in chain:
        if isinstance(e, OSError) and e.errno in _ERRNO_CAUSE:
            cause = _ERRNO_CAUSE[e.errno]
            break
    if cause is None:
        text = " ".join(str(e) for e in chain).lower()
        cause = next((c for phrase, c in _MESSAGE_CAUSE if phrase in text), None)
    if cause is None:
        known = False
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        cause = f"{exc.__class__.__name__}: {redact(first, spec.url)[:160]}"
    fault = StorageFault(
        f"the study storage {spec.display} failed ({cause}); the trial being written is not finished — free the space or fix the storage and run the same command again to continue"
    )
    fault.known = known
    return fault


def dispose(storage: optuna.storages.BaseStorage) -> None:
    """Close pooled connections (before forking, or when done)."""
    engine = getattr(storage, "engine", None) or getattr(getattr(storage, "_backend", None), "engine", None)
    if engine is not None:
        engine.dispose()


# ------------------------------------------------------------------------- locks


def _lock_key(text: str) -> int:
    """A signed 64-bit advisory-lock key from a name."""
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big", signed=True)


class StudyLock:
    """An exclusive lock shared by every worker of one study (re-entrant per object).

    Parameters
    ----------
    spec : StorageSpec
    name : str
        The study name (one lock per study; ``"schema"`` for table creation).
    timeout : float
        Seconds to wait before raising ``TimeoutError`` (a holder that hangs).

    Notes
    -----
    The holder's death releases the lock (a closed connection, a closed file),
    so a SIGKILLed worker cannot block the others.  For RDB dialects other than
    PostgreSQL and MySQL there is no lock: claims may then overshoot the trial
    budget by up to ``workers − 1``.
    """

    def __init__(self, spec: StorageSpec, *, name: str, timeout: float = 120.0) -> None:
        self.spec = spec
        self.name = name
        self.timeout = timeout
        self._depth = 0
        self._fd: int | None = None
        self._engine: Any = None
        self._conn: Any = None

    @property
    def atomic(self) -> bool:
        """Whether the lock really excludes other processes."""
        return self.spec.kind != "rdb" or self.spec.dialect in ("postgresql", "mysql", "mariadb")

    def _file(self) -> Path:
        assert self.spec.path is not None
        return self.spec.path.with_name(self.spec.path.name + ".placement-claim.lock")

    def _connection(self) -> Any:
        import sqlalchemy

        if self._engine is None:
            # AUTOCOMMIT: the advisory lock is a session lock, and no transaction may
            # stay open while it is held between claims.
            self._engine = sqlalchemy.create_engine(self.spec.url, poolclass=sqlalchemy.pool.NullPool, isolation_level="AUTOCOMMIT")
        if self._conn is None:
            self._conn = self._engine.connect()
            if self.spec.dialect == "postgresql":
                self._conn.execute(sqlalchemy.text(f"SET lock_timeout = '{int(self.timeout * 1000)}ms'"))
        return self._conn

    def acquire(self) -> None:
        """Take the lock (blocking up to ``timeout``); nested calls only count."""
        self._depth += 1
        if self._depth > 1:
            return
        try:
            if self.spec.kind in ("sqlite", "journal") and self.spec.path is not None:
                if self._fd is None:
                    self._file().parent.mkdir(parents=True, exist_ok=True)
                    self._fd = os.open(self._file(), os.O_RDWR | os.O_CREAT, 0o644)
                deadline = time.monotonic() + self.timeout
                while True:
                    try:
                        fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                        break
                    except BlockingIOError:
                        if time.monotonic() > deadline:
                            raise TimeoutError(f"study lock {self._file()} held for more than {self.timeout:.0f} s") from None
                        time.sleep(0.001)
            elif self.spec.kind == "rdb" and self.atomic:
                import sqlalchemy

                conn = self._connection()
                key = _lock_key(f"placement:{self.name}")
                if self.spec.dialect == "postgresql":
                    conn.execute(sqlalchemy.text("SELECT pg_advisory_lock(:k)"), {"k": key})
                else:
                    got = conn.execute(sqlalchemy.text("SELECT GET_LOCK(:n, :t)"), {"n": f"placement:{key}", "t": int(self.timeout)}).scalar()
                    if got != 1:
                        raise TimeoutError(f"study lock placement:{self.name} not obtained within {self.timeout:.0f} s")
        except BaseException:
            self._depth = 0
            self._drop()
            raise

    def _drop(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None
        if self._conn is not None:
            with contextlib.suppress(Exception):
                self._conn.close()  # a session advisory lock ends with its session
            self._conn = None

    def release(self) -> None:
        """Give the lock back (the handles stay open for the next claim)."""
        if self._depth == 0:
            return
        self._depth -= 1
        if self._depth:
            return
        try:
            if self._fd is not None:
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            elif self._conn is not None:
                import sqlalchemy

                key = _lock_key(f"placement:{self.name}")
                if self.spec.dialect == "postgresql":
                    self._conn.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:k)"), {"k": key})
                else:
                    self._conn.execute(sqlalchemy.text("SELECT RELEASE_LOCK(:n)"), {"n": f"placement:{key}"})
        except Exception:
            self._drop()  # a broken handle: closing it releases the lock as well

    def close(self) -> None:
        """Release the lock and close its file or connection."""
        self._depth = min(self._depth, 1)
        self.release()
        self._drop()
        if self._engine is not None:
            self._engine.dispose()
            self._engine = None

    def __enter__(self) -> "StudyLock":
        self.acquire()
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.release()

    def __getstate__(self) -> dict[str, Any]:  # picklable for spawned workers: no live handles
        return {"spec": self.spec, "name": self.name, "timeout": self.timeout, "_depth": 0, "_fd": None, "_engine": None, "_conn": None}


class SessionLock:
    """Exclusive use of a SQLite or journal file by one run (all its workers).

    Held by the launching process for the whole run; a second run on the same
    file gets a :class:`ConfigError` instead of silently corrupting the
    recovery of lost trials.  No-op for memory and RDB storage.
    """

    def __init__(self, spec: StorageSpec) -> None:
        self.spec = spec
        self._fd: int | None = None

    def __enter__(self) -> "SessionLock":
        if not self.spec.local_file or self.spec.path is None:
            return self
        path = self.spec.path.with_name(self.spec.path.name + ".placement-session.lock")
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            message = busy_message(self.spec, fd)
            os.close(fd)
            raise ConfigError(message) from None
        with contextlib.suppress(OSError):
            # Who holds it: a second run names the live PIDs (busy_message).
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *_exc: Any) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


# ------------------------------------------------------------------- lost trials


def retried_numbers(trials: Iterable[FrozenTrial]) -> set[int]:
    """Numbers of failed trials that another trial retries (optuna's ``failed_trial`` mark)."""
    out: set[int] = set()
    for t in trials:
        hist = t.system_attrs.get("retry_history")
        if isinstance(hist, list):
            out.update(int(n) for n in hist)
        n = t.system_attrs.get("failed_trial")
        if n is not None:
            out.add(int(n))
    return out


def fail_lost_trials(
    study: optuna.Study,
    *,
    is_lost: Callable[[FrozenTrial], bool],
    max_retry: int | None = 3,
) -> list[int]:
    """Fail the RUNNING trials ``is_lost`` selects and enqueue their parameters again.

    The same outcome as optuna's heartbeat recovery (``fail_stale_trials`` with
    ``RetryHeartbeatStaleTrialCallback``), for storages without heartbeats and
    for workers this process saw die.

    Parameters
    ----------
    study : optuna.Study
    is_lost : callable FrozenTrial -> bool
        True for a RUNNING trial whose worker is known to be gone.
    max_retry : int or None
        Retries per original trial (None: no limit).

    Returns
    -------
    list of int
        Numbers of the trials failed here (a trial another process finished or
        failed first is skipped, so each lost trial is retried once).
    """
    failed = []
    storage = compat.study_storage(study)  # the public Study has no state setter
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if not is_lost(t):
            continue
        try:
            if not storage.set_trial_state_values(compat.trial_id(t), state=TrialState.FAIL):
                continue
        except optuna.exceptions.UpdateFinishedTrialError:
            continue
        failed.append(t.number)
        frozen = storage.get_trial(compat.trial_id(t))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=max_retry)(study, frozen)
    return failed


# ------------------------------------------------------------ checks before a run
#
# Everything a run needs from its storage is checked before any data is simulated
# (``placement.pipeline.run_study`` calls :func:`check_storage` first): a storage
# that cannot be read, reached or written is a user error (exit 2) that costs
# nothing and writes nothing.  ``--fresh`` on a storage that cannot be read moves
# the file aside (``<file>.corrupt-<timestamp>``), never deletes it, as pip and
# git keep what they cannot use.

_SQLITE_MAGIC = b"SQLite format 3\x00"


def _stamp() -> str:
    return time.strftime("%Y%m%d-%H%M%S")


def _aside(path: Path, what: str) -> Path:
    """A free name beside ``path`` for a file placement moves aside (``<name>.<what>-<timestamp>``)."""
    base = path.with_name(f"{path.name}.{what}-{_stamp()}")
    target, i = base, 1
    while os.path.lexists(target):
        target, i = base.with_name(f"{base.name}-{i}"), i + 1
    return target


def _journal_state(path: Path) -> str | None:
    """None when ``path`` is a journal optuna can replay; else its state in a few words.

    Every complete line must be one JSON object with an integer ``op_code`` and
    the whole file must replay in optuna's :class:`~optuna.storages.JournalStorage`
    (an unknown operation, a record of a trial that does not exist).  A last line
    without newline (a write cut short) is not read here: :func:`repair_torn_tail`
    handles it.
    """
    data = path.read_bytes()
    lines = data.split(b"\n")[:-1]  # the part after the last newline is a torn tail
    if not lines and data:
        if not data.startswith(b'{"op_code"'):
            return "is not an optuna journal file (no complete record)"
    records = []
    for n, line in enumerate(lines, start=1):
        try:
            record = json.loads(line)
        except UnicodeDecodeError:
            return f"is not an optuna journal file (line {n} is not text)"
        except ValueError:
            return f"is not an optuna journal file (line {n} is not JSON)"
        except RecursionError:
            return f"is not an optuna journal file (line {n} is nested too deeply)"
        if not isinstance(record, dict) or not isinstance(record.get("op_code"), int) or isinstance(record.get("op_code"), bool):
            return f"is not an optuna journal file (line {n} is not a journal record)"
        records.append(record)
    if not lines:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            optuna.storages.JournalStorage(_ReadOnlyJournal(records))
    except Exception as exc:  # noqa: BLE001 - any failure of the replay is a file optuna cannot read
        return f"holds records optuna cannot replay ({exc.__class__.__name__})"
    return None


class _ReadOnlyJournal(BaseJournalBackend):
    """The records of a journal file, parsed once, served to optuna's replay (writes nothing)."""

    def __init__(self, records: list[dict[str, Any]]) -> None:
        self._logs = records

    def read_logs(self, log_number_from: int) -> Iterable[dict[str, Any]]:
        return list(self._logs[log_number_from:])

    def append_logs(self, logs: list[dict[str, Any]]) -> None:  # pragma: no cover - never called by the check
        raise ConfigError("the storage check writes nothing")


def _sqlite_state(path: Path) -> str | None:
    """None when ``path`` is an empty file or a SQLite database; else its state in a few words."""
    import sqlite3

    with open(path, "rb") as f:
        head = f.read(len(_SQLITE_MAGIC))
    if not head:
        return None
    if head != _SQLITE_MAGIC:
        return "is not a SQLite database"
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            con.execute("SELECT name FROM sqlite_master").fetchall()
        finally:
            con.close()
    except sqlite3.Error as exc:
        return f"is a damaged SQLite database ({str(exc)[:80]})"
    return None


def _storage_state(spec: StorageSpec) -> str | None:
    """None when the storage file of ``spec`` is missing or loads; else its state in a few words."""
    path = spec.path
    if not spec.local_file or path is None or not path.is_file():
        return None
    try:
        return _journal_state(path) if spec.kind == "journal" else _sqlite_state(path)
    except OSError as exc:
        raise ConfigError(f"--storage {spec.display}: cannot be read ({os.strerror(exc.errno).lower() if exc.errno else exc}); check its permissions") from None


def load_check(spec: StorageSpec) -> None:
    """Raise the one-line error when the storage file of ``spec`` exists and cannot be read.

    The loader a run trusts: for any content of the file it either returns (the
    file loads) or raises :class:`~placement.errors.ConfigError`, never anything else.

    Raises
    ------
    ConfigError
        The file is not an optuna journal (or SQLite database), or optuna cannot
        replay it; the message names the file, its state and the fix.
    """
    path = spec.path
    state = _storage_state(spec)
    if state is not None and path is not None:
        raise ConfigError(
            f"study storage {path} {state}; rerun with --fresh to start over (the file is moved aside, not deleted), or give another --storage"
        )


def set_aside(spec: StorageSpec) -> Path:
    """Move the storage file of ``spec`` (and a SQLite file's ``-wal``/``-shm``) to ``<file>.corrupt-<timestamp>``."""
    assert spec.path is not None
    target = _aside(spec.path, "corrupt")
    os.replace(spec.path, target)
    for extra in ("-wal", "-shm", "-journal"):
        side = spec.path.with_name(spec.path.name + extra)
        if side.exists():
            os.replace(side, target.with_name(target.name + extra))
    return target


def repair_torn_tail(spec: StorageSpec) -> str | None:
    """Cut a journal's last line without newline (a write cut short); keep the cut bytes beside it.

    Returns
    -------
    str or None
        One line for the user (what was dropped and where it is kept), or None
        when the journal ends cleanly.
    """
    path = spec.path
    if spec.kind != "journal" or path is None or not path.is_file():
        return None
    size = path.stat().st_size
    if size == 0:
        return None
    with open(path, "rb") as f:
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return None
        block = min(size, 1 << 20)
        f.seek(size - block)
        tail = f.read(block)
    keep = size - block + tail.rfind(b"\n") + 1 if b"\n" in tail else 0
    torn = _aside(path, "torn")
    with open(path, "rb") as f:
        f.seek(keep)
        torn.write_bytes(f.read())
    _cut_partial_line(path)
    return (
        f"the study storage {path} ended in a record cut short (a run killed while writing): "
        f"its last {size - keep:,} bytes, a trial that never finished, were dropped and kept in {torn}"
    )


def _writable_problem(path: Path) -> str | None:
    """Why a file at ``path`` could not be created or written, or None."""
    if path.is_dir():
        return f"{path} is a folder, not a file; give a file path"
    here = path.parent
    while not os.path.lexists(here) and here != here.parent:
        here = here.parent
    if not here.is_dir():
        return f"{here} is a file, so {path} cannot be created; give a path in a folder"
    if path.exists():
        if not os.access(path, os.R_OK | os.W_OK):
            return f"{path} is read-only for this user; fix its permissions or give another --storage"
        if not os.access(path.parent, os.W_OK | os.X_OK):
            # SQLite writes its -wal and -journal files beside the database, the journal its locks.
            return f"the folder {path.parent} is read-only for this user (the storage writes its lock files there); fix its permissions or give another --storage"
    elif not os.access(here, os.W_OK | os.X_OK):
        return f"the folder {here} is read-only for this user, so {path} cannot be created; give another --storage"
    return None


def _live_holders(pid: int) -> list[int]:
    """``pid`` and its child processes that are alive (Linux ``/proc``; elsewhere ``pid`` alone)."""
    out = [pid]
    with contextlib.suppress(OSError, ValueError):
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as f:
                out += [int(c) for c in f.read().split()]
    return out


def session_lock_path(spec: StorageSpec) -> Path | None:
    """The file a run's :class:`SessionLock` holds, or None for storages without one."""
    if not spec.local_file or spec.path is None:
        return None
    return spec.path.with_name(spec.path.name + ".placement-session.lock")


def busy_message(spec: StorageSpec, fd: int) -> str:
    """The refusal of a second run on a file another run holds, naming the live PIDs."""
    text = ""
    with contextlib.suppress(OSError, ValueError):
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
    pid = int(text) if text.isdigit() else None
    if pid is not None and pid_alive(pid):
        pids = _live_holders(pid)
        workers = f", workers {', '.join(map(str, pids[1:]))}" if len(pids) > 1 else ""
        who = f"another placement run (pid {pid}{workers}) is still running this study"
        fix = f"wait for it to end, or stop it (kill {pid}) and run the same command again to resume"
    else:
        who = "another placement run is using this file"
        fix = "wait for it to end"
    return f"--storage {spec.display}: {who}; {fix}, or use PostgreSQL for several runs at once"


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (one we may not signal counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def check_storage(spec: StorageSpec, *, fresh: bool = False) -> list[str]:
    """Check, before any data is simulated, that the study storage can be read and written.

    A storage that cannot be read is refused (or, with ``fresh``, moved aside);
    a file that cannot be created or written, a run still holding the file, and
    a database server that cannot be reached are refused.  Nothing is written
    except what ``fresh`` moves aside and the bytes of a torn journal tail.

    Parameters
    ----------
    spec : StorageSpec
    fresh : bool
        ``--fresh``: an unreadable storage file is moved to
        ``<file>.corrupt-<timestamp>`` and the run starts over.

    Returns
    -------
    list of str
        One line per thing done that the user should know (a file moved aside,
        a torn tail cut).

    Raises
    ------
    ConfigError
        One line naming the file or URL, its state and the fix.
    """
    notes: list[str] = []
    if spec.kind == "memory":
        return notes
    if spec.kind == "rdb":
        dispose(open_storage(spec))  # reachable (server up, driver installed, credentials)
        return notes
    if spec.path is None:  # sqlite in memory
        return notes
    problem = _writable_problem(spec.path)
    if problem is not None:
        raise ConfigError(f"--storage {spec.display}: {problem}")
    lock = session_lock_path(spec)
    if lock is not None and lock.exists():
        with contextlib.suppress(OSError):
            fd = os.open(lock, os.O_RDONLY)
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(busy_message(spec, fd)) from None
            finally:
                os.close(fd)
    state = _storage_state(spec)
    if state is not None:
        if not fresh:
            load_check(spec)  # raises the one-line error
        moved = set_aside(spec)
        notes.append(f"the study storage {spec.path} {state}: moved to {moved}, starting over (--fresh)")
        return notes
    torn = repair_torn_tail(spec)
    if torn is not None:
        notes.append(torn)
    return notes
