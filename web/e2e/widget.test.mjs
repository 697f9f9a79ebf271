// The chat widget on somebody else's web page: a plain HTML page served from another origin on
// loopback embeds /widget.js with one <script> tag and orders a cake from the public cake vendor,
// cutting the bot off once, reloading the page in the middle, and riding out a service restart.
import assert from "node:assert/strict";
import { createServer } from "node:http";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { after, before, describe, test } from "node:test";
import { chromium } from "playwright-core";
import { CHROMIUM_ARGS, chromiumPath, repoDir, shot, startServer } from "./helpers.mjs";

const CAKE = "Cake vendor (dissertation, Algorithm 5 and appendix C)";
const ACCENT = "rgb(181, 71, 107)";

/** A site of its own: one page embedding the widget of `site.service`, on a free loopback port. */
async function site() {
  const it = { service: "" };
  const html = () => `<!doctype html><html lang="en"><head><meta charset="utf-8"><title>Bakery</title>
<style>dmpl-chat { --dmpl-chat-accent: ${ACCENT}; }</style></head>
<body><h1>Our bakery</h1><p>Fresh every morning.</p>
<script src="${it.service}/widget.js" data-policy="${CAKE}" data-title="Cake shop" data-pace="1200" async></script>
</body></html>`;
  const srv = createServer((req, res) => {
    res.writeHead(req.url === "/" ? 200 : 404, { "Content-Type": "text/html; charset=utf-8" });
    res.end(req.url === "/" ? html() : "");
  });
  await new Promise((r) => srv.listen(0, "127.0.0.1", r));
  it.origin = `http://127.0.0.1:${srv.address().port}`;
  it.url = `${it.origin}/`;
  it.close = () => new Promise((r) => srv.close(r));
  return it;
}

let service;
let shop;
let stranger;
let context;
let profile;
let page;

// The site's own origin is allowed; the stranger's page (another port) is not.
before(async () => {
  shop = await site();
  stranger = await site();
  service = await startServer({
    load: [path.join(repoDir, "examples", "cake_vendor.json")],
    env: { DMPL_CORS_ORIGINS: JSON.stringify([shop.origin]) },
  });
  shop.service = stranger.service = service.url;
  const [policy] = await service.api("GET", "/api/policies");
  await service.api("PATCH", `/api/policies/${policy.id}`, { public: true });
  profile = mkdtempSync(path.join(tmpdir(), "widget-chromium-"));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath(), args: CHROMIUM_ARGS, headless: true, viewport: { width: 1000, height: 760 },
  });
  page = context.pages()[0] ?? (await context.newPage());
  page.setDefaultTimeout(10000);
});

after(async () => {
  await context?.close();
  if (profile) rmSync(profile, { recursive: true, force: true });
  await shop?.close();
  await stranger?.close();
  await service?.stop();
});

const log = () => page.getByRole("log");
const bot = (text) => log().locator("li.bot", { hasText: text });
const said = async () =>
  (await log().locator("li:not(.note)").allInnerTexts()).map((t) => t.replace(/\s+/g, " ").trim());

async function send(text) {
  const box = page.getByRole("textbox", { name: "Message" });
  await box.fill(text);
  await box.press("Enter");
}

