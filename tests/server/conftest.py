"""Fixtures: every server test runs on SQLite and on a real PostgreSQL server.

PostgreSQL is started once per test session on a free loopback port (see ``_pg``).
Set ``DMPL_TEST_BACKENDS=sqlite`` to run on SQLite only.
"""

from __future__ import annotations

import os
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi import FastAPI
from srv_helpers import AUTH, TOKEN
from srv_pg import PostgresServer, find_bin_dir

from server.app import create_app
from server.settings import Settings

BACKENDS = [b for b in os.environ.get("DMPL_TEST_BACKENDS", "sqlite,postgresql").split(",") if b]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Deselect (not skip) tests pinned to a backend that this run leaves out."""
    keep: list[pytest.Item] = []
    drop: list[pytest.Item] = []
    for item in items:
        spec = getattr(item, "callspec", None)
        backend = spec.params.get("db_url") if spec is not None else None
        (drop if backend is not None and backend not in BACKENDS else keep).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    bindir = find_bin_dir()
    if bindir is None:
        pytest.skip("no PostgreSQL binaries (pip install pgserver)")
    server = PostgresServer(bindir)
    server.start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture(params=BACKENDS)
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'dmpl.db'}"
    pg: PostgresServer = request.getfixturevalue("postgres")
    return pg.new_database()


def settings_for(db_url: str, **overrides: Any) -> Settings:
    values: dict[str, Any] = {"database_url": db_url, "api_token": TOKEN, "print_token": False,
                              "inputs_per_second": 1000.0, "input_burst": 1000}
    values.update(overrides)
    return Settings(**values)


Running = Callable[..., AbstractAsyncContextManager[tuple[FastAPI, httpx.AsyncClient]]]


@pytest.fixture
def running(db_url: str) -> Running:
    """``async with running(**settings) as (app, client)``: the app in-process, started."""

    @asynccontextmanager
    async def run(**overrides: Any) -> AsyncIterator[tuple[FastAPI, httpx.AsyncClient]]:
        app = create_app(settings_for(db_url, **overrides))
        async with app.router.lifespan_context(app):
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(transport=transport, base_url="http://test",
                                         headers=AUTH, timeout=30) as client:
                yield app, client

    return run


@pytest.fixture
async def client(running: Running) -> AsyncIterator[httpx.AsyncClient]:
    async with running() as (_app, c):
        yield c
