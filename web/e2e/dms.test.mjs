// The code view as DMS (the W3C Dialogue Manager Script): show a policy as a script, edit it
// there, see mistakes by line and column, and a policy that does not fit says why.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { repoDir, shot, withStudio } from "./helpers.mjs";

let server;
let studio;
let page;
let gameId;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  const text = readFileSync(path.join(repoDir, "examples", "guessing_game.dms"), "utf8");
  const { document } = await server.api("POST", "/api/compile", { text, syntax: "dms" });
  const created = await server.api("POST", "/api/policies", { name: "Guessing game", document });
  gameId = created.id;
  await page.goto(`${server.url}/#/policies/${gameId}`);
  await page.getByRole("tree", { name: "Policy outline" }).waitFor();
});

const script = () => page.getByLabel("Policy as DMS");
const win = () => page.locator('.orow[data-pointer="/main/@do/2/@fork/2/@do/0"]');

describe("the code view as DMS", () => {
  test("a policy is shown as its DMS script", async () => {
    await page.getByRole("tab", { name: "Code" }).click();
    await page.getByRole("tab", { name: "DMS" }).click();
    await script().getByText("input -> response {").waitFor();
    const text = await script().innerText();
    assert.match(text, /act "Guess the number!"/);
    assert.match(text, /^\/\/ The DMS tutorial's guessing game/);  // the file's comment, kept as a note
    assert.match(text, /to_num\(response\) > secret_number \{/);
    await shot(page, "30-code-view-dms");
  });

  test("editing the script changes the policy", async () => {
    const line = page.locator(".cm-line", { hasText: 'act "You win!"' });
    await line.click();
    await page.keyboard.press("End");
    for (let i = 0; i < 2; i++) await page.keyboard.press("ArrowLeft");
    await page.keyboard.type(" again");
    await page.locator(".editor-head .status", { hasText: "unsaved changes" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await page.getByRole("tab", { name: "Outline" }).click();
    await win().waitFor();
    assert.match(await win().getAttribute("aria-label"), /say “You win again!”/);
  });

  test("a mistake is reported by line and column and the policy keeps its last good version", async () => {
    await page.getByRole("tab", { name: "Code" }).click();
    await page.getByRole("tab", { name: "DMS" }).click();
    await script().getByText("input -> response {").waitFor();
    const line = page.locator(".cm-line", { hasText: "to_num(response) > secret_number {" });
    await line.click();
    await page.keyboard.press("Home");
    await page.keyboard.type("if ");
    const status = page.getByRole("status").filter({ hasText: "column" });
    await status.getByText(/column 3: conditions do not need an 'if'/).waitFor();
    const lines = await page.locator(".cm-line").allInnerTexts();
    const at = lines.findIndex((l) => l.includes("if to_num(response) > secret_number {")) + 1;
    assert.ok(at > 0);
    assert.match(await status.innerText(), new RegExp(`^Line ${at}, column 3: `));
    await page.locator(".cm-lint-marker-error").first().waitFor();
    await shot(page, "31-code-view-dms-error");
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await page.getByRole("tab", { name: "Outline" }).click();
    assert.match(await win().getAttribute("aria-label"), /say “You win again!”/);
  });

  test("a policy that does not fit DMS says why and where", async () => {
    const text = "Plan depth 1\n\nInitialize\n  c <- 0\nend Initialize\n\nUtility (c == 1)\n  reward +1\nend Utility\n\nAction\n  c <- 1\nend Action\n";
    const { document: doc } = await server.api("POST", "/api/compile", { text });
    const created = await server.api("POST", "/api/policies", { name: "Fluents", document: doc });
    await page.goto(`${server.url}/#/policies/${created.id}`);
    await page.getByRole("tree", { name: "Policy outline" }).waitFor();
    await page.getByRole("tab", { name: "Code" }).click();
    await page.getByRole("tab", { name: "DMS" }).click();
    const alert = page.getByRole("alert").filter({ hasText: "does not fit DMS" });
    await alert.waitFor();
    assert.match(await alert.innerText(), /fluents/);
    await page.getByRole("tab", { name: "Appendix A" }).click();
    await page.getByLabel("Policy as appendix A").getByText("Initialize").first().waitFor();
  });

  test("a DMS script imports as a policy from the list", async () => {
    await page.goto(`${server.url}/#/`);
    await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
    await page.getByLabel("(or a DMS script)").setInputFiles(path.join(repoDir, "examples", "cake_vendor.dms"));
    await page.getByRole("heading", { name: "cake_vendor" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByRole("button", { name: "Start conversation" }).click();
    await page.getByText("What kind of cake would you like: sponge, cheesecake or layer cake?").waitFor();
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
