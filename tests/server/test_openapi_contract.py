"""The OpenAPI document is the contract (issue 12 item 11, issue 13 item 3): Schemathesis
generates requests from it, valid and invalid, for every operation but the event streams,
sends them to a real ``dmpl serve`` on loopback (SQLite, the bundled examples loaded, the
per-client limits off) with the token, and fails on any 5xx, any status the operation does
not declare, and any answer whose headers, content type or body do not match its schema.

Bounded: ``EXAMPLES`` cases per operation (about a minute in all on two cores).
"""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from srv_helpers import AUTH
from srv_process import ServerProcess

from server.app import create_app
from server.settings import Settings

EXAMPLES = 20
OFF = {f"DMPL_{action}_PER_MINUTE": "0"
       for action in ("SESSION_STARTS", "UPLOADS", "POLICY_WRITES", "JOBS")}
CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance,
          response_headers_conformance, response_schema_conformance]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    where = tmp_path_factory.mktemp("contract")
    proc = ServerProcess(f"sqlite:///{where / 'dmpl.db'}", where / "server.log", "--examples",
                         **OFF)
    proc.start()
    try:
        yield proc
    finally:
        proc.stop()
        errors = [line for line in (where / "server.log").read_text().splitlines()
                  if "unexpected error" in line or "Traceback" in line]
        assert not errors, "\n".join(errors)


# The document as the app builds it (the same the server serves at /openapi.json); loaded
# here, not from a fixture, because Schemathesis' lazy fixture loader does not run on this
# pytest.
DOCUMENT = create_app(Settings(database_url="sqlite://", api_token="x")).openapi()
schema = schemathesis.openapi.from_dict(DOCUMENT)


@schema.exclude(path_regex=r"/stream$").parametrize()
@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
def test_every_operation_keeps_its_contract(case: schemathesis.Case, server: ServerProcess) -> None:
    case.call_and_validate(base_url=server.url, headers=AUTH, checks=CHECKS, timeout=30)


def test_the_server_serves_this_document(server: ServerProcess) -> None:
    assert httpx.get(server.url + "/openapi.json", timeout=10).json() == DOCUMENT


def test_the_document_declares_every_route() -> None:
    """Each operation has a response model for its success and the error shape for each
    error it declares; none is left with FastAPI's default validation error."""
    raw = DOCUMENT
    assert "HTTPValidationError" not in raw["components"]["schemas"]
    operations = [(path, method, op) for path, ops in raw["paths"].items()
                  for method, op in ops.items()]
    assert len(operations) >= 35
    for path, method, op in operations:
        ok = [code for code in op["responses"] if code.startswith("2")]
        assert ok, (method, path)
        for code, response in op["responses"].items():
            content = response.get("content", {})
            if code.startswith("2") and code != "204":
                assert content, (method, path, code)
                schema_of = next(iter(content.values()))["schema"]
                assert schema_of, (method, path, code)
            if code[0] in "45":
                assert content["application/json"]["schema"] == {
                    "$ref": "#/components/schemas/ErrorBody"} or path == "/healthz", (path, code)
        if path.startswith("/api/"):
            assert "401" in op["responses"], (method, path)
