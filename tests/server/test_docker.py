"""The image and compose.yaml, built and run for real where a Docker daemon answers.

Without one (``docker info`` fails, as on a machine with the client only) these tests are
skipped and say so; tests/server/test_serve_command.py still runs the image's CMD and
HEALTHCHECK outside Docker, and web/e2e/wheel.test.mjs the wheel the image installs.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import yaml
from srv_pg import free_port

ROOT = Path(__file__).resolve().parents[2]


def _daemon() -> str | None:
    """Why Docker cannot be used here, or None when it can."""
    if shutil.which("docker") is None:
        return "no docker command"
    done = subprocess.run(["docker", "info"], capture_output=True, text=True, timeout=60,
                          check=False)
    if done.returncode != 0:
        return "no Docker daemon answers `docker info`"
    return None


_WHY = _daemon()
needs_docker = pytest.mark.skipif(
    _WHY is not None,
    reason=f"{_WHY}: the image and compose.yaml are not built or run on this machine",
)


def test_compose_file_describes_two_replicas_on_postgresql_behind_one_port() -> None:
    """What compose.yaml says, read without Docker (the run itself is below)."""
    compose = yaml.safe_load((ROOT / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == {"db", "dmpl", "proxy"}
    dmpl = services["dmpl"]
    assert dmpl["build"] == "." and dmpl["deploy"]["replicas"] == 2
    assert dmpl["environment"]["DATABASE_URL"].startswith("postgresql://")
    assert "ports" not in dmpl, "the replicas are reached through the proxy only"
    assert services["db"]["image"].startswith("postgres:")
    assert dmpl["depends_on"]["db"]["condition"] == "service_healthy"
    assert services["proxy"]["ports"] == ["${DMPL_PORT:-8000}:80"]
    nginx = compose["configs"]["nginx"]["content"]
    assert "server dmpl:8000;" in nginx and "proxy_buffering off;" in nginx


def _docker(*args: str, timeout: float = 900, env: dict[str, str] | None = None
            ) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(["docker", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, check=False, env={**os.environ, **(env or {})})
    assert done.returncode == 0, f"docker {' '.join(args)}:\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    return done


def _wait_ok(url: str, seconds: float = 120) -> None:
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        try:
            if httpx.get(url, timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.5)
    pytest.fail(f"{url} did not answer 200 in {seconds} s")


@pytest.fixture(scope="module")
def image() -> Iterator[str]:
    tag = f"dmpl-studio-test:{uuid.uuid4().hex[:8]}"
    _docker("build", "-t", tag, ".")
    try:
        yield tag
    finally:
        subprocess.run(["docker", "rmi", "-f", tag], capture_output=True, check=False)


@needs_docker
def test_the_image_runs_as_non_root_with_data_in_a_volume_and_turns_healthy(image: str) -> None:
    name = f"dmpl-test-{uuid.uuid4().hex[:8]}"
    volume = f"{name}-data"
    port = free_port()
    _docker("run", "-d", "--name", name, "-p", f"127.0.0.1:{port}:8000", "-v", f"{volume}:/data",
            "-e", "DMPL_API_TOKEN=docker-test-token", image)
    try:
        url = f"http://127.0.0.1:{port}"
        _wait_ok(url + "/healthz")
        assert "<!doctype html>" in httpx.get(url + "/").text.lower()
        assert httpx.get(url + "/widget.js").status_code == 200
        assert _docker("exec", name, "id", "-u").stdout.strip() == "10001"
        listed = httpx.get(url + "/api/policies",
                           headers={"Authorization": "Bearer docker-test-token"}).json()
        assert any(p["name"].startswith("Cake vendor") for p in listed)
        assert "dmpl-studio.db" in _docker("exec", name, "ls", "/data").stdout
        until = time.monotonic() + 120
        status = ""
        while time.monotonic() < until and status != "healthy":
            status = _docker("inspect", "--format", "{{.State.Health.Status}}", name).stdout.strip()
            time.sleep(1)
        assert status == "healthy"
    finally:
        subprocess.run(["docker", "rm", "-f", name], capture_output=True, check=False)
        subprocess.run(["docker", "volume", "rm", "-f", volume], capture_output=True, check=False)


@needs_docker
def test_compose_runs_two_replicas_on_postgresql_behind_one_port(image: str) -> None:
    project = f"dmpltest{uuid.uuid4().hex[:8]}"
    port = free_port()
    env = {"DMPL_API_TOKEN": "compose-test-token", "DMPL_PORT": str(port)}
    _docker("compose", "-p", project, "up", "-d", "--build", "--wait", env=env, timeout=1200)
    try:
        replicas = _docker("compose", "-p", project, "ps", "-q", "dmpl", env=env).stdout.split()
        assert len(replicas) == 2
        url = f"http://127.0.0.1:{port}"
        _wait_ok(url + "/healthz")
        auth = {"Authorization": "Bearer compose-test-token"}
        listed = httpx.get(url + "/api/policies", headers=auth).json()
        cake = next(p for p in listed if p["name"].startswith("Cake vendor"))
        # A conversation through the proxy, its turns landing on either replica.
        s = httpx.post(url + "/api/sessions", headers=auth,
                       json={"policy_id": cake["id"], "seed": 0}).json()
        for text in ("I'd like a cake", "no", "no"):
            r = httpx.post(url + f"/api/sessions/{s['id']}/input", headers=auth,
                           json={"text": text})
            assert r.status_code == 200, r.text
        log = httpx.get(url + f"/api/sessions/{s['id']}/events", headers=auth).json()
        assert [e["id"] for e in log["events"]] == list(range(1, len(log["events"]) + 1))
        inspect = json.loads(_docker("inspect", *replicas).stdout)
        assert all(c["State"]["Health"]["Status"] == "healthy" for c in inspect)
    finally:
        subprocess.run(["docker", "compose", "-p", project, "down", "-v"], cwd=ROOT,
                       capture_output=True, check=False, env={**os.environ, **env}, timeout=300)
