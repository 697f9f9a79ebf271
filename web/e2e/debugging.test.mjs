// Debugging a dialogue as a writer: a picture that reads, a trace in words, tests one can keep.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { repoDir, shot, webDir, withStudio } from "./helpers.mjs";

const cake = JSON.parse(readFileSync(path.join(repoDir, "dmpl_core", "examples", "cake_vendor.json"), "utf8"));
const coffee = {
  dmpl: "1.0",
  name: "Coffee",
  intents: { "size.large": ["large", "a large one", "large please"], "size.small": ["small", "a small one", "small please"] },
  main: { "@do": [
    { note: "ask the size", "@act": "`Small or large?`" },
    { note: "hear the size", await: ["input"], "@fork": [
      { note: "large", if: ["input", "`size.large`"], "@act": "`One large coffee.`" },
      { note: "small", if: ["input", "`size.small`"], "@act": "`One small coffee.`" },
      { note: "not understood", "@act": "`Sorry, small or large?`" },
    ] },
  ] },
};
const helpDesk = JSON.parse(readFileSync(path.join(webDir, "e2e", "data", "help-desk-200.json"), "utf8"));

let server;
let studio;
let page;
const ids = {};
/** Native browser dialogs (prompt, alert): the studio should open none. */
const dialogs = [];

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
  // Arranging: the policies are stored through the API; everything checked is read from the page.
  ids.cake = (await server.api("POST", "/api/policies", { name: "Cake vendor", document: cake })).id;
  ids.help = (await server.api("POST", "/api/policies", { name: "Help desk", document: helpDesk })).id;
  ids.coffee = (await server.api("POST", "/api/policies", { name: "Coffee", document: coffee })).id;
  page.on("dialog", (d) => {
    dialogs.push(d.message());
    void d.dismiss();
  });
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

const focused = () => page.evaluate(() => {
  const el = document.activeElement;
  const label = el?.id ? document.querySelector(`label[for="${CSS.escape(el.id)}"]`)?.textContent : null;
  return { tag: el?.tagName, label, value: el && "value" in el ? el.value : null };
});

