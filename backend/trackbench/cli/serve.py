"""`trackbench serve [--host H] [--port P] [--data-dir D] [--benches N | --bus B] [--certfile C
--keyfile K]`: the service, its embedded twins included (one bench each, N of them), or the bench
on bus B; HTTPS with a certificate.

Settings come from TRACKBENCH_* environment variables (api/settings.py); the options here
override them. Prints where to go and, on the very first start, where the admin's generated
password is.
"""

from __future__ import annotations

import argparse
import gc
import sys
from collections.abc import Callable

import uvicorn
from fastapi import FastAPI
from pydantic import ValidationError

from trackbench.api.app import create_app
from trackbench.api.settings import Settings
from trackbench.cli.errors import UsageError
from trackbench.pacing import normal_scheduling
from trackbench.store.lock import DataDirBusyError, DataDirLock


def settings_from(args: argparse.Namespace) -> Settings:
    given = {
        key: value
        for key, value in (
            ("host", args.host),
            ("port", args.port),
            ("data_dir", args.data_dir),
            ("bus", args.bus),
            ("benches", args.benches),
            ("tls_certfile", args.certfile),
            ("tls_keyfile", args.keyfile),
        )
        if value is not None
    }
    try:
        return Settings(**given)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "settings"
        raise UsageError(f"{where}: {first['msg']}") from None


def _announce(settings: Settings) -> Callable[[FastAPI], None]:
    def announce(app: FastAPI) -> None:
        url = f"{'https' if settings.tls else 'http'}://{settings.host}:{settings.port}"
        print(f"TrackBench on {url}  (API: {url}/docs; data: {settings.data_dir.resolve()})")
        written = app.state.first_admin_password_file
        if written:
            print(
                f"first start: user admin, its password in {written} (readable by this account "
                "only; stored hashed; delete the file once you have logged in)"
            )
        if app.state.interrupted:
            print(f"runs marked interrupted: {app.state.interrupted}")
        sys.stdout.flush()
        gc.collect()
        gc.freeze()  # the startup heap is never garbage: full collections skip it, pause less

    return announce


def run_serve(args: argparse.Namespace) -> int:
    settings = settings_from(args)
    normal_scheduling()  # its workers ask for theirs (pacing.py scheduling_for)
    try:  # one service per data directory: held until this process ends
        lock = DataDirLock(settings.data_dir).acquire()
    except DataDirBusyError as exc:
        raise UsageError(str(exc)) from None
    try:
        app = create_app(settings, _announce(settings))
        uvicorn.run(
            app,
            host=settings.host,
            port=settings.port,
            log_level="warning",
            ssl_certfile=settings.tls_certfile,
            ssl_keyfile=settings.tls_keyfile,
            # X-Forwarded-* from the configured proxy only (uvicorn's default trusts 127.0.0.1)
            proxy_headers=settings.behind_proxy,
            forwarded_allow_ips=settings.proxy_address or "",
        )
    finally:
        lock.release()
    return 0
