// Learning from transcripts: upload files, see them parsed or their problems, synthesize.
import assert from "node:assert/strict";
import { readdirSync } from "node:fs";
import path from "node:path";
import { after, before, describe, test } from "node:test";
import { openStudio, shot, startServer, webDir } from "./helpers.mjs";

const data = path.join(webDir, "e2e", "data");
const cake = readdirSync(path.join(data, "cake-vendor")).map((f) => path.join(data, "cake-vendor", f));

let server;
let studio;
let page;

before(async () => {
  server = await startServer();
  studio = await openStudio(server);
  page = studio.page;
  page.setDefaultTimeout(8000);
  await page.getByRole("link", { name: "Learn from transcripts" }).click();
});

after(async () => {
  await studio?.close();
  await server?.stop();
});

describe("learning from transcripts", () => {
  test("a broken file is reported by file and line", async () => {
    await page.getByLabel("Choose transcript files").setInputFiles([path.join(data, "broken.tsv")]);
    await page.getByRole("alert").getByText('broken.tsv, line 3: unknown speaker "robot"').waitFor();
    assert.equal(await page.getByRole("button", { name: /^Upload/ }).isDisabled(), true);
    await shot(page, "11-learn-problems");
  });

  test("the cake-vendor transcripts are read and uploaded as a transcript set", async () => {
    await page.reload();
    await page.getByLabel("Choose transcript files").setInputFiles(cake);
    const table = page.getByRole("table", { name: "Uploaded files" });
    await table.getByText("cake-07.tsv").waitFor();
    assert.equal(await table.locator("tbody tr").count(), cake.length);
    await page.getByRole("button", { name: `Upload ${cake.length} transcripts` }).click();
    await page.getByRole("button", { name: "Uploaded" }).waitFor();
    const sets = await server.api("GET", "/api/transcripts");
    assert.equal(sets.length, 1);
    assert.equal(sets[0].count, cake.length);
    await shot(page, "12-learn-uploaded");
  });

  test("synthesis runs and opens the new policy", async (t) => {
    const spec = await (await fetch(server.url + "/openapi.json")).json();
    if (!Object.keys(spec.paths).some((p) => p.startsWith("/api/synthesis"))) {
      t.skip("the server has no /api/synthesis endpoint yet");
      return;
    }
    await page.getByRole("button", { name: "Start synthesis" }).click();
    await page.getByRole("button", { name: "Open the new policy" }).waitFor({ timeout: 120000 });
    await shot(page, "13-learn-result");
    await page.getByRole("button", { name: "Open the new policy" }).click();
    await page.getByRole("tree", { name: "Policy outline" }).waitFor();
  });
});
