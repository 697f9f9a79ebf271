"""The application factory."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from dmpl_core.nlu import ExampleClassifier
from server import _gc, errors
from server._core import ProgramCache
from server._loader import load_files
from server.api import (
    channel,
    health,
    policies,
    policy_tests,
    sessions,
    synthesis,
    textsyntax,
    transcripts,
)
from server.auth import setup_tokens
from server.db.engine import Database
from server.db.migrate import upgrade
from server.deps import Services
from server.jobs.runner import JobRunner
from server.limits import BodyLimit, RateLimiter
from server.runtime.manager import SessionManager
from server.settings import Settings


def _warm_nlu() -> None:
    """Build a classifier once, so that the first conversation of the process does not
    wait about a second for scikit-learn to load."""
    ExampleClassifier({"warm": ["up"]}).classify("warm up")


def create_app(settings: Settings | None = None) -> FastAPI:
    """A ready-to-serve app; the database is migrated and sessions recovered on startup."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        db = Database(settings.database_url)
        await run_in_threadpool(upgrade, db.engine)
        tokens = await run_in_threadpool(setup_tokens, db, settings.api_token,
                                         settings.print_token)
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
        )
        await runtime.listen()
        await runtime.recover()
        await run_in_threadpool(_warm_nlu)
        _gc.settle(collect=True)
        try:
            yield
        finally:
            await runtime.shutdown()
            await jobs.shutdown()
            db.dispose()

    app = FastAPI(
        title="DMPL Studio service",
        version="0.1.0",
        description="Author, validate and run DMPL dialogue policies.",
        lifespan=lifespan,
    )
    errors.install(app)
    # Sessions first: routes are matched in order, and chat turns are most requests.
    for router in (sessions.router, health.router, policies.router, textsyntax.router,
                   transcripts.router, synthesis.router, channel.router, policy_tests.router):
        app.include_router(router)
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["*"],
            allow_headers=["*"],
        )
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)
    if settings.web_dir and Path(settings.web_dir).is_dir():
        app.mount("/", StaticFiles(directory=settings.web_dir, html=True), name="studio")
    return app
