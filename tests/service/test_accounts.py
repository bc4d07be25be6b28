"""Sessions and tokens against a real database file, without the server."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest

from trackbench.service import accounts
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.store.models import ApiToken, Session, User


@pytest.fixture
def store(tmp_path):
    url = sqlite_url(tmp_path)
    upgrade(url)
    opened = Store(url)
    with opened.session() as s:
        s.add(
            User(
                username="ana",
                password_hash=accounts.hash_password("a long password"),
                role="technician",
            )
        )
    yield opened
    opened.close()


def _user(store: Store) -> User:
    with store.session() as s:
        return s.query(User).one()


def test_a_session_stands_for_its_user_until_it_expires(store):
    live, _ = accounts.open_session(store, _user(store), hours=1.0)
    expired, _ = accounts.open_session(store, _user(store), hours=-0.001)
    assert accounts.resolve(store, live) == accounts.Principal(
        "ana", "technician", 1, "session", accounts.rights_of("technician")
    )
    assert accounts.resolve(store, expired) is None
    accounts.close_session(store, live)
    assert accounts.resolve(store, live) is None


def test_only_digests_are_stored_and_a_deactivated_user_opens_nothing(store):
    secret, _ = accounts.open_session(store, _user(store), hours=1.0)
    with store.session() as s:
        (row,) = s.query(Session).all()
        assert row.token_hash == accounts.digest(secret) and secret not in row.token_hash
        s.add(ApiToken(name="ci", token_hash=accounts.digest("robot"), role="manager", user_id=1))
        user = s.query(User).one()
        assert user.password_hash.startswith("$argon2id$")
    assert accounts.resolve(store, "robot").role == "manager"
    with store.session() as s:
        s.query(User).one().active = False
    assert accounts.resolve(store, secret) is None and accounts.resolve(store, "robot") is None


def test_passwords_verify_only_themselves():
    stored = accounts.hash_password("correct horse battery")
    assert accounts.verify_password(stored, "correct horse battery")
    assert not accounts.verify_password(stored, "correct horse battery!")
    assert not accounts.verify_password("not a hash", "x")


def test_a_token_acts_with_at_most_its_owners_current_rights(store):
    """An admin's admin token; the owner demoted to manager: the token keeps 'read' and
    'report' (the manager's), loses 'configure', 'launch', 'admin' (issue 15)."""
    with store.session() as s:
        s.query(User).one().role = "admin"
        s.add(ApiToken(name="ci", token_hash=accounts.digest("robot"), role="admin", user_id=1))
    assert accounts.resolve(store, "robot").may("admin")
    with store.session() as s:
        s.query(User).one().role = "manager"
    robot = accounts.resolve(store, "robot")
    assert robot.role == "admin" and robot.rights == {"read", "report"}
    assert not robot.may("admin") and not robot.may("launch")


def test_a_token_stops_at_its_expiry(store):
    now = datetime.now(UTC)
    with store.session() as s:
        s.add(
            ApiToken(
                name="old",
                token_hash=accounts.digest("old"),
                role="manager",
                user_id=1,
                expires_at=now - timedelta(seconds=1),
            )
        )
        s.add(
            ApiToken(
                name="new",
                token_hash=accounts.digest("new"),
                role="manager",
                user_id=1,
                expires_at=now + timedelta(days=1),
            )
        )
    assert accounts.resolve(store, "old") is None and accounts.resolve(store, "new") is not None
    accounts.purge_expired(store)
    with store.session() as s:
        assert [t.name for t in s.query(ApiToken)] == ["new"]


def test_an_idle_session_ends_and_a_used_one_is_kept_alive(store):
    secret, _ = accounts.open_session(store, _user(store), hours=12.0)
    assert accounts.resolve(store, secret, idle_s=600.0) is not None
    with store.session() as s:
        s.query(Session).one().last_seen_at = datetime.now(UTC) - timedelta(seconds=300)
    assert accounts.resolve(store, secret, idle_s=600.0) is not None  # and notes the use
    with store.session() as s:
        seen = s.query(Session).one().last_seen_at
    assert datetime.now(UTC) - seen < timedelta(seconds=5)
    with store.session() as s:
        s.query(Session).one().last_seen_at = datetime.now(UTC) - timedelta(seconds=601)
    assert accounts.resolve(store, secret, idle_s=600.0) is None


def test_ending_a_users_sessions_keeps_only_the_one_asked(store):
    user = _user(store)
    kept, _ = accounts.open_session(store, user, hours=1.0)
    others = [accounts.open_session(store, user, hours=1.0)[0] for _ in range(2)]
    assert accounts.end_sessions(store, user.id, keep=kept) == 2
    assert accounts.resolve(store, kept) is not None
    assert all(accounts.resolve(store, o) is None for o in others)
