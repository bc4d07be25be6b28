"""Login and logout, who am I; users, API tokens and the audit log (admin)."""

from __future__ import annotations

import math
from datetime import UTC, datetime, timedelta
from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Request, Response
from sqlalchemy import func, select

from trackbench.api import auth
from trackbench.api.auth import COOKIE
from trackbench.api.deps import Admin, Anyone, Id, StoreDep, audit, not_found
from trackbench.api.schemas import (
    LoginIn,
    LoginOut,
    Me,
    TokenIn,
    TokenOut,
    UserIn,
    UserOut,
    UserPatch,
)
from trackbench.service import accounts
from trackbench.service.logins import LoginThrottle, TooManyAttemptsError
from trackbench.store.models import ApiToken, AuditEntry, User

router = APIRouter(tags=["auth"])


@router.post(
    "/auth/login",
    response_model=LoginOut,
    responses={
        401: {"description": "wrong credentials; Retry-After when the failure started a wait"},
        429: {"description": "too many failed logins, or logins at once: see Retry-After"},
    },
)
def login(body: LoginIn, request: Request, response: Response, db: StoreDep) -> LoginOut:
    """A session: the token for `Authorization: Bearer …`, and the same as an HttpOnly cookie.
    Throttled per user name and per client (service/logins.py)."""
    throttle: LoginThrottle = request.app.state.logins
    client = request.client.host if request.client else "unknown"
    try:
        throttle.check(body.username, client)
        with throttle.hash_slot():
            with db.session() as s:
                user = s.scalar(select(User).where(User.username == body.username))
            stored = accounts.unknown_user_hash() if user is None else user.password_hash
            matches = accounts.verify_password(stored, body.password)
    except TooManyAttemptsError as exc:
        raise HTTPException(
            429, str(exc), headers={"Retry-After": _retry_after(exc.retry_after_s)}
        ) from None
    if user is None or not user.active or not matches:
        for key, failures in throttle.failed(body.username, client):
            audit(db, body.username, "login_failed", key, failures=failures)
        raise HTTPException(
            401,
            "Wrong user name or password.",
            headers=_failed_headers(throttle, body.username, client),
        )
    throttle.succeeded(body.username, client)
    accounts.purge_expired(db)
    secret, expires = accounts.open_session(db, user, request.app.state.settings.session_hours)
    response.set_cookie(
        COOKIE,
        secret,
        httponly=True,
        samesite="strict",
        secure=request.app.state.settings.cookie_secure,
        max_age=int(request.app.state.settings.session_hours * 3600),
        path="/",
    )
    audit(db, user.username, "login")
    return LoginOut(access_token=secret, username=user.username, role=user.role, expires_at=expires)


def _retry_after(wait_s: float) -> str:
    """Whole seconds, rounded up: a client that waits them is not refused again."""
    return str(math.ceil(wait_s))


def _failed_headers(throttle: LoginThrottle, username: str, client: str) -> dict[str, str]:
    """A failure that started (or lengthened) a wait says how long, as a 429 would."""
    headers = {"WWW-Authenticate": "Bearer"}
    wait = throttle.wait_s(username, client)
    if wait > 0.0:
        headers["Retry-After"] = _retry_after(wait)
    return headers


@router.post("/auth/logout", status_code=204)
def logout(request: Request, response: Response, who: Anyone, db: StoreDep) -> Response:
    secret = auth.presented_secret(request)
    if secret and who.via == "session":
        accounts.close_session(db, secret)
    response.delete_cookie(COOKIE, path="/")
    response.status_code = 204
    return response


@router.get("/auth/me", response_model=Me)
def me(who: Anyone) -> Me:
    return Me(username=who.username, role=who.role, via=who.via, rights=sorted(who.rights))


@router.get("/users", response_model=list[UserOut])
def users(_: Admin, db: StoreDep) -> list[UserOut]:
    with db.session() as s:
        return [UserOut.model_validate(u) for u in s.scalars(select(User).order_by(User.id))]


