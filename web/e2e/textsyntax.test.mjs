// Appendix A text files: import (errors by line and column), export as text when the policy fits.
import assert from "node:assert/strict";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { after, describe, test } from "node:test";
import { repoDir, shot, withStudio } from "./helpers.mjs";

const examples = path.join(repoDir, "dmpl_core", "examples");
const files = mkdtempSync(path.join(tmpdir(), "studio-text-"));
const broken = path.join(files, "broken.dmpl");
writeFileSync(broken, "Plan depth 3\n\nInitialize\n  greeted <- \nend Initialize\n");

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
});

after(() => rmSync(files, { recursive: true, force: true }));

const importer = () => page.getByLabel("Import a JSON document or an appendix A text file");

describe("the appendix A text syntax", () => {
  test("a broken text file is reported by line and column, and nothing is imported", async () => {
    await importer().setInputFiles(broken);
    const list = page.getByRole("list", { name: "Mistakes in the file" });
    await list.getByText("broken.dmpl, line 4, column 14").waitFor();
    assert.match(await list.innerText(), /expected a number/);
    assert.match(await list.innerText(), /greeted <- \n\s*\^/);
    await shot(page, "16-import-text-error");
    assert.deepEqual(await server.api("GET", "/api/policies"), []);
  });

  test("a text file imports as a policy and opens in the editor", async () => {
    await importer().setInputFiles(path.join(examples, "cake_vendor.dmpl"));
    await page.getByRole("heading", { name: "cake_vendor" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await page.locator('.orow[data-pointer="/main"]').waitFor();
    assert.match(await page.getByRole("tree", { name: "Policy outline" }).innerText(), /choose the best of these \(look 3 steps ahead\)/);
  });

  test("a policy that fits exports as text; one that does not says why", async () => {
    await page.getByRole("link", { name: "Back to policies" }).click();
    const [download] = await Promise.all([
      page.waitForEvent("download"),
      page.getByRole("button", { name: "Export cake_vendor as text" }).click(),
    ]);
    assert.equal(download.suggestedFilename(), "cake_vendor.dmpl");
    const text = readFileSync(await download.path(), "utf8");
    assert.match(text, /^Plan depth 3$/m);
    assert.match(text, /^Utility \(greeted\)$/m);

    await server.api("POST", "/api/policies", { name: "GCD", document: JSON.parse(readFileSync(path.join(examples, "gcd.json"), "utf8")) });
    await page.reload();
    await page.getByRole("button", { name: "Export GCD as text" }).click();
    const alert = page.getByRole("alert");
    await alert.getByText("does not fit the appendix A text syntax").waitFor();
    assert.match(await alert.innerText(), /\/main/);
    await shot(page, "17-export-text-unfit");
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
