// Learning from transcripts: upload the cake-vendor conversations, synthesize, open the result.
import assert from "node:assert/strict";
import { readdirSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { findRow, shot, withStudio, webDir } from "./helpers.mjs";

const data = path.join(webDir, "e2e", "data");
const files = (sub) => readdirSync(path.join(data, "cake-vendor", sub)).sort().map((f) => path.join(data, "cake-vendor", sub, f));
const train = files("train");
const testSet = files("test");

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("link", { name: "Learn from transcripts" }).click();
});

describe("learning from transcripts", () => {
  test("a broken file is reported by file and line", async () => {
    await page.getByLabel("Choose training transcript files").setInputFiles([path.join(data, "broken.tsv")]);
    await page.getByRole("alert").getByText('broken.tsv, line 3: unknown speaker "robot"').waitFor();
    assert.equal(await page.getByRole("button", { name: /^Upload/ }).isDisabled(), true);
    await shot(page, "11-learn-problems");
  });

  test("the cake-vendor transcripts are read and uploaded as a training and a test set", async () => {
    await page.reload();
    await page.getByLabel("Choose training transcript files").setInputFiles(train);
    await page.getByLabel("Choose test transcript files").setInputFiles(testSet);
    const trainTable = page.getByRole("table", { name: "Files: 1. Conversations to learn from" });
    await trainTable.getByText("cake-04.tsv").waitFor();
    assert.equal(await trainTable.locator("tbody tr").count(), train.length);
    const testTable = page.getByRole("table", { name: "Files: 2. Conversations to test on (optional)" });
    assert.equal(await testTable.locator("tbody tr").count(), testSet.length);
    await page.getByRole("button", { name: `Upload ${train.length} + ${testSet.length} transcripts` }).click();
    await page.getByRole("button", { name: "Uploaded" }).waitFor();
    const sets = await server.api("GET", "/api/transcripts");
    assert.deepEqual(sets.map((s) => s.count), [train.length, testSet.length]);
    await shot(page, "12-learn-uploaded");
  });

  test("synthesis shows its progress and best cost live, then the scores and the new policy", async () => {
    await page.getByRole("button", { name: "Start synthesis" }).click();
    // Live: the progress bar moves before the job is done.
    const bar = page.getByRole("progressbar", { name: "Synthesis progress" });
    await page.waitForFunction(() => {
      const b = document.querySelector('[aria-label="Synthesis progress"]');
      return b && Number(b.getAttribute("aria-valuenow")) > 0;
    });
    const open = page.getByRole("button", { name: "Open the new policy" });
    await open.waitFor({ timeout: 90000 });
    assert.equal(await bar.getAttribute("aria-valuenow"), "100");
    assert.ok(Number(await page.getByTestId("cost-plot").getAttribute("data-points")) >= 2, "the plot has the best cost over time");
    const scores = page.getByRole("table", { name: "Scores against the 4-gram baseline" });
    assert.ok((await scores.getByTestId("score").count()) >= 1);
    assert.match(await scores.innerText(), /synthesized \d/);
    assert.match(await scores.innerText(), /4-gram \d/);
    await shot(page, "13-learn-result");

    const job = (await server.api("GET", "/api/synthesis"))[0];
    assert.equal(job.status, "done");
    await open.click();
    await page.getByRole("tree", { name: "Policy outline" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor({ timeout: 15000 });
    assert.match(page.url(), new RegExp(`#/policies/${job.result.policy_id}$`));
    await page.getByRole("heading", { name: "Learned policy" }).waitFor();
    // The editor shows the learned policy's scores against the baseline as a chart.
    await page.getByRole("button", { name: "Learned: scores…" }).click();
    const chart = page.getByRole("dialog", { name: "Learned from transcripts" }).getByRole("table", { name: "Scores against the 4-gram baseline" });
    assert.equal(await chart.getByTestId("score").count(), job.result.scores.length);
    await shot(page, "13b-learn-opened-scores");
    await page.keyboard.press("Escape");
  });

  test("an order's announcement reads as its template, filled from what the user chose, and is edited as one", async () => {
    // the cake vendor's "ready" acts are learned once, with the order's slots (docs/synthesis.md, "Order slots")
    const row = await findRow(page, /^say “[^”]*\{flavor\}[^”]*” \(statement\.\{cake_or_cupcakes\}\.ready\.\{flavor\}/);
    await row.click();
    const words = page.getByLabel("Say (the words)");
    assert.match(await words.inputValue(), /\{flavor\}/);
    assert.match(await page.getByLabel("Action (the intent the scores compare)").inputValue(), /^statement\.\{cake_or_cupcakes\}\.ready\.\{flavor\}/);
    await words.fill("Your {flavor} treat is ready, enjoy!");
    await page.getByRole("treeitem", { name: /^say “Your \{flavor\} treat is ready, enjoy!” \(statement\.\{cake_or_cupcakes\}\.ready/ }).first().waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor({ timeout: 15000 });
    await shot(page, "13e-learn-order-template");
  });

  test("a step locked in the editor is kept when a policy is learned from that one", async () => {
    const base = await server.api("POST", "/api/policies", { name: "Bakery base", document: {
      dmpl: "1.0", name: "Bakery base",
      main: { "@do": [
        { "@act": "`greeting.hello`" },
        { await: ["input"], "@fork": [
          { note: "say goodbye our way", if: ["input", "`statement.goodbye`"], "@act": "`goodbye.bakery`" },
        ] },
      ] },
    } });
    await page.goto(`${server.url}/#/policies/${base.id}`);
    const step = page.getByRole("treeitem", { name: /Note: say goodbye our way/ });
    await step.click();
    await page.getByLabel("Keep this step when a policy is learned from this one (locked)").check();
    await step.locator(".lock").waitFor();  // the outline marks it
    assert.equal(await step.locator(".note").innerText(), "say goodbye our way");  // the mark is not text
    await page.getByRole("button", { name: "Save…" }).click();
    await page.getByRole("button", { name: "Save version" }).click();
    await page.getByText("Saved as version 2.").waitFor();
    await shot(page, "13c-learn-locked-step");

    await page.getByRole("link", { name: "Learn from transcripts" }).click();
    await page.getByLabel("Choose training transcript files").setInputFiles(train);
    await page.getByLabel("Name of the new policy").fill("Learned with the bakery's goodbye");
    await page.getByRole("button", { name: `Upload ${train.length} + 0 transcripts` }).click();
    await page.getByRole("button", { name: "Uploaded" }).waitFor();
    await page.getByLabel("Start from").selectOption({ label: "Bakery base: keep its locked steps" });
    await page.getByRole("button", { name: "Start synthesis" }).click();
    const open = page.getByRole("button", { name: "Open the new policy" });
    await open.waitFor({ timeout: 90000 });
    await open.click();
    await page.getByRole("tree", { name: "Policy outline" }).waitFor();
    await page.getByRole("treeitem", { name: /Locked\. Note: say goodbye our way/ }).waitFor();
    const learnedId = page.url().match(/#\/policies\/(\d+)$/)[1];
    assert.notEqual(Number(learnedId), base.id);
    const learned = await server.api("GET", `/api/policies/${learnedId}`);
    const text = JSON.stringify(learned.document);
    assert.ok(text.includes("goodbye.bakery") && text.includes("[locked] say goodbye our way"), text.slice(0, 400));
    await shot(page, "13d-learn-kept-locked-step");
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
