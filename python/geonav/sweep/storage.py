"""Where a study lives: an Optuna RDB storage (SQLite by default, PostgreSQL for several
hosts), with a heartbeat so that a worker that dies mid-trial has that trial failed and
queued again, and one clear error line when the URL cannot be used."""

from __future__ import annotations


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