@router.post(
    "/users", response_model=UserOut, status_code=201, responses={409: {"description": "exists"}}
)
def create_user(body: UserIn, who: Admin, db: StoreDep) -> UserOut:
    with db.session() as s:
        if s.scalar(select(User.id).where(User.username == body.username)) is not None:
            raise HTTPException(409, f"A user {body.username} exists already.")
        user = User(
            username=body.username,
            password_hash=accounts.hash_password(body.password),
            role=body.role,
        )
        s.add(user)
        s.flush()
        out = UserOut.model_validate(user)
    audit(db, who.username, "user_created", body.username, role=body.role)
    return out


@router.patch(
    "/users/{user_id}",
    response_model=UserOut,
    responses={409: {"description": "it would leave no active admin"}},
)
def update_user(
    user_id: Id, body: UserPatch, request: Request, who: Admin, db: StoreDep
) -> UserOut:
    """Role, active, password. A new password ends the user's other sessions; the last active
    admin can be neither demoted nor deactivated."""
    with db.session() as s:
        user = s.get(User, user_id)
        if user is None:
            raise not_found("user", user_id)
        leaves_admins = (body.role not in (None, "admin")) or body.active is False
        if user.role == "admin" and user.active and leaves_admins:
            others = s.scalar(
                select(func.count())
                .select_from(User)
                .where(User.role == "admin", User.active, User.id != user.id)
            )
            if not others:
                raise HTTPException(409, f"{user.username} is the last active admin.")
        if body.role is not None:
            user.role = body.role
        if body.active is not None:
            user.active = body.active
        if body.password is not None:
            user.password_hash = accounts.hash_password(body.password)
        out = UserOut.model_validate(user)
    if body.password is not None:
        accounts.end_sessions(db, user_id, keep=auth.presented_secret(request))
    changed = sorted(body.model_dump(exclude_none=True, exclude={"password"}))
    audit(
        db,
        who.username,
        "user_changed",
        out.username,
        fields=changed + (["password"] if body.password else []),
    )
    return out


def _token_out(t: ApiToken, secret: str | None = None) -> TokenOut:
    """The token as stored; its secret only in the answer that created it."""
    return TokenOut.model_validate(t).model_copy(update={"token": secret})


@router.get("/tokens", response_model=list[TokenOut])
def tokens(_: Admin, db: StoreDep) -> list[TokenOut]:
    with db.session() as s:
        return [_token_out(t) for t in s.scalars(select(ApiToken).order_by(ApiToken.id))]


@router.post("/tokens", response_model=TokenOut, status_code=201)
def create_token(body: TokenIn, who: Admin, db: StoreDep) -> TokenOut:
    """An API token for automation, with its own role (within its owner's) and an expiry; the
    secret is in this answer only."""
    secret, now = accounts.new_secret(), datetime.now(UTC)
    with db.session() as s:
        token = ApiToken(
            name=body.name,
            token_hash=accounts.digest(secret),
            role=body.role,
            user_id=who.user_id,
            created_at=now,
            expires_at=now + timedelta(days=body.days),
        )
        s.add(token)
        s.flush()
        out = _token_out(token, secret)
    audit(db, who.username, "token_created", body.name, role=body.role)
    return out


@router.delete("/tokens/{token_id}", status_code=204)
def revoke_token(token_id: Id, who: Admin, db: StoreDep) -> Response:
    with db.session() as s:
        token = s.get(ApiToken, token_id)
        if token is None:
            raise not_found("token", token_id)
        token.revoked = True
        name = token.name
    audit(db, who.username, "token_revoked", name)
    return Response(status_code=204)


@router.get("/audit")
def audit_log(
    _: Admin,
    db: StoreDep,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0,
) -> list[dict[str, object]]:
    """The audit log, newest first."""
    with db.session() as s:
        rows = s.scalars(
            select(AuditEntry).order_by(AuditEntry.id.desc()).limit(limit).offset(offset)
        )
        return [
            {
                "at": r.at.isoformat(),
                "actor": r.actor,
                "action": r.action,
                "target": r.target,
                "detail": r.detail,
            }
            for r in rows
        ]
