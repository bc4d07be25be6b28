"""The store: SQLAlchemy 2 tables on SQLite (WAL), samples kept in compact chunks."""
