"""Accounts: passwords (argon2id), login sessions and API tokens, roles and their rights.

A login creates a session whose random secret is both the bearer `access_token` and the browser's
HttpOnly, SameSite=Strict cookie (api/auth.py reads them); an API token (for automation) carries
its own role. Only SHA-256 digests of secrets are stored: a stolen database opens nothing.
Passwords are argon2id (argon2-cffi's defaults, RFC 9106's second recommended option).
"""

from __future__ import annotations

import functools
import hashlib
import secrets
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from sqlalchemy import delete, select
from sqlalchemy.orm import Session as OrmSession

from trackbench.store.db import Store
from trackbench.store.models import ApiToken, Session, User

SEEN_EVERY_S = 60.0  # a session's last use is written at most this often
_hasher = PasswordHasher()

# what each role may do beyond reading bench status; e-stop needs only a login (issue 5); a
# `bench` token (an admin's, never a user's role) lets a bench agent serve its bench (issue 17)
PERMISSIONS = {
    "technician": {"read", "configure", "launch"},
    "manager": {"read", "report"},
    "admin": {"read", "report", "configure", "launch", "admin", "bench"},
    "bench": {"bench"},
}


def hash_password(password: str) -> str:
    return _hasher.hash(password)


def verify_password(stored: str, password: str) -> bool:
    try:
        return _hasher.verify(stored, password)
    except (VerificationError, InvalidHashError):
        return False


@functools.cache
def unknown_user_hash() -> str:
    """A hash no password matches, verified for a user who does not exist: the same argon2
    work, so the answer's time does not tell which user names exist (issue 15)."""
    return hash_password(new_secret())


def new_secret() -> str:
    return secrets.token_urlsafe(32)


def digest(secret: str) -> str:
    return hashlib.sha256(secret.encode()).hexdigest()


@dataclass(frozen=True)
class Principal:
    """The caller: a user through a session, or an API token acting with its own role and at
    most its owner's current rights (a demoted owner's token loses what the owner lost)."""

    username: str
    role: str
    user_id: int
    via: str  # session, token
    rights: frozenset[str] = frozenset()

    def may(self, permission: str) -> bool:
        return permission in self.rights

    @property
    def person(self) -> str:
        """The user behind the caller (a token's owner)."""
        return self.username.partition(":")[0]

    def owns(self, creator: str) -> bool:
        """Whether what `creator` made (a run's operator, a plan's author) is the caller's to
        change: the same person (through any session or token), or an admin."""
        return self.may("admin") or creator.partition(":")[0] == self.person


def rights_of(role: str, owner_role: str | None = None) -> frozenset[str]:
    """What `role` may do, within what its owner's role may (for a token)."""
    rights = frozenset(PERMISSIONS.get(role, set()))
    if owner_role is not None:
        rights &= frozenset(PERMISSIONS.get(owner_role, set()))
    return rights


def open_session(store: Store, user: User, hours: float) -> tuple[str, datetime]:
    secret = new_secret()
    expires = datetime.now(UTC) + timedelta(hours=hours)
    with store.session() as s:
        s.add(Session(token_hash=digest(secret), user_id=user.id, expires_at=expires))
    return secret, expires


def close_session(store: Store, secret: str) -> None:
    with store.session() as s:
        row = s.scalar(select(Session).where(Session.token_hash == digest(secret)))
        if row is not None:
            s.delete(row)


def resolve(store: Store, secret: str | None, idle_s: float | None = None) -> Principal | None:
    """The principal a secret stands for, None if it stands for nobody (any more): a session
    expired, or unused for `idle_s`; a token revoked or expired; an owner deactivated."""
    if not secret:
        return None
    key = digest(secret)
    now = datetime.now(UTC)
    with store.session() as s:
        session = s.scalar(select(Session).where(Session.token_hash == key))
        if session is not None:
            return _session_principal(s, session, now, idle_s)
        token = s.scalar(select(ApiToken).where(ApiToken.token_hash == key))
        return None if token is None else _token_principal(s, token, now)


def _session_principal(
    s: OrmSession, session: Session, now: datetime, idle_s: float | None
) -> Principal | None:
    user = s.get(User, session.user_id)
    seen = session.last_seen_at or session.created_at
    idle = idle_s is not None and (now - seen).total_seconds() > idle_s
    if user is None or not user.active or session.expires_at < now or idle:
        return None
    if (now - seen).total_seconds() > SEEN_EVERY_S:  # one write a minute, not one a request
        session.last_seen_at = now
    return Principal(user.username, user.role, user.id, "session", rights_of(user.role))


def _token_principal(s: OrmSession, token: ApiToken, now: datetime) -> Principal | None:
    expired = token.expires_at is not None and token.expires_at < now
    owner = s.get(User, token.user_id)
    if token.revoked or expired or owner is None or not owner.active:
        return None
    token.last_used_at = now
    name = f"{owner.username}:{token.name}"
    return Principal(name, token.role, owner.id, "token", rights_of(token.role, owner.role))


def end_sessions(store: Store, user_id: int, keep: str | None = None) -> int:
    """End every session of a user but the one of secret `keep` (a password changed)."""
    kept = digest(keep) if keep else None
    with store.session() as s:
        rows = s.scalars(select(Session).where(Session.user_id == user_id)).all()
        ended = [row for row in rows if row.token_hash != kept]
        for row in ended:
            s.delete(row)
        return len(ended)


def purge_expired(store: Store) -> None:
    """Delete the sessions and tokens past their expiry: nothing opens with them any more."""
    now = datetime.now(UTC)
    with store.session() as s:
        s.execute(delete(Session).where(Session.expires_at < now))
        s.execute(delete(ApiToken).where(ApiToken.expires_at < now))
