// The planner explains itself: the cake vendor (a utility-driven fork) in the Why tab.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { repoDir, shot, withStudio } from "./helpers.mjs";

const cake = JSON.parse(readFileSync(path.join(repoDir, "dmpl_core", "examples", "cake_vendor.json"), "utf8"));

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  // Signed in (the token is taken from the first address) before going anywhere else.
  await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
  // Arranging: the policy is stored through the API; everything checked is read from the page.
  const created = await server.api("POST", "/api/policies", { name: "Cake vendor", document: cake });
  await page.goto(`${server.url}/#/policies/${created.id}`);
  await page.getByRole("tree", { name: "Policy outline" }).waitFor();
});

describe("the planner's explanation", () => {
  test("every planning fork of the conversation explains why its branch won", async () => {
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("button", { name: "Start conversation" }).click();
    await page.locator(".bubble.bot", { hasText: "What can I get for you today?" }).waitFor();
    await page.getByLabel("Your message").fill("I'd like a cake");
    await page.getByRole("button", { name: "Send" }).click();
    await page.locator(".bubble.bot", { hasText: "Do you have any cavities?" }).waitFor();
    await page.getByRole("tab", { name: "Why" }).click();

    const plans = page.getByTestId("plan");
    // Two forks at the start (greet, then ask what they want), at least one after the input.
    assert.ok((await plans.count()) >= 3, "a plan entry for each planning fork so far");
    const cavities = plans.filter({ hasText: "After input 1" }).filter({ hasText: "ask about cavities" }).last();
    await cavities.getByText(/Chose branch 3 \(ask about cavities\) because it has the highest value/).waitFor();
    const won = cavities.locator("tr.won");
    assert.equal(await won.count(), 1);
    assert.match(await won.innerText(), /ask about cavities/);
    assert.match(await won.innerText(), /\+10/);
    assert.match(await won.innerText(), /\+10 cavities is known/);
    assert.match(await won.innerText(), /looked as far ahead as allowed/);
    await won.scrollIntoViewIfNeeded();
    await shot(page, "14-why-tab");

    // The branch's name links to its statement in the outline.
    await won.getByRole("button", { name: "ask about cavities" }).click();
    await page.getByRole("tab", { name: "Outline", selected: true }).waitFor();
    const row = page.locator(".orow[aria-selected=true]");
    assert.equal(await row.getAttribute("data-pointer"), "/main/@do/3/@fork/11/@fork/2");
    await shot(page, "15-why-jumps-to-statement");
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
