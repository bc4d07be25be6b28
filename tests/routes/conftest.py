"""The API in process (issue 16's `api` tier): the real app and routers on a migrated database
(each test on SQLite and on PostgreSQL, `database_url`), called through Starlette's TestClient,
without the service's lifespan (no twin, no worker process, no hub): what each route answers is
tested in milliseconds. The bench's behaviour behind a launch is the system tier's (tests/api,
against a real server)."""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from trackbench.api.app import create_app
from trackbench.api.settings import Settings
from trackbench.service import accounts
from trackbench.service.bootstrap import bench_name, ensure_bench, ensure_catalog
from trackbench.service.compute import ComputePool
from trackbench.service.live import LiveHub
from trackbench.service.manager import RunManager
from trackbench.store.db import Store, upgrade
from trackbench.store.models import ApiToken, User

pytestmark = pytest.mark.api
ROLES = {"admin": "admin", "tech": "technician", "tech2": "technician", "boss": "manager"}


@dataclass
class Api:
    """The app's client, a token per user of ROLES, and the store behind it."""

    client: TestClient
    store: Store
    bench_id: int

    def as_(self, user: str) -> dict[str, str]:
        return {"Authorization": f"Bearer token-of-{user}"}

    def get(self, user: str, path: str, **kw: object):  # type: ignore[no-untyped-def]
        return self.client.get(f"/api/v1{path}", headers=self.as_(user), **kw)

    def post(self, user: str, path: str, **kw: object):  # type: ignore[no-untyped-def]
        return self.client.post(f"/api/v1{path}", headers=self.as_(user), **kw)

    def delete(self, user: str, path: str):  # type: ignore[no-untyped-def]
        return self.client.delete(f"/api/v1{path}", headers=self.as_(user))


def _users(store: Store) -> None:
    with store.session() as s:
        for name, role in ROLES.items():
            user = User(username=name, password_hash="not a hash", role=role)
            s.add(user)
            s.flush()
            s.add(
                ApiToken(
                    name="test",
                    token_hash=accounts.digest(f"token-of-{name}"),
                    role=role,
                    user_id=user.id,
                )
            )


def build(tmp_path: Path, url: str, twin: bool = True, **settings: object) -> Iterator[Api]:
    config = Settings(data_dir=tmp_path, database_url=url, **settings)  # type: ignore[arg-type]
    upgrade(config.url)
    store = Store(config.url)
    _users(store)
    ensure_catalog(store)
    bench_id = ensure_bench(store, bench_name(1), "interface=virtual", "rigid", twin)
    app = create_app(config)
    with ThreadPoolExecutor(1) as executor:
        app.state.store, app.state.live, app.state.monitors = store, LiveHub(), {}
        app.state.manager = RunManager(
            store, app.state.live, {}, ComputePool(executor), tmp_path, config.caps
        )
        yield Api(TestClient(app), store, bench_id)
    store.close()


@pytest.fixture
def api(tmp_path: Path, database_url: str) -> Iterator[Api]:
    """The app of an embedded-twin bench."""
    yield from build(tmp_path, database_url)


@pytest.fixture
def hardware(tmp_path: Path, database_url: str) -> Iterator[Api]:
    """The app of a hardware bench (no twin: realtime only, its truth its own)."""
    yield from build(tmp_path, database_url, twin=False)
