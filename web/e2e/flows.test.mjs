// Whole flows through the studio against a real server with a fresh SQLite database.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { describe, test } from "node:test";
import { openStudio, shot, withStudio } from "./helpers.mjs";

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
});

const row = (pointer) => page.locator(`.orow[data-pointer="${pointer}"]`);

describe("writing a policy", () => {
  test("create a policy from the list", async () => {
    await page.getByLabel("Name of the new policy").fill("Ready check");
    await shot(page, "01-policy-list");
    await page.getByRole("button", { name: "Create" }).click();
    await page.getByRole("heading", { name: "Ready check" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    assert.equal(await row("/main/@do/0").getAttribute("aria-label"), "say “Hello! Are you ready to start?”. Note: The greeting.");
    await shot(page, "02-editor-outline");
  });

  test("a mistake in the code view is flagged at its statement and fixed with the suggestion", async () => {
    await page.getByRole("tab", { name: "Code" }).click();
    const line = page.locator(".cm-line", { hasText: '"@act": "`Great, let\'s begin.`"' });
    await line.click();
    await page.keyboard.press("End");
    await page.keyboard.press("Home");
    for (let i = 0; i < 3; i++) await page.keyboard.press("ArrowRight");
    await page.keyboard.press("Shift+ArrowRight");
    await page.keyboard.type("k");
    await page.getByTestId("validity").getByText("1 error").waitFor();
    await page.locator(".cm-lint-marker-error").first().waitFor();
    await shot(page, "03-code-view-error");

    await page.getByRole("tab", { name: "Outline" }).click();
    const bad = row("/main/@do/1/@fork/0");
    await bad.locator(".badge.error").waitFor();
    assert.equal(await row("/main/@do/1/@fork/1").locator(".badge.error").count(), 0);
    // Trying the broken draft says what is wrong and where.
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByRole("button", { name: "Start conversation" }).click();
    const refused = page.getByRole("alert").filter({ hasText: "The draft cannot run" });
    await refused.getByText('Unknown key "@akt"').waitFor();
    await refused.getByRole("button", { name: "show step" }).click();
    assert.equal(await bad.getAttribute("aria-selected"), "true");
    await bad.click();
    await page.getByText('Unknown key "@akt"').first().waitFor();
    await shot(page, "04-outline-error-at-statement");
    await page.getByRole("button", { name: "Apply suggestion" }).click();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    assert.match(await bad.getAttribute("aria-label"), /say “Great, let's begin\.”/);
  });

  test("edit a step in words, undo and redo, then save with a message", async () => {
    await row("/main/@do/0").click();
    const say = page.getByLabel("Say", { exact: true });
    await say.fill("Hi! Ready?");
    await page.getByText("unsaved changes").waitFor();
    assert.match(await row("/main/@do/0").getAttribute("aria-label"), /say “Hi! Ready\?”/);
    await page.getByRole("button", { name: "Undo" }).click();
    assert.match(await row("/main/@do/0").getAttribute("aria-label"), /Hello! Are you ready to start\?/);
    await page.getByRole("button", { name: "Redo" }).click();
    assert.match(await row("/main/@do/0").getAttribute("aria-label"), /Hi! Ready\?/);
    await page.getByRole("button", { name: "Save…" }).click();
    await page.getByLabel("What changed? (optional)").fill("Shorter greeting");
    await shot(page, "05-save-dialog");
    await page.getByRole("button", { name: "Save version" }).click();
    await page.getByText("Saved as version 2.").waitFor();
  });

  test("chat with the policy, barging in while acts are still arriving", async () => {
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("button", { name: "Start conversation" }).click();
    await page.locator(".bubble.bot", { hasText: "Hi! Ready?" }).waitFor();
    await page.getByLabel("Your message").fill("yes");
    await page.getByRole("button", { name: "Send" }).click();
    await page.locator(".bubble.bot", { hasText: "Great, let's begin." }).waitFor();
    await page.getByRole("tab", { name: "Trace" }).click();
    // The act names its step in words; the pointer is on hover.
    await page.locator('.step-link[title^="/main/@do/1/@fork/0 "]', { hasText: "if the user says “yes”" }).waitFor();
    await shot(page, "06-chat");

    // Slow the bot down and answer before it has finished speaking.
    await page.getByLabel("Pace").selectOption({ label: "relaxed" });
    await page.getByLabel("Your message").fill("no");
    await page.getByRole("button", { name: "Send" }).click();
    await page.locator(".bubble.bot", { hasText: "No problem, take your time." }).first().waitFor({ timeout: 5000 });
    await page.getByLabel("Your message").fill("yes");
    await page.getByRole("button", { name: "Send" }).click();
    await page.locator(".bubble.bot.cut").first().waitFor();
    const cut = await page.locator(".bubble.bot.cut").count();
    assert.ok(cut >= 1, "the acts cut off by the barge-in are shown as cut off");
    await shot(page, "07-chat-barge-in");
  });

  test("Try it runs the unsaved draft; a restart takes the latest edits", async () => {
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("tab", { name: "Step" }).click();
    await row("/main/@do/0").click();
    await page.getByLabel("Say", { exact: true }).fill("Hello from the draft!");
    await page.getByText("unsaved changes").waitFor();
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByText("You changed the policy since this conversation started").waitFor();
    await page.getByLabel("Seed").fill("3");
    await page.getByRole("button", { name: "Restart" }).click();
    await page.locator(".bubble.bot", { hasText: "Hello from the draft!" }).waitFor();
    assert.equal(await page.getByText("You changed the policy since").count(), 0);
    await shot(page, "07b-chat-on-draft");
    await page.getByRole("button", { name: "Undo" }).click();
    await page.getByText("v2 · saved").waitFor();
  });

  test("save the conversation as a test and run it", async () => {
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("button", { name: "Restart" }).click();
    await page.locator(".bubble.bot", { hasText: "Hi! Ready?" }).waitFor();
    await page.getByLabel("Your message").fill("yes");
    await page.getByRole("button", { name: "Send" }).click();
    await page.locator(".bubble.bot", { hasText: "Great, let's begin." }).waitFor();
    await page.getByRole("button", { name: "Save as test" }).click();
    await page.getByLabel("Name of the test").fill("Says yes");
    await page.getByRole("button", { name: "Save test" }).click();
    await page.getByRole("button", { name: "Run tests (1)" }).click();
    await page.getByTestId("test-result").getByText("passes", { exact: true }).waitFor();
    // The tests download as one transcript file (by keyboard: focus the button, Enter).
    const downloadButton = page.getByRole("button", { name: "Download as transcripts" });
    await downloadButton.focus();
    const [download] = await Promise.all([page.waitForEvent("download"), page.keyboard.press("Enter")]);
    assert.equal(download.suggestedFilename(), "Ready check-tests.json");
    const transcripts = JSON.parse(readFileSync(await download.path(), "utf8"));
    assert.equal(transcripts.length, 1);
    const [transcript] = transcripts;
    assert.equal(transcript.id, "says-yes");
    assert.deepEqual({ test: transcript.meta.test, seed: transcript.meta.seed, policy: transcript.meta.policy }, { test: "Says yes", seed: 3, policy: "Ready check" });
    const said = (text) => ({ speaker: "system", intent: text, text });
    assert.deepEqual(transcript.turns.slice(0, 3), [said("Hi! Ready?"), { speaker: "user", intent: null, text: "yes" }, said("Great, let's begin.")]);
    assert.deepEqual(transcript.turns.slice(3).map((t) => t.speaker), transcript.turns.slice(3).map(() => "system"));
    assert.equal(await downloadButton.evaluate((b) => b === document.activeElement), true);
    await shot(page, "08b-tests-download");
    // A save the server refuses (names have at most 200 characters) says so and keeps nothing.
    await page.getByRole("button", { name: "Save as test" }).click();
    await page.getByLabel("Name of the test").fill("x".repeat(201));
    await page.keyboard.press("Enter");
    await page.getByRole("alert").filter({ hasText: "was not saved: String should have at most 200 characters" }).waitFor();
    await page.getByRole("button", { name: "Run tests (1)" }).waitFor();

    // The test is on the server: a fresh browser (nothing in its storage) lists it and runs it.
    // It also moves a test an older studio kept in that browser's storage to the server, once.
    const pid = (await server.api("GET", "/api/policies")).find((p) => p.name === "Ready check").id;
    const [saved] = await server.api("GET", `/api/policies/${pid}/tests`);
    assert.equal(saved.name, "Says yes");
    assert.deepEqual(saved.steps.map((s) => s.input), [{ text: "yes" }]);
    const fresh = await openStudio(server);
    try {
      const other = fresh.page;
      other.setDefaultTimeout(8000);
      const key = `dmpl-studio.tests.${pid}`;
      const old = { name: "From an old studio", seed: saved.seed, start: saved.start, steps: [] };
      await other.evaluate(([k, t]) => localStorage.setItem(k, JSON.stringify([t])), [key, old]);
      await other.goto(`${server.url}/#/policies/${pid}`);
      await other.getByRole("tab", { name: "Try it" }).click();
      await other.getByRole("button", { name: "Run tests (2)" }).click();
      const results = other.getByTestId("test-result");
      await results.filter({ hasText: "Says yes" }).getByText("passes", { exact: true }).waitFor();
      await results.filter({ hasText: "From an old studio" }).getByText("passes", { exact: true }).waitFor();
      assert.equal(await other.evaluate((k) => localStorage.getItem(k), key), null);
      assert.deepEqual((await server.api("GET", `/api/policies/${pid}/tests`)).map((t) => t.name), ["Says yes", "From an old studio"]);
      await shot(other, "08a-tests-from-the-server");
      // The first browser's "Run tests" fetches the list again: it runs the moved test too.
      await page.getByRole("button", { name: "Run tests (1)" }).click();
      await page.getByTestId("test-result").filter({ hasText: "From an old studio" }).getByText("passes", { exact: true }).waitFor();
      await page.getByRole("button", { name: "Run tests (2)" }).waitFor();
      await other.getByRole("button", { name: "Remove the test From an old studio" }).click();
      await other.getByRole("button", { name: "Run tests (1)" }).waitFor();
      assert.deepEqual((await server.api("GET", `/api/policies/${pid}/tests`)).map((t) => t.name), ["Says yes"]);
      assert.deepEqual(fresh.errors, []);
    } finally {
      await fresh.close();
    }

    // Change what the bot says and the test diverges, side by side.
    await page.getByRole("tab", { name: "Step" }).click();
    await row("/main/@do/1/@fork/0").click();
    await page.getByLabel("Say", { exact: true }).fill("Wonderful, off we go.");
    await page.getByRole("button", { name: "Save…" }).click();
    await page.getByRole("button", { name: "Save version" }).click();
    await page.getByText("Saved as version 3.").waitFor();
    await page.getByRole("tab", { name: "Try it" }).click();
    // (whatever this pane last listed: the run fetches the list, where the other browser
    // removed its test)
    await page.getByRole("button", { name: /^Run tests \(\d\)$/ }).click();
    await page.getByTestId("test-result").getByText("diverges", { exact: true }).waitFor();
    await page.getByRole("button", { name: "Run tests (1)" }).waitFor();
    assert.equal(await page.getByTestId("test-result").count(), 1);
    const table = page.getByRole("table", { name: "Divergence in Says yes" });
    await table.getByText("Wonderful, off we go.").waitFor();
    await table.getByText("Great, let's begin.").waitFor();
    await shot(page, "08-run-tests-diverges");
  });

  test("diff two versions statement by statement and restore one", async () => {
    await page.getByRole("tab", { name: "History" }).click();
    await page.getByText("Shorter greeting").waitFor();
    await page.getByLabel("Compare from version 1").check();
    await page.getByLabel("Compare to version 3").check();
    const summary = page.getByTestId("diff-summary");
    await summary.getByText("2 changed · 0 added · 0 removed").waitFor();
    const changed = page.locator(".diff tr.changed");
    await changed.filter({ hasText: "Hello! Are you ready to start?" }).filter({ hasText: "Hi! Ready?" }).waitFor();
    await shot(page, "09-history-diff");
    await page.locator(".versions li", { hasText: "v1" }).getByRole("button", { name: "Restore" }).click();
    await page.getByText("Version restored.").waitFor();
    await page.getByText("v4 · saved").waitFor();
    const v4 = await server.api("GET", "/api/policies/" + (await server.api("GET", "/api/policies")).find((p) => p.name === "Ready check").id);
    assert.equal(v4.document.main["@do"][0]["@act"], "`Hello! Are you ready to start?`");
  });

  test("the picture shows the And-Or structure and jumps to a statement", async () => {
    await page.getByRole("tab", { name: "Picture" }).click();
    const or = page.locator('.gnode.or[data-pointer="/main/@do/1"]');
    await or.waitFor();
    assert.equal(await page.locator(".gnode.and").count(), 1);
    await shot(page, "10-graph");
    await page.locator('.gnode[data-pointer="/main/@do/1/@fork/1"]').click();
    await page.getByRole("tab", { name: "Outline", selected: true }).waitFor();
    assert.equal(await row("/main/@do/1/@fork/1").getAttribute("aria-selected"), "true");
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
