"""Sessions and tokens against a real database file, without the server."""

from __future__ import annotations

import pytest

from trackbench.api import auth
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
                password_hash=auth.hash_password("a long password"),
                role="technician",
            )
        )
    yield opened
    opened.close()


def _user(store: Store) -> User:
    with store.session() as s:
        return s.query(User).one()


def test_a_session_stands_for_its_user_until_it_expires(store):
    live, _ = auth.open_session(store, _user(store), hours=1.0)
    expired, _ = auth.open_session(store, _user(store), hours=-0.001)
    assert auth.resolve(store, live) == auth.Principal("ana", "technician", 1, "session")
    assert auth.resolve(store, expired) is None
    auth.close_session(store, live)
    assert auth.resolve(store, live) is None


def test_only_digests_are_stored_and_a_deactivated_user_opens_nothing(store):
    secret, _ = auth.open_session(store, _user(store), hours=1.0)
    with store.session() as s:
        (row,) = s.query(Session).all()
        assert row.token_hash == auth.digest(secret) and secret not in row.token_hash
        s.add(ApiToken(name="ci", token_hash=auth.digest("robot"), role="manager", user_id=1))
        user = s.query(User).one()
        assert user.password_hash.startswith("$argon2id$")
    assert auth.resolve(store, "robot").role == "manager"
    with store.session() as s:
        s.query(User).one().active = False
    assert auth.resolve(store, secret) is None and auth.resolve(store, "robot") is None


def test_passwords_verify_only_themselves():
    stored = auth.hash_password("correct horse battery")
    assert auth.verify_password(stored, "correct horse battery")
    assert not auth.verify_password(stored, "correct horse battery!")
    assert not auth.verify_password("not a hash", "x")
