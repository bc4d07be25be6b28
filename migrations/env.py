"""Alembic environment for the store; the service applies every migration at start.

`trackbench.store.db.upgrade(url)` runs `alembic upgrade head` programmatically: it builds the
Config in code (`db.alembic_config(url)`: script_location is this folder, `sqlalchemy.url` a main
option), so there is no alembic.ini. Upgrading a database already at head does nothing. A new
revision: `alembic.command.revision(alembic_config(url), "message", autogenerate=True)` against a
database at head, then read and tidy the file in versions/.

On SQLite the whole upgrade is one transaction (SQLite's DDL is transactional, the driver's
default is not), so a service killed mid-migration leaves the previous schema, not half of the
next. Foreign keys are off while migrating: batch mode (render_as_batch, SQLite's way to alter
a table) drops and recreates tables, and with them on, dropping `runs` would cascade-delete every
chunk and event. `PRAGMA foreign_key_check` afterwards makes sure the data still holds.
"""

from __future__ import annotations

from typing import Any

from alembic import context
from sqlalchemy import Connection, event

from trackbench.store.db import make_engine
from trackbench.store.models import Base

config = context.config
target_metadata = Base.metadata


def run_offline() -> None:
    """`--sql` mode: the script as text."""
    context.configure(
        url=config.get_main_option("sqlalchemy.url"),
        target_metadata=target_metadata,
        literal_binds=True,
        render_as_batch=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def _migration_connect(dbapi_connection: Any, _record: Any) -> None:
    dbapi_connection.execute("PRAGMA foreign_keys=OFF")
    dbapi_connection.isolation_level = None  # the driver begins nothing; the "begin" event does


def _begin(connection: Connection) -> None:
    connection.exec_driver_sql("BEGIN IMMEDIATE")  # two services starting at once take turns


def run_online() -> None:
    url = config.get_main_option("sqlalchemy.url")
    assert url is not None, "sqlalchemy.url main option is required"
    engine = make_engine(url)  # WAL and busy timeout as for the service
    sqlite = engine.dialect.name == "sqlite"
    if sqlite:
        event.listen(engine, "connect", _migration_connect)
        event.listen(engine, "begin", _begin)
    try:
        with engine.connect() as connection:
            context.configure(
                connection=connection,
                target_metadata=target_metadata,
                render_as_batch=True,
                transactional_ddl=True,
            )
            with context.begin_transaction():
                context.run_migrations()
                if sqlite:
                    broken = connection.exec_driver_sql("PRAGMA foreign_key_check").all()
                    if broken:
                        raise RuntimeError(f"migration broke foreign keys: {broken[:5]}")
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_offline()
else:
    run_online()
