"""The ``serve`` command: registration, and the Docker image's entry command run here."""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from conftest import Running
from srv_pg import free_port

from server.cli import bundled_examples, register, settings_from

ROOT = Path(__file__).resolve().parents[2]


def test_register_adds_serve_with_its_options() -> None:
    parser = argparse.ArgumentParser(prog="dmpl")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve", "--port", "9001", "--db", "sqlite:///x.db",
                              "--load", "a.json", "b.json"])
    assert (args.port, args.db, args.load) == (9001, "sqlite:///x.db", ["a.json", "b.json"])
    settings = settings_from(args)
    assert settings.database_url == "sqlite:///x.db" and settings.load == ["a.json", "b.json"]
    assert callable(args.func)


def test_bundled_examples_exist() -> None:
    names = {Path(p).stem for p in bundled_examples()}
    assert {"planet_trivia", "cake_vendor"} <= names


@pytest.mark.anyio
async def test_examples_load_once_each_by_readable_name_with_a_description(
        running: Running) -> None:
    files = bundled_examples()
    stems = [Path(f).stem for f in files]
    assert len(stems) == len(set(stems)), "one file per example"
    async with running(load=files) as (_app, client):
        listed = (await client.get("/api/policies")).json()
    assert len(listed) == len(files)
    names = [p["name"] for p in listed]
    assert len(set(names)) == len(names)
    assert not set(names) & set(stems), f"named by file stem: {set(names) & set(stems)}"
    assert "Cake vendor (dissertation, Algorithm 5 and appendix C)" in names
    assert all(isinstance(p["description"], str) and p["description"] for p in listed), listed


def test_missing_load_file_is_a_clear_error(tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "server", "serve", "--db",
                          f"sqlite:///{tmp_path / 'x.db'}", "--load", "nope.json"],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "nope.json: no such file" in out.stderr


def test_docker_entry_command_outside_docker(tmp_path: Path) -> None:
    """Run the Dockerfile's CMD with its ENV (the volume is a temp folder, host loopback), and
    its HEALTHCHECK against it; the image itself is built by tests/server/test_docker.py."""
    dockerfile = (ROOT / "Dockerfile").read_text()
    cmd = json.loads(re.search(r"^CMD (\[.*\])$", dockerfile, re.M).group(1))  # type: ignore[union-attr]
    bindir = Path(sys.executable).parent
    port = free_port()
    assert cmd[0] == "dmpl", "the image runs the installed package's own command"
    cmd = [str(bindir / "dmpl"), *cmd[1:]]
    cmd[cmd.index("--host") + 1] = "127.0.0.1"
    cmd[cmd.index("--port") + 1] = str(port)
    assert "DATABASE_URL=sqlite:////data/dmpl-studio.db" in dockerfile
    assert re.search(r"^USER dmpl$", dockerfile, re.M) and re.search(r'^VOLUME \["/data"\]$',
                                                                     dockerfile, re.M)
    # The studio is inside the wheel: the image sets no DMPL_WEB_DIR.
    assert "DMPL_WEB_DIR" not in dockerfile
    health = re.search(r"^HEALTHCHECK .*\\\n\s+CMD (\[.*\])$", dockerfile, re.M)
    assert health, "a HEALTHCHECK on /healthz"
    check = [sys.executable if c == "python" else c for c in json.loads(health.group(1))]
    check = [c.replace("127.0.0.1:8000", f"127.0.0.1:{port}") for c in check]
    data = tmp_path / "data"
    data.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ("DMPL_API_TOKEN", "DATABASE_URL", "DMPL_MIGRATIONS_DIR", "DMPL_WEB_DIR")}
    env.update(DATABASE_URL=f"sqlite:///{data / 'dmpl-studio.db'}")
    log = tmp_path / "log"
    assert subprocess.run(check, capture_output=True, timeout=30).returncode != 0, "down: unhealthy"
    with open(log, "wb") as out:
        proc = subprocess.Popen(cmd, cwd=data, env=env, stdout=out, stderr=subprocess.STDOUT)
    try:
        url = f"http://127.0.0.1:{port}"
        for _ in range(300):
            try:
                if httpx.get(url + "/healthz", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.1)
        else:
            pytest.fail("server did not start:\n" + log.read_text())
        assert subprocess.run(check, capture_output=True, timeout=30).returncode == 0
        token = re.search(r"generated API token.*\n\s+(\S+)", log.read_text())
        assert token, log.read_text()
        headers = {"Authorization": f"Bearer {token.group(1)}"}
        names = [p["name"] for p in httpx.get(url + "/api/policies", headers=headers).json()]
        assert any(n.lower().startswith("cake") for n in names)
        assert httpx.get(url + "/api/policies").status_code == 401
        assert (data / "dmpl-studio.db").exists()
        assert httpx.get(url + "/docs").status_code == 200
    finally:
        proc.terminate()
        proc.wait(15)
