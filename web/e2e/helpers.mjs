// Shared setup for the studio's flow tests: a real server on a fresh SQLite file, and Chromium.
import { spawn } from "node:child_process";
import { existsSync, mkdtempSync, mkdirSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { after, before } from "node:test";

const here = path.dirname(fileURLToPath(import.meta.url));
export const webDir = path.resolve(here, "..");
export const repoDir = path.resolve(webDir, "..");
export const artifacts = path.resolve(repoDir, "test-artifacts", "studio");
export const TOKEN = "studio-e2e-token";

export const CHROMIUM_ARGS = [
  "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
];

/** CHROMIUM_PATH, else the first `chromium` or `chromium-browser` on PATH. */
export function chromiumPath() {
  if (process.env.CHROMIUM_PATH) return process.env.CHROMIUM_PATH;
  for (const dir of (process.env.PATH || "").split(path.delimiter)) {
    for (const name of ["chromium", "chromium-browser"]) {
      const candidate = path.join(dir, name);
      if (dir && existsSync(candidate)) return candidate;
    }
  }
  throw new Error("Chromium is not installed: set CHROMIUM_PATH or put chromium on PATH");
}

export function python() {
  return process.env.DMPL_PYTHON || path.join(repoDir, ".venv", "bin", "python");
}

function freePort() {
  return new Promise((resolve, reject) => {
    const srv = createServer();
    srv.unref();
    srv.on("error", reject);
    srv.listen(0, "127.0.0.1", () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

async function waitHealthy(url, proc, logs, timeoutMs = 90000) {
  const until = Date.now() + timeoutMs;
  while (Date.now() < until) {
    if (proc.exitCode !== null) throw new Error(`the server exited (${proc.exitCode}):\n${logs.join("")}`);
    try {
      const r = await fetch(url + "/healthz");
      if (r.ok) return;
    } catch {
      // not listening yet
    }
    await new Promise((r) => setTimeout(r, 150));
  }
  throw new Error(`the server did not become healthy in ${timeoutMs} ms:\n${logs.join("")}`);
}

/**
 * Start `python -m server serve` on a free port with a fresh SQLite database serving web/dist.
 * `env` adds variables; `restart()` stops the process and starts it again on the same port and
 * database (a dropped connection for clients, then the same service back).
 */
export async function startServer({ load = [], env = {} } = {}) {
  const dir = mkdtempSync(path.join(tmpdir(), "studio-e2e-"));
  const port = await freePort();
  const db = `sqlite:///${path.join(dir, "studio.sqlite3")}`;
  const args = ["-m", "server", "serve", "--port", String(port), "--db", db, "--log-level", "warning"];
  if (load.length) args.push("--load", ...load);
  const logs = [];
  const url = `http://127.0.0.1:${port}`;
  let proc;
  const spawnServer = async () => {
    proc = spawn(python(), args, {
      cwd: repoDir,
      env: { ...process.env, DMPL_API_TOKEN: TOKEN, DMPL_WEB_DIR: path.join(webDir, "dist"), DMPL_PRINT_TOKEN: "false", ...env },
      stdio: ["ignore", "pipe", "pipe"],
    });
    proc.stdout.on("data", (d) => logs.push(String(d)));
    proc.stderr.on("data", (d) => logs.push(String(d)));
    try {
      await waitHealthy(url, proc, logs);
    } catch (e) {
      // Not left running behind a failed start: nobody would stop it.
      if (proc.exitCode === null) proc.kill("SIGKILL");
      throw e;
    }
  };
  const halt = async (signal = "SIGTERM") => {
    proc.kill(signal);
    await new Promise((r) => (proc.exitCode !== null ? r() : proc.once("exit", r)));
  };
  await spawnServer();
  return {
    url,
    logs,
    async stop() {
      await halt();
      rmSync(dir, { recursive: true, force: true });
    },
    /** `signal`: SIGKILL for a crash; `down` runs while the service is away. */
    async restart({ signal = "SIGTERM", down = async () => {} } = {}) {
      await halt(signal);
      await down();
      await spawnServer();
    },
    /** Call the API directly (for arranging a test, never for checking what the page shows). */
    async api(method, route, body) {
      const r = await fetch(url + route, {
        method,
        headers: { Authorization: `Bearer ${TOKEN}`, "Content-Type": "application/json" },
        body: body === undefined ? undefined : JSON.stringify(body),
      });
      const text = await r.text();
      if (!r.ok) throw new Error(`${method} ${route}: ${r.status} ${text}`);
      return text ? JSON.parse(text) : null;
    },
  };
}

/** Chromium with a fresh profile directory, and a 1280×800 page signed in to the studio. */
export async function openStudio(server, { width = 1280, height = 800 } = {}) {
  const profile = mkdtempSync(path.join(tmpdir(), "studio-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath(),
    args: CHROMIUM_ARGS,
    headless: true,
    viewport: { width, height },
    acceptDownloads: true,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`${server.url}/#token=${TOKEN}`);
  // The studio keeps the token and drops it from the address; a navigation before that loses it.
  await page.waitForFunction(() => !window.location.hash.includes("token="));
  return {
    page,
    errors,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/**
 * One fresh server and one signed-in studio for the whole file: registers the `before` and
 * `after` hooks and hands `{ server, studio, page }` to `ready`, which finishes the setup.
 */
export function withStudio(ready = async () => {}) {
  let server;
  let studio;
  before(async () => {
    server = await startServer();
    studio = await openStudio(server);
    studio.page.setDefaultTimeout(8000);
    await ready({ server, studio, page: studio.page });
  });
  after(async () => {
    await studio?.close();
    await server?.stop();
  });
}

export async function shot(page, name) {
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: path.join(artifacts, `${name}.png`) });
}

/** Scroll ``page``'s virtualised policy outline until a row matching ``name`` is rendered; return it. */
export async function findRow(page, name) {
  const row = page.getByRole("treeitem", { name }).first();
  const outline = page.getByRole("tree", { name: "Policy outline" });
  for (let top = 0; top < 40000; top += 400) {
    if (await row.count()) return row;
    await outline.evaluate((el, y) => { el.scrollTop = y; }, top);
    await page.waitForTimeout(30);
  }
  throw new Error(`no outline row ${name}`);
}
