// A learned policy as a writer meets it (issue 10): learn from the weather transcripts, read
// the rules, chat to the goodbye sending the backend's result, edit a reply, re-score it.
import assert from "node:assert/strict";
import { readdirSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { findRow, shot, withStudio, webDir } from "./helpers.mjs";

const data = path.join(webDir, "e2e", "data", "weather");
const files = (sub) => readdirSync(path.join(data, sub)).sort().map((f) => path.join(data, sub, f));

let server;
let studio;
let page;

withStudio(async (s) => {
  ({ server, studio, page } = s);
  await page.getByRole("link", { name: "Learn from transcripts" }).click();
});

async function say(words) {
  const before = await page.locator(".bubble.bot").count();
  await page.getByLabel("Your message").fill(words);
  await page.getByRole("button", { name: "Send", exact: true }).click();
  await page.waitForFunction((n) => document.querySelectorAll(".bubble.bot:not(.pending)").length > n, before);
}

describe("a learned policy: read, chat, edit, re-score", () => {
  test("the weather transcripts are learned; the plots have axes and say what they mean", async () => {
    await page.getByLabel("Choose training transcript files").setInputFiles(files("train"));
    await page.getByLabel("Choose test transcript files").setInputFiles(files("test"));
    await page.getByLabel("Name of the new policy").fill("Weather");
    await page.getByRole("button", { name: "Upload 5 + 3 transcripts" }).click();
    await page.getByRole("button", { name: "Uploaded" }).waitFor();
    await page.getByRole("button", { name: "Start synthesis" }).click();
    await page.getByRole("button", { name: "Open the new policy" }).waitFor({ timeout: 90000 });
    await page.getByTestId("cost-x-axis").waitFor({ state: "attached" });  // (a line has no area)
    await page.getByTestId("cost-y-axis").waitFor({ state: "attached" });
    assert.match(await page.getByTestId("cost-plot").innerHTML(), /search progress \(\d+ reports\) →.*cost/);
    assert.match(await page.locator("figure.plot figcaption").innerText(), /replays the training conversations.*negated.*lower is better/);
    assert.match(await page.getByTestId("score-explained").innerText(), /Next-action accuracy: the share/);
    await shot(page, "40-learned-weather-result");
  });

  test("the policy reads as rules by situation, bookkeeping folded, events as the backend's", async () => {
    await page.getByRole("button", { name: "Open the new policy" }).click();
    await page.getByRole("tree", { name: "Policy outline" }).waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor({ timeout: 15000 });
    const kept = page.getByRole("treeitem", { name: /Note: What the bot keeps track of, before each rule/ });
    assert.equal(await kept.getAttribute("aria-expanded"), "false");
    // a rule: its situation, what the user says, what the bot says, and its evidence
    await page.getByRole("treeitem", { name: /Note: at the start: when the user says something like “.+” → say “Hello, how can I help\?” — held \d+ of \d+ times in training \(star-/ }).first().waitFor();
    // its act says real words, with the action label kept
    await page.getByRole("treeitem", { name: /^say “Hello, how can I help\?” \(hello\)/ }).first().waitFor();
    const event = await findRow(page, /the backend reports query_success.*Note: after “query”/);
    assert.ok(event);
    const after = await findRow(page, /Note: What the bot keeps track of, after a rule/);
    assert.equal(await after.getAttribute("aria-expanded"), "false");
    await shot(page, "41-learned-weather-outline");
    await page.getByRole("tab", { name: "Fluents, utility & intents" }).click();
    const events = page.getByTestId("events");
    assert.match(await events.innerText(), /when the backend reports query_failure[\s\S]*when the backend reports query_success/);
    await page.getByRole("tab", { name: "Outline" }).click();
  });

  test("a chat reaches the goodbye, the backend's result sent from the pane", async () => {
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByLabel("Pace").selectOption({ label: "instant" });
    await page.getByRole("button", { name: "Start conversation" }).click();
    await say("hello");
    await page.locator(".bubble.bot", { hasText: "Hello, how can I help?" }).waitFor();
    await say("Can you check the weather tomorrow?");
    await page.locator(".bubble.bot", { hasText: "(query)" }).waitFor();
    // the bot waits for the backend: send its result with the pane's button
    const before = await page.locator(".bubble.bot").count();
    await page.getByRole("button", { name: "The backend reports query_success" }).click();
    await page.getByText("The backend reports query_success", { exact: true }).waitFor();
    await page.waitForFunction((n) => document.querySelectorAll(".bubble.bot").length > n, before);
    assert.match(await page.locator(".bubble.bot").last().innerText(), /^It will be .+ degrees/);
    await say("Thank you, that is all. Goodbye!");
    await page.locator(".bubble.bot", { hasText: "Thank you and goodbye." }).waitFor();
    // the free field sends any event too, and the session logs it as an input without words
    await page.getByLabel("Another backend event").fill("query_failure");
    await page.getByRole("button", { name: "Send event" }).click();
    await page.getByText("The backend reports query_failure", { exact: true }).waitFor();
    const sessions = await server.api("GET", "/api/sessions");
    const log = await server.api("GET", `/api/sessions/${sessions[0].id}/events`);
    const inputs = (log.events ?? log).filter((e) => e.type === "input");
    assert.deepEqual(inputs.filter((e) => e.text == null).map((e) => e.intent), ["query_success", "query_failure"]);
    await shot(page, "42-learned-weather-chat");
  });

  test("an edited reply is re-scored in one click: per metric, and which conversations changed", async () => {
    await page.getByRole("tab", { name: "Step" }).click();
    const reply = page.getByRole("treeitem", { name: /^say “\(query\)” \(query\)/ }).first();
    await reply.click();
    await page.getByLabel("Say (the words)").fill("Which city are you in?");
    await page.getByLabel("Action (the intent the scores compare)").fill("weather_ask_location");
    await page.getByRole("treeitem", { name: /^say “Which city are you in\?” \(weather_ask_location\)/ }).first().waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor({ timeout: 15000 });
    await page.getByRole("button", { name: "Learned: scores…" }).click();
    const dialog = page.getByRole("dialog", { name: "Learned from transcripts" });
    await dialog.getByRole("button", { name: "Re-score my edits" }).click();
    await dialog.getByTestId("rescore").waitFor({ timeout: 60000 });
    const rows = dialog.getByTestId("rescore-metric");
    assert.equal(await rows.count(), 2);
    const accuracy = await rows.first().innerText();
    assert.match(accuracy, /next-action accuracy/);
    assert.match(accuracy, /−0\.\d{3}/, accuracy);  // the edit costs accuracy
    assert.match(await dialog.getByTestId("rescore-changed").innerText(), /\d of 3 conversations score differently/);
    assert.ok((await dialog.getByTestId("rescore-transcript").count()) >= 1);
    assert.match(await dialog.getByTestId("rescore-transcript").first().innerText(), /star-\d+: \d+ → \d+ of \d+ next acts right/);
    await shot(page, "43-learned-weather-rescored");
    await page.keyboard.press("Escape");
  });

  test("no script errors on the page", () => {
    assert.deepEqual(studio.errors, []);
  });
});
