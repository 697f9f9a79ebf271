"""The application factory."""

from __future__ import annotations

import asyncio
import inspect
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from dmpl_core.nlu import ExampleClassifier, allow_embeddings
from server import _gc, errors
from server._core import ProgramCache
from server._loader import load_files
from server._studio import studio_dir
from server.api import (
    channel,
    health,
    policies,
    policy_tests,
    rescore,
    sessions,
    synthesis,
    textsyntax,
    transcripts,
)
from server.api.hot_routes import HotRoutes
from server.auth import setup_tokens
from server.db.engine import Database
from server.db.migrate import upgrade
from server.deps import Services
from server.jobs.runner import JobRunner
from server.limits import (
    ACTIONS,
    BodyLimit,
    ClientLimits,
    LiveCap,
    RateLimiter,
    upload_limit,
)
from server.runtime.manager import SessionManager
from server.settings import Settings

log = logging.getLogger(__name__)


def _warm_nlu() -> None:
    """Build a classifier once, so that the first conversation of the process does not
    wait for numpy to load (the classifier no longer needs scikit-learn, which took about
    a second: see ``dmpl_core._nlu_index``)."""
    ExampleClassifier({"warm": ["up"]}).classify("warm up")


WARM_UP_AFTER_S = 1.0
"""How long after the start the classifier's warm-up begins: once the service answers, not
while it binds (an import holds the GIL, so one running beside the start delayed it)."""


async def _warm_after_ready() -> None:
    """The warm-up, once the service answers: importing numpy is ≈ 0.23 s of CPU, a fifth
    of a start, and neither a health check nor the authoring API needs it. A conversation
    that comes sooner imports it itself, as it would without the warm-up."""
    await asyncio.sleep(WARM_UP_AFTER_S)
    try:
        await run_in_threadpool(_warm_nlu)
    except Exception:  # (a warm-up that fails costs the first conversation the import)
        log.exception("the classifier's warm-up failed")
        return
    _gc.settle()  # numpy's objects live as long as the process


def _telemetry(settings: Settings) -> dict[str, Any]:
    """FastAPI's OpenTelemetry hooks (in the versions that have them) off unless asked for:
    checking per request whether a provider is configured cost ≈ 3% of a chat turn, and the
    service configures none itself."""
    if settings.telemetry or "telemetry" not in inspect.signature(FastAPI).parameters:
        return {}
    return {"telemetry": {"tracing": False, "metrics": False, "logs": False}}


def create_app(settings: Settings | None = None) -> FastAPI:
    """A ready-to-serve app; the database is migrated and sessions recovered on startup."""
    settings = settings or Settings()
    # A chat turn must not load the embedding model unless the operator chose it (docs/nlu.md).
    allow_embeddings(settings.nlu_embeddings)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        db = Database(settings.database_url)
        await run_in_threadpool(upgrade, db.engine)
        tokens = await run_in_threadpool(setup_tokens, db, settings.api_token,
                                         settings.print_token, settings.api_tokens)
        if settings.load:
            await run_in_threadpool(load_files, db, settings.load)
        programs = ProgramCache()
        runtime = SessionManager(settings, db, programs)
        jobs = JobRunner(db, settings.synthesis_workers, settings.synthesis_max_attempts)
        await run_in_threadpool(jobs.open)
        jobs.resume()
        app.state.services = Services(
            settings=settings, db=db, tokens=tokens, programs=programs,
            limiter=RateLimiter(settings.inputs_per_second, settings.input_burst),
            runtime=runtime, jobs=jobs,
            client_limits=ClientLimits(
                {a: getattr(settings, f"{a}_per_minute") for a in ACTIONS},
                {a: getattr(settings, f"{a}_burst") for a in ACTIONS}),
            live_cap=LiveCap(settings.max_live_sessions_per_policy),
        )
        runtime.on_forget = app.state.services.live_cap.forget
        await runtime.listen()
        await runtime.recover()
        _gc.settle(collect=True)
        warm = asyncio.create_task(_warm_after_ready())
        try:
            yield
        finally:
            warm.cancel()  # (a warm-up already under way is let finish)
            await asyncio.gather(warm, return_exceptions=True)
            await runtime.shutdown()
            await jobs.shutdown()
            db.dispose()

    app = FastAPI(
        title="DMPL Studio service",
        version="0.1.0",
        description="Author, validate and run DMPL dialogue policies.",
        lifespan=lifespan,
        **_telemetry(settings),
    )
    errors.install(app)
    # The chat paths first: routes are matched in order (each a regular expression, ≈ 10%
    # of a channel message's time when its route came seventh), and chat turns are most
    # requests. The prefixes are disjoint, so the order changes no answer.
    for router in (channel.router, sessions.router, health.router, policies.router,
                   textsyntax.router, transcripts.router, synthesis.router, rescore.router,
                   policy_tests.router):
        app.include_router(router)
    # Innermost of the middleware: inside the body limit and CORS, which apply to it.
    app.add_middleware(HotRoutes, routers=[channel.router, sessions.router])
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["*"],
            allow_headers=["*"],
        )
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes,
                       uploads={"/api/transcripts": upload_limit(settings.max_transcript_bytes)})
    studio = studio_dir(settings.web_dir)
    if studio is not None:
        app.mount("/", StaticFiles(directory=studio, html=True), name="studio")
    return app
