// The package as a user gets it: `python -m build` makes the sdist and, from it, the wheel; the
// wheel goes into a fresh virtual environment with no extras; `dmpl serve` runs from there (no
// variable set, away from the checkout), migrates a fresh database and serves the studio at /.
// Run by tests/web/test_studio.py::test_installed_wheel (not with the other flows: it builds).
import assert from "node:assert/strict";
import { execFileSync, spawn } from "node:child_process";
import { mkdtempSync, readdirSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import path from "node:path";
import { after, before, describe, test } from "node:test";
import { chromium } from "playwright-core";
import { CHROMIUM_ARGS, chromiumPath, python, repoDir } from "./helpers.mjs";

const TOKEN = "wheel-e2e-token";
let work;
let wheel;
let sdist;
let venvPython;
let server;
let url;
const logs = [];

const run = (cmd, args, options = {}) =>
  execFileSync(cmd, args, { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"], maxBuffer: 64 << 20, ...options });

/** The names inside a wheel (zip) or an sdist (tar.gz), read with the standard library. */
const listing = (archive) =>
  JSON.parse(run(python(), ["-c", `import json, sys, tarfile, zipfile
p = sys.argv[1]
names = zipfile.ZipFile(p).namelist() if p.endswith(".whl") else tarfile.open(p).getnames()
print(json.dumps(names))`, archive]));

function freePort() {
  return new Promise((resolve) => {
    const srv = createServer();
    srv.listen(0, "127.0.0.1", () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

before(async () => {
  work = mkdtempSync(path.join(tmpdir(), "wheel-e2e-"));
  const dist = path.join(work, "dist");
  // --no-isolation: the build backend (hatchling) is a dev dependency already, which saves
  // setting up two throwaway environments; what goes into the wheel is the same.
  run(python(), ["-m", "build", "--no-isolation", "--outdir", dist, repoDir], { cwd: repoDir });
  const files = readdirSync(dist);
  wheel = path.join(dist, files.find((f) => f.endsWith(".whl")));
  sdist = path.join(dist, files.find((f) => f.endsWith(".tar.gz")));
  // A fresh environment: the base interpreter, no pip of its own (the checkout's pip installs
  // into it, from the same cache), no extras.
  const base = run(python(), ["-c", "import sys; print(sys.base_prefix)"]).trim();
  run(path.join(base, "bin", "python3"), ["-m", "venv", "--without-pip", path.join(work, "venv")]);
  venvPython = path.join(work, "venv", "bin", "python");
  run(python(), ["-m", "pip", "--python", venvPython, "install", "-q", wheel]);

  const port = await freePort();
  url = `http://127.0.0.1:${port}`;
  const env = { ...process.env, DMPL_API_TOKEN: TOKEN };
  for (const k of ["DMPL_WEB_DIR", "DMPL_MIGRATIONS_DIR", "PYTHONPATH", "DATABASE_URL", "VIRTUAL_ENV"]) delete env[k];
  server = spawn(path.join(work, "venv", "bin", "dmpl"), ["serve", "--port", String(port), "--log-level", "warning"], {
    cwd: work, env, stdio: ["ignore", "pipe", "pipe"],
  });
  server.stdout.on("data", (d) => logs.push(String(d)));
  server.stderr.on("data", (d) => logs.push(String(d)));
  const until = Date.now() + 90000;
  for (;;) {
    if (server.exitCode !== null) throw new Error(`dmpl serve exited (${server.exitCode}):\n${logs.join("")}`);
    try {
      if ((await fetch(url + "/healthz")).ok) break;
    } catch {
      // not listening yet
    }
    if (Date.now() > until) throw new Error(`dmpl serve did not come up:\n${logs.join("")}`);
    await new Promise((r) => setTimeout(r, 200));
  }
});

after(async () => {
  if (server && server.exitCode === null) {
    server.kill("SIGTERM");
    await new Promise((r) => server.once("exit", r));
  }
  if (work) rmSync(work, { recursive: true, force: true });
});

describe("the installed wheel", () => {
  test("carries the studio, the widget and the migrations; the sdist, what rebuilds them", () => {
    const inWheel = listing(wheel);
    for (const name of ["server/studio/index.html", "server/studio/widget.js", "server/migrations/env.py",
      "server/migrations/versions/0001_initial_schema.py", "dmpl_core/examples/cake_vendor.json"]) {
      assert.ok(inWheel.includes(name), `${name} is not in the wheel`);
    }
    assert.ok(!inWheel.some((n) => n.startsWith("migrations/") || n.startsWith("web/")), "no stray top-level folder");
    const inSdist = listing(sdist).map((n) => n.split("/").slice(1).join("/"));
    for (const name of ["pyproject.toml", "hatch_build.py", "web/package.json", "web/package-lock.json",
      "web/src/main.tsx", "web/src/widget/main.ts", "web/vite.widget.config.ts", "migrations/env.py",
      "web/dist/index.html", "web/dist/widget.js"]) {
      assert.ok(inSdist.includes(name), `${name} is not in the sdist`);
    }
    assert.ok(!inSdist.some((n) => n.includes("node_modules/")), "node_modules stays out of the sdist");
  });

  test("runs from the environment, not from the checkout, and migrated a fresh database", async () => {
    const where = run(venvPython, ["-c", "import server; print(server.__file__)"], { cwd: work }).trim();
    assert.ok(where.startsWith(path.join(work, "venv")), where);
    const head = run(python(), ["-c", `from alembic.script import ScriptDirectory
from server.db.migrate import alembic_config
print(ScriptDirectory.from_config(alembic_config()).get_current_head())`], { cwd: repoDir }).trim();
    const stamped = run(venvPython, ["-c", `import sqlite3
print(sqlite3.connect("dmpl-studio.db").execute("SELECT version_num FROM alembic_version").fetchone()[0])`], { cwd: work }).trim();
    assert.equal(stamped, head);
    const r = await fetch(url + "/api/policies", { headers: { Authorization: `Bearer ${TOKEN}` } });
    assert.equal(r.status, 200);
    assert.deepEqual(await r.json(), []);
    const widget = await fetch(url + "/widget.js");
    assert.equal(widget.status, 200);
    assert.match(widget.headers.get("content-type"), /javascript/);
  });

  test("serves the studio at / to Chromium", async () => {
    const profile = mkdtempSync(path.join(tmpdir(), "wheel-chromium-"));
    const context = await chromium.launchPersistentContext(profile, {
      executablePath: chromiumPath(), args: CHROMIUM_ARGS, headless: true,
    });
    try {
      const page = context.pages()[0] ?? (await context.newPage());
      const errors = [];
      page.on("pageerror", (e) => errors.push(String(e)));
      await page.goto(`${url}/#token=${TOKEN}`);
      await page.getByLabel("Name of the new policy").waitFor({ timeout: 15000 });
      assert.deepEqual(errors, []);
    } finally {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    }
  });
});
