"""Shared test helpers: the real console script, and a real `trackbench twin` process."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import can
import pytest

from tests.postgres import Cluster, server_bin
from tests.server import Service, running_service
from trackbench.bench.bus import BusConfig, open_bus
from trackbench.store.db import sqlite_url

TRACKBENCH = Path(sys.executable).with_name("trackbench")
TIERS = ("unit", "api", "system", "browser")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Each test in exactly one tier: a module's `pytestmark` or the test's mark; unit when
    unmarked; a realtime test is a system test."""
    for item in items:
        if item.get_closest_marker("realtime"):
            item.add_marker(pytest.mark.system)
        tiers = {mark.name for mark in item.iter_markers() if mark.name in TIERS}
        if not tiers:
            item.add_marker(pytest.mark.unit)
        elif len(tiers) > 1:
            raise pytest.UsageError(f"{item.nodeid}: in more than one tier: {sorted(tiers)}")


def missing(reason: str) -> None:
    """A Debian tool a test needs is not installed: a failure under `make test`, which
    installs them all (`make debian`, TRACKBENCH_TEST_DEBIAN=required), a skip elsewhere."""
    if os.environ.get("TRACKBENCH_TEST_DEBIAN") == "required":
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def postgres() -> Iterator[Cluster]:
    """One throwaway PostgreSQL cluster for the session (tests/postgres.py). `make test` installs
    Debian's server and requires it (TRACKBENCH_TEST_DEBIAN=required); elsewhere, without
    the server, the PostgreSQL half of the store and API tiers is skipped, saying why."""
    bin_dir = server_bin()
    if bin_dir is None:
        reason = "PostgreSQL's server (initdb, pg_ctl) is not installed: apt-get install postgresql"
        missing(reason)
    cluster = Cluster(bin_dir)
    yield cluster
    cluster.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """An empty database on each backend the service supports (issue 17): a SQLite file, the
    embedded default, and a PostgreSQL database, a lab's. Not migrated."""
    if request.param == "sqlite":
        yield sqlite_url(tmp_path)
        return
    cluster: Cluster = request.getfixturevalue("postgres")
    with cluster.database() as url:
        yield url


@pytest.fixture
def trackbench():
    """Run `trackbench ARGS` in a subprocess; returns the CompletedProcess (text mode)."""

    def run(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(TRACKBENCH), *args],
            check=False,
            input=stdin,
            capture_output=True,
            text=True,
            timeout=60,
        )

    return run


class TwinProcess:
    """A started twin: `bus()` opens a client on its hub; `stop()` ends it and returns its stats."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [str(TRACKBENCH), "twin", "--port", "0", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout is not None
        ready = json.loads(self.proc.stdout.readline())
        assert ready["twin"] == "ready", ready
        self.config = BusConfig.parse(ready["bus"])
        self._buses: list[can.BusABC] = []

    def bus(self) -> can.BusABC:
        bus = open_bus(self.config)
        self._buses.append(bus)
        return bus

    def stop(self) -> dict:
        for bus in self._buses:
            bus.shutdown()
        self._buses.clear()
        if self.proc.poll() is None:
            self.proc.terminate()
        out, err = self.proc.communicate(timeout=10)
        assert self.proc.returncode == 0, err
        return json.loads(out.strip().splitlines()[-1])


@pytest.fixture
def twin() -> Iterator[Callable[..., TwinProcess]]:
    """Start twins with extra arguments; every one is stopped (and must exit 0) afterwards."""
    started: list[TwinProcess] = []

    def start(*args: str) -> TwinProcess:
        started.append(TwinProcess(*args))
        return started[-1]

    yield start
    for process in started:
        if process.proc.poll() is None:
            process.stop()


@pytest.fixture(autouse=True)
def no_leaked_threads() -> Iterator[None]:
    """Tests fail on leaked threads (buses, hubs) as python-can's own suite does."""
    before = set(threading.enumerate())
    yield
    leaked = [t for t in threading.enumerate() if t not in before and t.is_alive()]
    for thread in leaked:
        thread.join(2.0)
    assert not [t for t in leaked if t.is_alive()], leaked


@pytest.fixture(autouse=True)
def normal_scheduling() -> Iterator[None]:
    """Tests fail if they leave this process at a raised priority (an in-process twin or loop
    asking for SCHED_FIFO): everything it starts after would inherit it — a test service whose
    live work then outranks the loop, a Chromium at real-time priority spinning both cores."""
    yield
    policy, nice = os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)
    assert (policy, nice) == (os.SCHED_OTHER, 0), f"left at policy {policy}, nice {nice}"


@pytest.fixture(autouse=True)
def no_leaked_processes() -> Iterator[None]:
    """Tests fail on a worker process left running."""
    yield
    children = multiprocessing.active_children()  # also reaps the finished ones
    assert not children, children


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    """One real service (API, store, embedded twin) per test module, with users tech and boss."""
    with running_service(tmp_path_factory.mktemp("service")) as running:
        yield running