describe("the chat widget on another site", () => {
  test("opens from the keyboard, themed by the page, and greets at a reading pace", async () => {
    await page.goto(shop.url);
    const launcher = page.getByRole("button", { name: "Open chat: Cake shop" });
    await launcher.waitFor();
    assert.equal(await launcher.getAttribute("aria-expanded"), "false");
    assert.equal(await launcher.evaluate((b) => getComputedStyle(b).backgroundColor), ACCENT);
    await page.keyboard.press("Tab");
    assert.equal(await launcher.evaluate((b) => b.matches(":focus")), true);
    await page.keyboard.press("Enter");
    const dialog = page.getByRole("dialog", { name: "Cake shop" });
    await dialog.waitFor();
    assert.equal(await page.getByRole("button", { name: "Close chat: Cake shop" }).getAttribute("aria-expanded"), "true");
    // While the bot's lines wait their turn, it is "typing" (announced to screen readers too).
    await page.getByRole("status").filter({ hasText: "Cake shop is typing…" }).waitFor();
    await bot("Hi there! Welcome to our bakery.").waitFor();
  });

  test("a message sent while the bot is still talking cuts it off", async () => {
    // "What can I get for you today?" is still waiting its turn: the visitor does not wait.
    assert.equal(await bot("What can I get for you today?").count(), 0);
    await send("I'd like a cake");
    await bot("Do you have any cavities?").waitFor();
    assert.equal(await bot("What can I get for you today?").count(), 0, "the cut line was never shown");
    assert.deepEqual(await said(), [
      "Cake shop: Hi there! Welcome to our bakery.",
      "You: I'd like a cake",
      "Cake shop: Sure.",
      "Cake shop: Do you have any cavities?",
    ]);
    await send("no");
    await bot("And are you diabetic?").waitFor();
    await page.getByRole("status").filter({ hasText: "typing" }).waitFor({ state: "detached" });
    await shot(page, "widget-01-barge-in");
  });

  test("a reload keeps the conversation, open where it was", async () => {
    const before = await said();
    await page.reload();
    await bot("And are you diabetic?").waitFor();
    assert.deepEqual(await said(), before);
    assert.equal(await page.getByRole("dialog", { name: "Cake shop" }).isVisible(), true);
    await send("no");
    await bot("Which kind of cake would you like?").waitFor();
  });

  test("a dropped stream reconnects once the service is back", async () => {
    await service.restart({
      signal: "SIGKILL",
      down: async () => {
        await page.getByRole("status").filter({ hasText: "Reconnecting…" }).waitFor();
        await shot(page, "widget-02-reconnecting");
      },
    });
    await page.getByRole("status").filter({ hasText: "Reconnecting…" }).waitFor({ state: "detached", timeout: 30000 });
    await send("a sponge cake");
    await bot("Which flavor would you prefer?").waitFor();
    await send("what flavors are there?");
    await bot("Our sponge cakes come in chocolate or amaretto.").waitFor();
    await bot("Which flavor would you prefer?").nth(1).waitFor();
  });

  test("the order is handed over and the conversation ends", async () => {
    await send("chocolate");
    await bot("Goodbye, and enjoy!").waitFor();
    await log().getByText("The conversation has ended.").waitFor();
    assert.equal(await page.getByRole("textbox", { name: "Message" }).isDisabled(), true);
    const lines = await said();
    assert.deepEqual(lines.slice(-5), [
      "Cake shop: Our sponge cakes come in chocolate or amaretto.",
      "Cake shop: Which flavor would you prefer?",
      "You: chocolate",
      "Cake shop: Here you go, your chocolate sponge cake is ready!",
      "Cake shop: Goodbye, and enjoy!",
    ]);
    // The ending comes after the last line, and nothing was said twice across the reload.
    assert.equal((await log().locator("li").last().innerText()).trim(), "The conversation has ended.");
    assert.equal(lines.filter((l) => l === "Cake shop: Hi there! Welcome to our bakery.").length, 1);
    await shot(page, "widget-03-ended");
    // Escape closes the chat and gives the focus back to the launcher.
    await page.keyboard.press("Escape");
    const launcher = page.getByRole("button", { name: "Open chat: Cake shop" });
    assert.equal(await launcher.evaluate((b) => b.matches(":focus")), true);
  });

  test("start over begins a new conversation", async () => {
    await page.getByRole("button", { name: "Open chat: Cake shop" }).click();
    await page.getByRole("button", { name: "Start over" }).click();
    await bot("Hi there! Welcome to our bakery.").waitFor();
    const lines = await said();
    assert.equal(lines[0], "Cake shop: Hi there! Welcome to our bakery.");
    assert.ok(!lines.some((l) => l.startsWith("You:")), lines.join("\n"));
    assert.equal(await page.getByRole("textbox", { name: "Message" }).isDisabled(), false);
  });

  test("a page of an origin the service does not allow gets no chat", async () => {
    const other = await context.newPage();
    await other.goto(stranger.url);
    await other.getByRole("button", { name: "Open chat: Cake shop" }).click();
    await other.getByRole("log").getByText(/The chat is unavailable/).waitFor();
    await other.close();
  });
});
