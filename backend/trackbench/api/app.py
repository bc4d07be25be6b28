"""The FastAPI application: /api/v1, the dashboard's static files, and the service's life.

At start: migrations to head, runs left "running" by a crash marked interrupted (their data
kept), the first admin, the built-in plans and default vehicle, the embedded twin unless a bus is
configured, one monitor per bench, the run manager and its queue. At stop: the queue stopped,
running runs aborted into their safe state and stored, the twin stopped.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import secrets
from collections.abc import AsyncIterator, Callable
from pathlib import Path

import plotly
from fastapi import FastAPI
from fastapi.responses import FileResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles

from trackbench import __version__
from trackbench.api import errors
from trackbench.api.routers import (
    agents,
    alarms,
    auth,
    benches,
    calibration,
    catalog,
    live,
    plans,
    queue,
    run_data,
    runs,
)
from trackbench.api.security import BodyLimit, OriginCheck, SecurityHeaders
from trackbench.api.settings import Settings
from trackbench.bench.bus import HUB_SECRET_ENV, BusConfig
from trackbench.bench.embedded import embedded_twin
from trackbench.service import accounts
from trackbench.service.bootstrap import bench_name, ensure_admin, ensure_bench, ensure_catalog
from trackbench.service.compute import ComputePool
from trackbench.service.live import LiveHub
from trackbench.service.logins import LoginThrottle
from trackbench.service.manager import RunManager
from trackbench.service.monitor import BenchHandle, BenchMonitor
from trackbench.service.scheduler import Scheduler
from trackbench.store.db import Store, upgrade
from trackbench.store.queries import mark_interrupted

FRONTEND = Path(__file__).resolve().parents[3] / "frontend"
PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
API = "/api/v1"


def lifespan(
    settings: Settings, on_ready: Callable[[FastAPI], None] | None
) -> Callable[[FastAPI], contextlib.AbstractAsyncContextManager[None]]:
    """The service's life around the app: store, twin (unless a bus is given), monitor,
    run manager; at its end every run is stopped and the store closed."""

    @contextlib.asynccontextmanager
    async def run(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        upgrade(settings.url)
        store = Store(settings.url)
        with store.session() as s:
            app.state.interrupted = mark_interrupted(s, "the service stopped while the run went on")
        password = settings.admin_password.get_secret_value() if settings.admin_password else None
        app.state.first_admin_password_file = ensure_admin(store, password, settings.data_dir)
        await asyncio.to_thread(accounts.unknown_user_hash)  # not in the first unknown login's time
        ensure_catalog(store)
        with contextlib.ExitStack() as stack:
            monitors = _benches(settings, store, stack)
            live_hub = LiveHub()
            live_hub.bind(asyncio.get_running_loop())
            manager = RunManager(
                store,
                live_hub,
                monitors,
                ComputePool(),
                settings.data_dir,
                settings.caps,
            )
            app.state.store, app.state.live, app.state.manager = store, live_hub, manager
            app.state.monitors = monitors
            app.state.scheduler = scheduler = Scheduler(store, manager, monitors).start()
            if on_ready is not None:
                on_ready(app)
            try:
                yield
            finally:
                await asyncio.to_thread(scheduler.stop)  # nothing starts while runs stop
                await asyncio.to_thread(manager.shutdown)
                store.close()

    return run


def _benches(
    settings: Settings, store: Store, stack: contextlib.ExitStack
) -> dict[int, BenchHandle]:
    """The configured bus as bench-1, or `settings.benches` embedded twins as bench-1 … N, each
    with its monitor; `stack` stops them all."""
    if settings.bus:
        configs = [BusConfig.parse(settings.bus)]
    else:  # the twins' hubs admit only the processes that inherit this secret
        os.environ.setdefault(HUB_SECRET_ENV, secrets.token_hex(16))
        configs = [
            stack.enter_context(embedded_twin(settings.axle)) for _ in range(settings.benches)
        ]
    monitors: dict[int, BenchHandle] = {}  # agents' benches join as they connect
    for number, config in enumerate(configs, start=1):
        name = bench_name(number)
        bench_id = ensure_bench(store, name, config.describe(), settings.axle, not settings.bus)
        monitor = monitors[bench_id] = BenchMonitor(bench_id, config).start()
        stack.callback(monitor.stop)
    return monitors


def create_app(
    settings: Settings | None = None, on_ready: Callable[[FastAPI], None] | None = None
) -> FastAPI:
    """The app; `on_ready(app)` runs once the service is up (the CLI prints where to go)."""
    settings = settings or Settings()
    app = FastAPI(
        title="TrackBench",
        version=__version__,
        description="Operates a tracked-vehicle brake test bench: runs, live data, reports.",
        lifespan=lifespan(settings, on_ready),
    )
    app.state.settings = settings
    app.state.logins = LoginThrottle(max_delay_s=settings.login_max_wait_s)
    errors.install(app)
    # outermost last: headers on every answer, cross-site changes refused before their body
    # is read, then the body cap (api/security.py)
    app.add_middleware(BodyLimit)
    app.add_middleware(OriginCheck, origins=settings.origins)
    app.add_middleware(SecurityHeaders)
    for module in (
        auth,
        benches,
        calibration,
        catalog,
        plans,
        run_data,
        runs,
        queue,
        alarms,
        live,
        agents,
    ):
        app.include_router(module.router, prefix=API)

    _pages(app)
    return app


def _pages(app: FastAPI) -> None:
    """The dashboard's files and plotly.js, or /docs where there is no frontend."""

    @app.get("/static/plotly.min.js", include_in_schema=False)
    def plotly_js() -> FileResponse:
        """plotly.js from the installed plotly package: these machines have no internet."""
        return FileResponse(
            PLOTLY_JS, media_type="text/javascript", headers={"Cache-Control": "max-age=86400"}
        )

    if FRONTEND.is_dir():
        app.mount("/static", StaticFiles(directory=FRONTEND), name="static")

        @app.get("/", include_in_schema=False)
        def index() -> FileResponse:
            return FileResponse(FRONTEND / "index.html")
    else:

        @app.get("/", include_in_schema=False)
        def docs() -> RedirectResponse:
            return RedirectResponse("/docs")
