"""What every request meets before a router sees it (issue 15): a body cap, a strict Origin
check on browser requests that change something (CSRF), and the browser's security headers.

Pure ASGI middlewares: they answer before the body is parsed or the caller authenticated.

- **Body cap.** A request body over MAX_BODY_BYTES is refused with 413: at once when its
  Content-Length says so, else as soon as the streamed bytes pass it; at most the cap is held.
- **Origin (CSRF).** SameSite=Strict alone lets a page on another port of the same host (or a
  sibling subdomain) send the cookie, and body-less POSTs need no preflight. So a request that
  changes something (POST, PUT, PATCH, DELETE) and is not Bearer-authenticated must come from
  one of the service's public origins: its Origin header (or, without one, its Referer's
  origin) is checked, and a request with the session cookie but neither header is refused.
  Bearer requests are unaffected: no browser attaches the token by itself. WebSocket upgrades
  use the same rule (`origin_allowed`, called by the live socket).
- **Headers.** A Content-Security-Policy (scripts only from the service itself; no framing),
  X-Frame-Options, X-Content-Type-Options and Referrer-Policy on every response; a response
  that sets its own CSP (the report page, with its inline scripts' hashes) keeps it.
"""

from __future__ import annotations

import base64
import hashlib
import json
import re
from collections.abc import Awaitable, Callable, Collection, Iterable, MutableMapping
from typing import Any
from urllib.parse import urlsplit

from starlette.datastructures import Headers

from trackbench.api.auth import COOKIE

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
App = Callable[[Scope, Receive, Send], Awaitable[None]]

# issue 15: 1 MiB. The largest body the API takes, a plan of 10 000 steps (the admission cap),
# is ≈ 0.9 MB of JSON; everything else is a few hundred bytes
MAX_BODY_BYTES = 1 << 20
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
# plotly draws with inline styles and <style> elements, and exports images as data:/blob: URLs
POLICY = (
    "default-src 'self'; script-src 'self'{scripts}; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src 'self' data:; connect-src 'self'{sockets}; "
    "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
)
HEADERS = (
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"same-origin"),
)
HOST = re.compile(r"[A-Za-z0-9.\-]+(:\d+)?|\[[0-9A-Fa-f:.]+\](:\d+)?")
# the interactive API docs load Swagger UI from its CDN with inline scripts; they hold no data
UNPOLICED_PATHS = ("/docs", "/redoc")


def origin_of(url: str | None) -> str | None:
    """scheme://host[:port] of a URL (a Referer), lower case; None if it has none."""
    if not url:
        return None
    parts = urlsplit(url)
    if not parts.scheme or not parts.netloc:
        return None
    return f"{parts.scheme}://{parts.netloc}".lower()


def origin_allowed(headers: Headers, origins: Collection[str]) -> bool:
    """The rule for browser requests: Bearer requests pass; any other must name an allowed
    origin (Origin, else Referer's), and one with the session cookie must name one at all."""
    if "authorization" in headers:
        return True
    origin = headers.get("origin") or origin_of(headers.get("referer"))
    if origin is None:
        return COOKIE not in _cookies(headers)
    return origin.lower() in origins


def script_hashes(html: str) -> list[str]:
    """CSP source expressions ('sha256-…') of every inline <script> in a page."""
    bodies = re.findall(r"<script(?![^>]*\bsrc=)[^>]*>(.*?)</script>", html, flags=re.S)
    return [
        "'sha256-" + base64.b64encode(hashlib.sha256(b.encode()).digest()).decode() + "'"
        for b in bodies
    ]


def policy(scripts: Iterable[str] = (), host: str | None = None) -> str:
    """The Content-Security-Policy: `scripts` added to script-src, the live socket's host to
    connect-src ('self' does not cover ws: in every browser); a Host that is not a plain
    host[:port] is left out."""
    plain = host is not None and HOST.fullmatch(host) is not None
    sockets = f" ws://{host} wss://{host}" if plain else ""
    extra = "".join(f" {s}" for s in scripts)
    return POLICY.format(scripts=extra, sockets=sockets)


def _cookies(headers: Headers) -> set[str]:
    names = set()
    for part in headers.get("cookie", "").split(";"):
        name, _, _ = part.strip().partition("=")
        if name:
            names.add(name)
    return names


async def _refuse(send: Send, status: int, detail: str) -> None:
    body = json.dumps({"detail": detail}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                (b"connection", b"close"),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


class BodyLimit:
    """413 for a body over `limit` bytes, before anything reads it."""

    def __init__(self, app: App, limit: int = MAX_BODY_BYTES) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in UNSAFE_METHODS:
            await self.app(scope, receive, send)
            return
        too_large = f"The request body is over {self.limit} bytes."
        length = Headers(scope=scope).get("content-length")
        if length is not None and (not length.isdigit() or int(length) > self.limit):
            await _refuse(send, 413, too_large)
            return
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.limit:
                await _refuse(send, 413, too_large)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body, replayed = b"".join(chunks), False

        async def replay() -> Message:
            nonlocal replayed
            if replayed:
                return await receive()
            replayed = True
            return {"type": "http.request", "body": body, "more_body": False}

        await self.app(scope, replay, send)


class OriginCheck:
    """403 for a browser request that changes something from an origin not the service's."""

    def __init__(self, app: App, origins: Collection[str]) -> None:
        self.app, self.origins = app, frozenset(o.lower() for o in origins)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        changes = scope["type"] == "http" and scope["method"] in UNSAFE_METHODS
        if changes and not origin_allowed(Headers(scope=scope), self.origins):
            await _refuse(
                send,
                403,
                "This request comes from another site (its Origin is not the service's): "
                "refused as a cross-site request forgery.",
            )
            return
        await self.app(scope, receive, send)


class SecurityHeaders:
    """The security headers on every HTTP response (module docstring)."""

    def __init__(self, app: App) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        policed = not scope["path"].startswith(UNPOLICED_PATHS)
        host = Headers(scope=scope).get("host")

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                names = {name.lower() for name, _ in headers}
                headers += [(n, v) for n, v in HEADERS if n not in names]
                if policed and b"content-security-policy" not in names:
                    headers.append((b"content-security-policy", policy(host=host).encode()))
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, with_headers)
