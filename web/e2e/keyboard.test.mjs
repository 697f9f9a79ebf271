// Keyboard use and visible focus at 1280×800: every Tab stop shows where the focus is, and a
// policy can be written, saved and tried without the mouse.
import assert from "node:assert/strict";
import { describe, test } from "node:test";
import { shot, withStudio } from "./helpers.mjs";

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
});

/** Press Tab `n` times; describe each focused element and whether its focus is visible. */
async function sweep(n) {
  await page.evaluate(() => document.activeElement instanceof HTMLElement && document.activeElement.blur());
  const seen = [];
  for (let i = 0; i < n; i++) {
    await page.keyboard.press("Tab");
    seen.push(await page.evaluate(() => {
      const el = document.activeElement;
      if (!el || el === document.body) return null;
      const s = getComputedStyle(el);
      const ring = s.outlineStyle !== "none" && parseFloat(s.outlineWidth) >= 2;
      const r = el.getBoundingClientRect();
      const onScreen = r.width > 0 && r.height > 0 && r.bottom > 0 && r.right > 0 && r.top < innerHeight && r.left < innerWidth;
      const name = el.getAttribute("aria-label") || el.textContent?.trim().slice(0, 30) || el.id || el.tagName;
      return { what: `${el.tagName.toLowerCase()}${el.getAttribute("role") ? `[${el.getAttribute("role")}]` : ""} ${name}`, ring, onScreen };
    }));
  }
  return seen.filter(Boolean);
}

const unseen = (stops) => stops.filter((s) => !s.ring || !s.onScreen).map((s) => s.what);

describe("keyboard and focus", () => {
  test("every Tab stop of the policy list shows a focus ring", async () => {
    const stops = await sweep(8);
    assert.ok(stops.length >= 6, `Tab reaches the page's controls (${stops.map((s) => s.what)})`);
    assert.deepEqual(unseen(stops), []);
  });

  test("write a policy with the keyboard only: create, move in the outline, duplicate, save", async () => {
    await page.getByLabel("Name of the new policy").focus();
    await page.keyboard.type("Keys only");
    await page.keyboard.press("Enter");
    await page.getByRole("heading", { name: "Keys only" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();

    // Tabs: one Tab stop, arrows switch views.
    await page.getByRole("tab", { name: "Outline" }).focus();
    await page.keyboard.press("ArrowRight");
    await page.getByRole("tab", { name: "Code", selected: true }).waitFor();
    assert.equal(await page.evaluate(() => document.activeElement?.textContent), "Code");
    await page.keyboard.press("ArrowLeft");
    await page.getByRole("tab", { name: "Outline", selected: true }).waitFor();

    // The next Tab stop is the outline; arrows move the selection, Ctrl+D duplicates.
    await page.keyboard.press("Tab");
    assert.equal(await page.evaluate(() => document.activeElement?.getAttribute("role")), "tree");
    await page.keyboard.press("ArrowDown");
    const sel = page.locator(".orow[aria-selected=true]");
    assert.equal(await sel.getAttribute("data-pointer"), "/main/@do/0");
    await shot(page, "18-keyboard-outline-focus");
    await page.keyboard.press("Control+d");
    await page.getByText("unsaved changes").waitFor();
    assert.equal(await sel.getAttribute("data-pointer"), "/main/@do/1");

    // Enter goes to the step's form.
    await page.keyboard.press("Enter");
    assert.ok(await page.evaluate(() => !!document.activeElement?.closest(".side-body")), "the focus is in the form");

    // Ctrl+S opens the save dialog with the focus on its message.
    await page.keyboard.press("Control+s");
    await page.getByRole("dialog", { name: "Save a new version" }).waitFor();
    assert.equal(await page.evaluate(() => document.activeElement?.id), "save-message");
    await page.keyboard.type("Duplicated by keyboard");
    await page.keyboard.press("Enter");
    await page.getByText("Saved as version 2.").waitFor();
  });

  test("try the policy with the keyboard only", async () => {
    await page.getByRole("tab", { name: "Step" }).focus();
    await page.keyboard.press("ArrowRight");
    await page.getByRole("tab", { name: "Try it", selected: true }).waitFor();
    const start = page.getByRole("button", { name: "Start conversation" });
    await start.focus();
    await page.keyboard.press("Enter");
    await page.locator(".bubble.bot", { hasText: "Hello! Are you ready to start?" }).first().waitFor();
    await page.getByLabel("Your message").focus();
    await page.keyboard.type("yes");
    await page.keyboard.press("Enter");
    await page.locator(".bubble.user", { hasText: "yes" }).waitFor();
    await page.locator(".bubble.bot", { hasText: "Great, let's begin." }).waitFor({ timeout: 10000 });
    await page.getByRole("tab", { name: "Variables" }).focus();
    await page.keyboard.press("End");
    await page.getByRole("tab", { name: "Tests", selected: true }).waitFor();
    await shot(page, "19-keyboard-chat");
  });

  test("every Tab stop of the editor and of the learning page shows a focus ring", async () => {
    const editor = await sweep(30);
    if (process.env.SHOW_STOPS) console.log(editor);
    assert.ok(editor.length >= 20);
    assert.deepEqual(unseen(editor), []);
    await page.getByRole("link", { name: "Learn from transcripts" }).click();
    await page.getByRole("heading", { name: "Learn a policy from transcripts" }).waitFor();
    const learn = await sweep(10);
    assert.ok(learn.length >= 6);
    assert.deepEqual(unseen(learn), []);
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
