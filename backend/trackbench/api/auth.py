"""Who is calling, for FastAPI: the session cookie or bearer token of a request or socket,
resolved to a `Principal` by service/accounts.py, and the rights a route requires.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Request, WebSocket

from trackbench.service.accounts import PERMISSIONS, Principal, resolve

COOKIE = "trackbench_session"


def _secret(headers: Mapping[str, str], cookies: Mapping[str, str]) -> str | None:
    """The bearer token if the request has one, else the session cookie."""
    authorization = headers.get("authorization")
    if authorization:
        scheme, _, value = authorization.partition(" ")
        return value.strip() if scheme.lower() == "bearer" and value.strip() else None
    return cookies.get(COOKIE)


def _unauthorized() -> HTTPException:
    return HTTPException(
        401,
        "Log in first: send Authorization: Bearer <token> or the session cookie.",
        headers={"WWW-Authenticate": "Bearer"},
    )


def presented_secret(request: Request) -> str | None:
    return _secret(request.headers, request.cookies)


def _idle_s(app: Any) -> float:
    return float(app.state.settings.session_idle_minutes) * 60.0


def principal(request: Request) -> Principal:
    """FastAPI dependency: the authenticated caller, or 401."""
    found = resolve(request.app.state.store, presented_secret(request), _idle_s(request.app))
    if found is None:
        raise _unauthorized()
    return found


def websocket_principal(websocket: WebSocket) -> Principal | None:
    secret = _secret(websocket.headers, websocket.cookies)
    return resolve(websocket.app.state.store, secret, _idle_s(websocket.app))


def require(permission: str) -> Any:
    """FastAPI dependency factory: the caller must hold `permission` (403 otherwise)."""

    def check(who: Annotated[Principal, Depends(principal)]) -> Principal:
        if not who.may(permission):
            detail = f"The {who.role} role may not do this (needs the '{permission}' right)."
            if permission in PERMISSIONS.get(who.role, set()):  # a token above its owner
                detail = f"This token's owner may no longer do this (needs '{permission}')."
            raise HTTPException(403, detail)
        return who

    return Depends(check)
