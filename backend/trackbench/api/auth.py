"""Who is calling: passwords (argon2id), login sessions and API tokens, roles.

A login creates a session whose random secret is both the bearer `access_token` and the browser's
HttpOnly, SameSite=Strict cookie; an API token (for automation) carries its own role. Only
SHA-256 digests of secrets are stored: a stolen database opens nothing. Passwords are argon2id
(argon2-cffi's defaults, RFC 9106's second recommended option).
"""

from __future__ import annotations

import functools
import hashlib
import secrets
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from typing import Annotated, Any

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from fastapi import Depends, HTTPException, Request, WebSocket
from sqlalchemy import select

from trackbench.store.db import Store
from trackbench.store.models import ApiToken, Session, User

COOKIE = "trackbench_session"
_hasher = PasswordHasher()

# what each role may do beyond reading bench status; e-stop needs only a login (issue 5)
PERMISSIONS = {
    "technician": {"read", "configure", "launch"},
    "manager": {"read", "report"},
    "admin": {"read", "report", "configure", "launch", "admin"},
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
    """The caller: a user through a session, or an API token acting with its own role."""

    username: str
    role: str
    user_id: int
    via: str  # session, token

    def may(self, permission: str) -> bool:
        return permission in PERMISSIONS.get(self.role, set())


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


def _secret(headers: Mapping[str, str], cookies: Mapping[str, str]) -> str | None:
    """The bearer token if the request has one, else the session cookie."""
    authorization = headers.get("authorization")
    if authorization:
        scheme, _, value = authorization.partition(" ")
        return value.strip() if scheme.lower() == "bearer" and value.strip() else None
    return cookies.get(COOKIE)


def resolve(store: Store, secret: str | None) -> Principal | None:
    """The principal a secret stands for, None if it stands for nobody (any more)."""
    if not secret:
        return None
    key = digest(secret)
    now = datetime.now(UTC)
    with store.session() as s:
        session = s.scalar(select(Session).where(Session.token_hash == key))
        if session is not None:
            user = s.get(User, session.user_id)
            if user is None or not user.active or session.expires_at < now:
                return None
            return Principal(user.username, user.role, user.id, "session")
        token = s.scalar(select(ApiToken).where(ApiToken.token_hash == key))
        if token is None or token.revoked:
            return None
        owner = s.get(User, token.user_id)
        if owner is None or not owner.active:
            return None
        token.last_used_at = now
        return Principal(f"{owner.username}:{token.name}", token.role, owner.id, "token")


def _unauthorized() -> HTTPException:
    return HTTPException(
        401,
        "Log in first: send Authorization: Bearer <token> or the session cookie.",
        headers={"WWW-Authenticate": "Bearer"},
    )


def presented_secret(request: Request) -> str | None:
    return _secret(request.headers, request.cookies)


def principal(request: Request) -> Principal:
    """FastAPI dependency: the authenticated caller, or 401."""
    found = resolve(request.app.state.store, presented_secret(request))
    if found is None:
        raise _unauthorized()
    return found


def websocket_principal(websocket: WebSocket) -> Principal | None:
    return resolve(websocket.app.state.store, _secret(websocket.headers, websocket.cookies))


def require(permission: str) -> Any:
    """FastAPI dependency factory: the caller must hold `permission` (403 otherwise)."""

    def check(who: Annotated[Principal, Depends(principal)]) -> Principal:
        if not who.may(permission):
            raise HTTPException(
                403, f"The {who.role} role may not do this (needs the '{permission}' right)."
            )
        return who

    return Depends(check)
