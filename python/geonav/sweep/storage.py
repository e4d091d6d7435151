"""Where a study lives: an Optuna RDB storage (SQLite by default, PostgreSQL for several
hosts), with a heartbeat so that a worker that dies mid-trial has that trial failed and
queued again, and one clear error line when the URL cannot be used.

Workers that start at the same moment on a fresh PostgreSQL database would race to create
Optuna's tables (PostgreSQL's catalogue refuses the second ``CREATE TABLE`` with a unique
violation instead of waiting), so there the storage is opened under a session advisory lock:
the first worker creates the tables, the others wait and then find them. SQLite serialises
writers by its file lock and needs nothing."""

from __future__ import annotations

from contextlib import contextmanager

# The advisory lock's key: any fixed 64-bit number; "geonav" in ASCII.
_SCHEMA_LOCK_KEY = 0x67656F6E6176


class StorageError(RuntimeError):
    """A storage URL that cannot be used, with the reason in one line."""


def _reason(e):
    """The first line of the innermost cause: the driver's own words."""
    while getattr(e, "orig", None) is not None:
        e = e.orig
    while e.__cause__ is not None:
        e = e.__cause__
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__


@contextmanager
def _schema_lock(url):
    """Holds PostgreSQL's advisory lock ``_SCHEMA_LOCK_KEY`` for the block (nothing for other
    databases); it is the server's, so it is released if this process dies holding it."""
    if not url.startswith("postgres"):
        yield
        return
    import sqlalchemy

    engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
    try:
        with engine.connect() as c:
            c.execute(sqlalchemy.text("SELECT pg_advisory_lock(:key)"), {"key": _SCHEMA_LOCK_KEY})
            try:
                yield
            finally:
                c.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:key)"), {"key": _SCHEMA_LOCK_KEY})
    finally:
        engine.dispose()


def open_storage(url, heartbeat_s=10, grace_s=30, max_retry=3):
    """An ``optuna.storages.RDBStorage`` of ``url`` whose heartbeat marks a trial failed
    ``grace_s`` seconds after its worker's last beat and queues it again (up to ``max_retry``
    times, with the same parameters)."""
    import warnings

    import optuna
    import sqlalchemy.exc

    # The heartbeat and its retry callback are marked experimental; they are what the sweep's
    # fault handling rests on, and its test checks them.
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    try:
        with _schema_lock(url):
            return optuna.storages.RDBStorage(
                url,
                heartbeat_interval=heartbeat_s,
                grace_period=grace_s,
                heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=max_retry),
                engine_kwargs={"pool_pre_ping": True},
            )
    except ImportError as e:
        hint = " (pip install 'psycopg[binary]')" if url.startswith("postgres") else ""
        raise StorageError(f"storage {url}: its database driver is not installed{hint}: {_reason(e)}") from None
    except (sqlalchemy.exc.SQLAlchemyError, ValueError, OSError) as e:
        raise StorageError(f"storage {url}: cannot be used: {_reason(e)}") from None
