"""A throwaway PostgreSQL cluster for the store and API tiers (issue 17): Debian's server
binaries, `initdb` into a temporary directory, `pg_ctl` on a free loopback port, torn down after.

Trust authentication on 127.0.0.1 only: the cluster lives as long as the test session, holds
nothing but test rows, and takes no connection from off the machine. PostgreSQL refuses to run
as root, so as root it runs as Debian's `postgres` user (created by the `postgresql` package).
"""

from __future__ import annotations

import glob
import itertools
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import sqlalchemy

USER = "trackbench"
PREFIX = "trackbench-pg-"
OWNER = "owner.pid"  # the test session's pid: a cluster whose session is gone is swept
START_TIMEOUT_S = 60  # pg_ctl -w: a loaded 2-core machine starts the server in 1–3 s


def server_bin() -> Path | None:
    """The directory of `initdb` and `pg_ctl`: Debian keeps them out of PATH, per major version."""
    found = shutil.which("initdb")
    if found:
        return Path(found).resolve().parent
    versions = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), reverse=True)
    return Path(versions[0]).parent if versions else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Cluster:
    """A started cluster: `database()` makes a new empty database and gives its URL."""

    def __init__(self, bin_dir: Path) -> None:
        self.bin = bin_dir
        self._as = self._runner()
        self._sweep()
        self.root = Path(tempfile.mkdtemp(prefix=PREFIX))
        (self.root / OWNER).write_text(str(os.getpid()))
        self._own(self.root)
        self.data = self.root / "data"
        self.port = _free_port()
        self._serial = itertools.count(1)
        self._run("initdb", "-D", self.data, "-U", USER, "--auth=trust", "-E", "UTF8")
        self._run(
            "pg_ctl", "-D", self.data, "-w", "-t", str(START_TIMEOUT_S), "-l", self.root / "log",
            "-o", f"-c listen_addresses=127.0.0.1 -p {self.port} -k {self.root} -c fsync=off",
            "start",
        )  # fmt: skip
        self.admin = sqlalchemy.create_engine(self.url("postgres"), isolation_level="AUTOCOMMIT")

    def _runner(self) -> list[str]:
        """Root hands the commands to `postgres` (`_own` the directory); anyone else runs them."""
        return ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []

    def _own(self, directory: Path) -> None:
        if self._as:
            owner = pwd.getpwnam("postgres")
            os.chown(directory, owner.pw_uid, owner.pw_gid)

    def _sweep(self) -> None:
        """Stop and remove the clusters of test sessions that were killed (their `stop` never
        ran): a directory whose owner process is gone."""
        for root in Path(tempfile.gettempdir()).glob(f"{PREFIX}*"):
            try:
                owner = int((root / OWNER).read_text())
            except (OSError, ValueError):
                continue  # not a cluster of these tests, or one being made
            try:
                os.kill(owner, 0)
                continue  # its session still runs
            except ProcessLookupError:
                pass
            command = [*self._as, str(self.bin / "pg_ctl"), "-D", str(root / "data")]
            subprocess.run([*command, "-m", "immediate", "stop"], capture_output=True, check=False)
            shutil.rmtree(root, ignore_errors=True)

    def _run(self, tool: str, *args: object) -> None:
        command = [*self._as, str(self.bin / tool), *map(str, args)]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise RuntimeError(f"{tool} failed ({done.returncode}): {done.stderr.strip()}")

    def url(self, database: str) -> str:
        return f"postgresql+psycopg://{USER}@127.0.0.1:{self.port}/{database}"

    @contextmanager
    def database(self) -> Iterator[str]:
        """A new empty database's URL, dropped after (its connections ended first)."""
        name = f"test_{next(self._serial)}"
        self._admin(f'CREATE DATABASE "{name}"')
        try:
            yield self.url(name)
        finally:
            self._admin(f'DROP DATABASE "{name}" WITH (FORCE)')

    def _admin(self, statement: str) -> None:
        with self.admin.connect() as connection:
            connection.execute(sqlalchemy.text(statement))

    def stop(self) -> None:
        self.admin.dispose()
        try:
            self._run("pg_ctl", "-D", self.data, "-m", "immediate", "stop")
        finally:
            shutil.rmtree(self.root, ignore_errors=True)
