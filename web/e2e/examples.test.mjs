// The policy list as `dmpl serve --examples` fills it: each bundled example once, under its
// readable name with its description; and a policy deleted from the list.
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { after, before, describe, test } from "node:test";
import { openStudio, python, repoDir, shot, startServer } from "./helpers.mjs";

let server;
let studio;
let page;

before(async () => {
  // The files `--examples` loads, as the serve command picks them.
  const files = JSON.parse(execFileSync(python(), ["-c",
    "import json; from server.cli import bundled_examples; print(json.dumps(bundled_examples()))"],
  { cwd: repoDir, encoding: "utf8" }));
  server = await startServer({ load: files });
  studio = await openStudio(server);
  page = studio.page;
  page.setDefaultTimeout(8000);
});

after(async () => {
  await studio?.close();
  await server?.stop();
});

const rows = () => page.locator(".policy-table tbody tr");

describe("the policy list", () => {
  test("shows each example once, by its name, with its description", async () => {
    await rows().first().waitFor();
    const names = await page.locator(".policy-table tbody tr td:first-child a").allInnerTexts();
    assert.equal(names.length, new Set(names).size, names.join(", "));
    assert.deepEqual(names.filter((n) => /^[a-z0-9_]+$/.test(n)), [], "no file stem as a name");
    assert.ok(names.includes("Cake vendor (dissertation, Algorithm 5 and appendix C)"));
    const cake = rows().filter({ hasText: "Cake vendor" });
    await cake.getByText(/A bakery chat-bot\. It greets you/).waitFor();
    assert.equal(await rows().locator("p.muted").count(), names.length, "every example has its description");
    await shot(page, "examples-01-policy-list");
  });

  test("makes a policy public for the chat widget, and private again", async () => {
    const box = page.getByRole("checkbox", { name: "Planet trivia (W3C report) is public (the chat widget may use it)" });
    assert.equal(await box.isChecked(), false);
    await box.check();
    const isPublic = async () => (await server.api("GET", "/api/policies")).find((p) => p.name === "Planet trivia (W3C report)").public;
    for (let i = 0; i < 50 && !(await isPublic()); i++) await new Promise((r) => setTimeout(r, 100));
    assert.equal(await isPublic(), true);
    await page.reload();
    assert.equal(await box.isChecked(), true);
    await box.uncheck();
    for (let i = 0; i < 50 && (await isPublic()); i++) await new Promise((r) => setTimeout(r, 100));
    assert.equal(await isPublic(), false);
  });

  test("deletes a policy after asking", async () => {
    const before = await rows().count();
    const gcd = "Delete Greatest common divisor (dissertation, Algorithm 2)";
    let asked = "";
    page.once("dialog", (d) => {
      asked = d.message();
      void d.dismiss();
    });
    await page.getByRole("button", { name: gcd }).click();
    assert.match(asked, /Delete “Greatest common divisor/);
    assert.equal(await rows().count(), before, "dismissed: nothing deleted");
    page.once("dialog", (d) => void d.accept());
    await page.getByRole("button", { name: gcd }).click();
    await page.getByRole("button", { name: gcd }).waitFor({ state: "detached" });
    assert.equal(await rows().count(), before - 1);
    const left = await server.api("GET", "/api/policies");
    assert.ok(!left.some((p) => p.name.startsWith("Greatest common divisor")));
    await page.reload();
    await rows().first().waitFor();
    assert.equal(await rows().count(), before - 1);
  });
});