describe("debugging a conversation", () => {
  test("after Start the message box has the focus and Enter sends; the trace says what was understood", async () => {
    await open(ids.coffee);
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("button", { name: "Start conversation" }).click();
    await page.locator(".bubble.bot", { hasText: "Small or large?" }).waitFor();
    await page.waitForFunction(() => document.activeElement?.getAttribute("placeholder") === "Type a message…");
    assert.equal((await focused()).label, "Your message");
    await page.keyboard.type("a large one please");
    await page.keyboard.press("Enter");
    await page.locator(".bubble.bot", { hasText: "One large coffee." }).waitFor();
    assert.equal(await page.getByRole("button", { name: "Restart" }).count(), 1, "Enter sent the message, it did not restart");
    await page.keyboard.type("purple");
    await page.keyboard.press("Enter");
    await page.locator(".bubble.bot", { hasText: "Sorry, small or large?" }).waitFor();

    await page.getByRole("tab", { name: "Trace" }).click();
    const understood = page.getByTestId("understood");
    await understood.first().waitFor();
    const [large, purple] = await understood.allInnerTexts();
    assert.match(large, /^understood as size\.large \(\d+% sure\) · runner-up size\.small \(\d+%\)$/);
    const [sure, second] = [...large.matchAll(/(\d+)%/g)].map((m) => Number(m[1]));
    assert.ok(sure >= 30 && sure <= 100 && second < sure, large);
    assert.match(purple, /^not understood: closest is size\.(large|small) at \d+%, below the 30% needed/);
    // Acts name their step by its note; the pointer is on hover.
    const step = page.locator(".step-link", { hasText: /^large$/ });
    assert.match(await step.getAttribute("title"), /^\/main\/@do\/1\/@fork\/0 /);
    assert.equal(await page.getByText("from /main").count(), 0, "no raw pointers in the trace");
    await shot(page, "22-trace-understood");
    // Why: the first-that-applies fork names the option it took and why the earlier ones did not apply.
    await page.getByRole("tab", { name: "Why" }).click();
    const choice = page.getByTestId("choice").filter({ hasText: "After input 2" }).first();
    await choice.waitFor();
    assert.match(await choice.innerText(), /first option that applies/);
    assert.equal(await choice.getByTestId("chosen-branch").innerText(), "Took not understood");
    assert.match(await choice.innerText(), /before it, “large” \(only if the user says “size\.large”\), “small” \(only if the user says “size\.small”\) did not apply/);
    await shot(page, "25-why-first-that-applies");
    // The picture highlights where the chat is: waiting at the size question.
    await page.getByRole("tab", { name: "Picture" }).click();
    await page.locator(".gnode.on-path").first().waitFor();
    const lit = await page.locator(".gnode.on-path").evaluateAll((els) => els.map((e) => e.getAttribute("data-pointer")));
    assert.deepEqual(lit, ["/main", "/main/@do/1"]);
    assert.ok((await page.locator(".gedge.on-path").count()) >= 1, "the edge into the path is highlighted");
    await shot(page, "24-picture-path");
    await page.getByRole("tab", { name: "Outline" }).click();
  });

  test("a test is named inline, and a changed output is accepted as its new expectation", async () => {
    // Escape closes the name field, the focus back on the button; the second time it saves.
    await page.getByRole("button", { name: "Save as test" }).click();
    await page.getByLabel("Name of the test").waitFor();
    await page.keyboard.press("Escape");
    await page.getByLabel("Name of the test").waitFor({ state: "detached" });
    await page.waitForFunction(() => document.activeElement?.textContent === "Save as test");
    await page.keyboard.press("Enter");
    const name = page.getByLabel("Name of the test");
    await name.waitFor();
    assert.equal((await focused()).label, "Name of the test");
    assert.equal((await focused()).value, "Conversation 1");
    await name.fill("large coffee");
    await page.keyboard.press("Enter");
    await page.getByTestId("test-result").filter({ hasText: "large coffee" }).waitFor();
    assert.deepEqual(dialogs, [], "no native prompt");

    // Change what the "large" branch says: select its row, Enter edits its text.
    await page.getByRole("tab", { name: "Outline" }).click();
    await page.locator('.orow[data-pointer="/main/@do/1/@fork/0"]').click();
    await page.keyboard.press("Enter");
    await page.waitForFunction(() => document.activeElement?.closest(".side-body") && "value" in document.activeElement);
    assert.equal((await focused()).value, "One large coffee.");
    await page.keyboard.type(" Enjoy!");
    await page.getByText("unsaved changes").waitFor();

    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByRole("button", { name: /^Run tests/ }).click();
    const result = page.getByTestId("test-result").filter({ hasText: "large coffee" });
    await result.getByText("diverges", { exact: true }).waitFor();
    // The divergence names the step behind the first different act, and links to it.
    const link = result.locator(".changed-step button");
    assert.equal(await link.innerText(), "large");
    await link.click();
    await page.getByRole("tab", { name: "Outline", selected: true }).waitFor();
    assert.equal(await page.locator(".orow[aria-selected=true]").getAttribute("data-pointer"), "/main/@do/1/@fork/0");
    await page.getByRole("tab", { name: "Try it" }).click();
    await result.getByRole("button", { name: "Accept the new output…" }).click();
    const review = result.getByRole("group", { name: "New output of large coffee" });
    const changed = review.locator("tr.changed");
    assert.equal(await changed.count(), 1);
    assert.equal(await changed.innerText(), "After input 1 (“a large one please”)\tOne large coffee. · Small or large?\tOne large coffee. Enjoy! · Small or large?");
    await shot(page, "23-accept-new-output");
    await review.getByRole("button", { name: "Keep the new output" }).click();
    await result.getByText("passes", { exact: true }).waitFor();
    // Stored on the server: a fresh run passes.
    await page.getByRole("button", { name: /^Run tests/ }).click();
    await result.getByText("passes", { exact: true }).waitFor();
    const stored = await server.api("GET", `/api/policies/${ids.coffee}/tests`);
    assert.deepEqual(stored.map((t) => t.steps.map((s) => s.acts)), [[["One large coffee. Enjoy!", "Small or large?"], ["Sorry, small or large?", "Small or large?"]]]);
  });

  test("a save asks the writer's name once and history shows it", async () => {
    await page.keyboard.press("Control+s");
    await page.getByRole("dialog", { name: "Save a new version" }).waitFor();
    await page.getByLabel(/^Your name/).fill("Ana Writer");
    await page.getByRole("button", { name: "Save version" }).click();
    await page.getByText("Saved as version 2.").waitFor();
    await page.getByRole("tab", { name: "History" }).click();
    const authors = page.getByTestId("author");
    await authors.first().waitFor();
    assert.deepEqual(await authors.allInnerTexts(), ["by Ana Writer", "by api"]);
    // Asked once: the next save says who, without asking.
    await page.getByRole("tab", { name: "Outline" }).click();
    await page.locator('.orow[data-pointer="/main/@do/0"]').click();
    await page.keyboard.press("Enter");
    await page.keyboard.type(" Hot or iced?");
    await page.keyboard.press("Control+s");
    await page.getByTestId("save-author").getByText("Ana Writer").waitFor();
    assert.equal(await page.getByLabel(/^Your name/).count(), 0);
    await page.keyboard.press("Enter");
    await page.getByText("Saved as version 3.").waitFor();
    const versions = await server.api("GET", `/api/policies/${ids.coffee}/versions`);
    assert.deepEqual(versions.map((v) => v.author), ["api", "Ana Writer", "Ana Writer"]);
  });
});

describe("the page", () => {
  test("a favicon, and no script errors on the page", async () => {
    const href = await page.locator('link[rel="icon"]').getAttribute("href");
    const r = await fetch(new URL(href, server.url));
    assert.equal(r.status, 200);
    assert.match(r.headers.get("content-type"), /svg/);
    assert.deepEqual(studio.errors, []);
    assert.deepEqual(dialogs, []);
  });
});
