// Debugging a dialogue as a writer: a picture that reads, a trace in words, tests one can keep.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { repoDir, shot, webDir, withStudio } from "./helpers.mjs";

const cake = JSON.parse(readFileSync(path.join(repoDir, "dmpl_core", "examples", "cake_vendor.json"), "utf8"));
const helpDesk = JSON.parse(readFileSync(path.join(webDir, "e2e", "data", "help-desk-200.json"), "utf8"));

let server;
let studio;
let page;
const ids = {};

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
  // Arranging: the policies are stored through the API; everything checked is read from the page.
  ids.cake = (await server.api("POST", "/api/policies", { name: "Cake vendor", document: cake })).id;
  ids.help = (await server.api("POST", "/api/policies", { name: "Help desk", document: helpDesk })).id;
});

async function open(id) {
  await page.goto(`${server.url}/#/policies/${id}`);
  await page.getByRole("tree", { name: "Policy outline" }).waitFor();
}

/** Every card of the picture on screen, as the browser lays it out (client rectangles). */
async function cards() {
  return page.locator(".gnode").evaluateAll((els) => els.map((el) => {
    const r = el.querySelector(":scope > rect").getBoundingClientRect();
    const t = el.querySelector(":scope > text").getBoundingClientRect();
    return { id: el.getAttribute("data-pointer"), label: el.getAttribute("aria-label"), x: r.x, y: r.y, w: r.width, h: r.height, tw: t.width, th: t.height, tx: t.x, ty: t.y };
  }));
}

describe("the picture", () => {
  for (const which of ["cake", "help"]) {
    test(`${which === "cake" ? "the cake vendor" : "a 200-statement policy"} reads at fit-to-screen`, async () => {
      await open(ids[which]);
      await page.getByRole("tab", { name: "Picture" }).click();
      const canvas = page.locator(".graph-canvas");
      await canvas.waitFor();
      await page.locator(".gnode").first().waitFor();
      const box = await canvas.boundingBox();
      const all = await cards();
      assert.ok(all.length > 10, `${all.length} cards drawn`);
      // The root first, at the top of the view.
      assert.equal(all[0].id, "/main");
      assert.ok(all[0].y >= box.y && all[0].y < box.y + 40, "the root is at the top of the view");
      // Fit: every card is inside the view, at a size one can read (text at least 80% of 12 px).
      const scale = Number(await page.locator(".graph svg").getAttribute("data-scale"));
      assert.ok(scale >= 0.8, `scale ${scale}`);
      for (const c of all) {
        assert.ok(c.x >= box.x - 1 && c.x + c.w <= box.x + box.width + 1 && c.y >= box.y - 1 && c.y + c.h <= box.y + box.height + 1, `${c.id} is in view`);
        // The label's text stays inside its card (wrapped, not cut or overflowing).
        assert.ok(c.tx + c.tw <= c.x + c.w + 1 && c.ty + c.th <= c.y + c.h + 1, `${c.label} fits its card`);
      }
      // Labels come from notes where the writer wrote names.
      const labels = all.map((c) => c.label);
      if (which === "cake") {
        assert.ok(labels.some((l) => l.startsWith("goodbye, at any point")), labels.join(" | "));
      } else {
        assert.ok(labels.some((l) => l.startsWith("topic 1")) && labels.some((l) => l.startsWith("topic 25")), labels.join(" | "));
      }
      await shot(page, `20-picture-${which}-fit`);

      // A collapsed fork opens with its ▸ button and shows its options.
      const collapsed = page.locator(".gnode", { has: page.locator(".gtoggle[aria-expanded=false]") }).first();
      const id = await collapsed.getAttribute("data-pointer");
      await collapsed.locator(".gtoggle").click();
      await page.locator(`.gnode[data-pointer^="${id}/"]`).first().waitFor();
      // Opening a card keeps the zoom; the buttons zoom in and out; Fit brings it all in view.
      assert.equal(Number(await page.locator(".graph svg").getAttribute("data-scale")), scale);
      await page.getByRole("button", { name: "Zoom in" }).click();
      assert.ok(Number(await page.locator(".graph svg").getAttribute("data-scale")) > scale);
      await page.getByRole("button", { name: "Fit" }).click();
      assert.ok(Number(await page.locator(".graph svg").getAttribute("data-scale")) <= scale);
      await shot(page, `21-picture-${which}-expanded`);
    });
  }
});

describe("the page", () => {
  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
