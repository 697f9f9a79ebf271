// A writer builds the coffee-order bot through the studio's forms only (no code view, no JSON,
// no backticks), saves it, and keeps five conversations as tests that all pass. Then: changing a
// step's kind loses no step; words in "the user says" become an intent; a JSON mistake leaves
// the last good outline on screen.
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import path from "node:path";
import { describe, test } from "node:test";
import { artifacts, repoDir, withStudio } from "./helpers.mjs";

let page;
withStudio(async (s) => {
  ({ page } = s);
});

// The walkthrough's pictures in docs/ are refreshed only when asked (DMPL_DOCS_SCREENSHOTS=1), so a
// test run never rewrites tracked files.
const images = process.env.DMPL_DOCS_SCREENSHOTS === "1"
  ? path.join(repoDir, "docs", "images")
  : path.join(artifacts, "walkthrough");
async function picture(name, { top = false } = {}) {
  mkdirSync(images, { recursive: true });
  // The step's form from its start (it scrolls as the writer works down it).
  if (top) await page.locator(".side-body").evaluate((e) => { e.scrollTop = 0; });
  await page.screenshot({ path: path.join(images, `${name}.png`) });
}

const row = (pointer) => page.locator(`.orow[data-pointer="${pointer}"]`);
const label = (pointer) => row(pointer).getAttribute("aria-label");
const field = (name) => page.getByLabel(name, { exact: true });

async function addAfter(kind) {
  await page.getByLabel("Kind of step to add").selectOption({ label: kind });
  await page.getByRole("button", { name: "Add after" }).click();
}

/** Keep the conversation as a test, named as the studio asks (a prompt, or a name field). */
async function saveTest(name) {
  await page.getByRole("button", { name: "Save as test" }).click();
  const box = page.getByRole("textbox", { name: "Name of the test" });
  await box.fill(name);
  await box.press("Enter");
  await page.getByRole("button", { name: "Save as test" }).and(page.locator(":focus")).waitFor();
}

async function say(text, reply) {
  await page.getByLabel("Your message").fill(text);
  await page.getByRole("button", { name: "Send" }).click();
  if (reply) await page.locator(".bubble.bot", { hasText: reply }).last().waitFor();
}

async function conversation(inputs, last) {
  await page.getByRole("button", { name: /^(Start conversation|Restart)$/ }).click();
  await page.locator(".bubble.bot", { hasText: "What size would you like" }).first().waitFor();
  for (const [text, reply] of inputs) await say(text, reply);
  if (last) await page.locator(".bubble.bot", { hasText: last }).last().waitFor();
}

describe("building the coffee-order bot in words", () => {
  test("greet, ask the size and the milk, confirm with the values, say goodbye and finish", async () => {
    await page.getByLabel("Name of the new policy").fill("Coffee order");
    await page.getByRole("button", { name: "Create" }).click();
    await page.getByRole("heading", { name: "Coffee order" }).waitFor();

    // The greeting, said once even when the conversation starts over.
    await row("/main/@do/0").click();
    await field("Say").fill("Hi! Welcome to the coffee bar.");
    await page.getByLabel("Only once per conversation").check();
    // The starter's yes/no question is not part of this bot.
    await row("/main/@do/1").click();
    await page.getByRole("button", { name: "Delete" }).click();
    await row("/main/@do/0").click();

    // Ask for the size: two values with other ways to say them.
    await addAfter("Ask for a value");
    await field("Question").fill("What size would you like, small or large?");
    await field("Remember the answer as (variable)").fill("size");
    await field("What counts as an answer").selectOption({ label: "one of these values" });
    await page.getByRole("button", { name: "+ Add an answer" }).click();
    await field("Answer 1").fill("small");
    await field("Answer 1: also understood as").fill("a small one, little");
    await page.getByRole("button", { name: "+ Add an answer" }).click();
    await field("Answer 2").fill("large");
    await field("Answer 2: also understood as").fill("a large one, big");
    await field("When the answer is not understood, say").fill("Sorry, I didn't get that. Small or large?");
    await field("After an answer is understood, say (optional)").fill("{size}, got it.");
    await page.getByLabel("The user may change this at any time").check();
    // The block moved into the conversation branch, after the "at any time" branch.
    await row("/main/@fork/0").waitFor();
    assert.match(await label("/main/@fork/0"), /^whenever the user says another size \(small, large\)/);
    assert.match(await label("/main/@fork/1/@do/1"), /^ask “What size would you like, small or large\?” and remember the answer as size \(small or large; asks again until understood\)/);
    await picture("first-bot-1-ask", { top: true });
    // The "at any time" branch points back at its question.
    await row("/main/@fork/0").click();
    await page.getByRole("button", { name: "Show the question" }).click();
    assert.equal(await row("/main/@fork/1/@do/1").getAttribute("aria-selected"), "true");

    // Ask about milk: yes or no.
    await addAfter("Ask for a value");
    await field("Question").fill("Would you like milk?");
    await field("Remember the answer as (variable)").fill("milk");
    await field("What counts as an answer").selectOption({ label: "yes or no" });
    await field("When the answer is not understood, say").fill("Please say yes or no.");
    assert.match(await label("/main/@fork/1/@do/2"), /remember the answer as milk \(yes or no;/);

    // Confirm with the values (a placeholder the policy does not set is flagged at the field).
    await addAfter("Say something");
    await field("Say").fill("So that's one {sise} coffee");
    await page.getByText("“{sise}” is not a variable this policy sets; did you mean {size}?").waitFor();
    await field("Say").fill("So that's one {size} coffee, milk: {milk}.");
    assert.equal(await page.getByText("is not a variable this policy sets").count(), 0);
    await addAfter("Say something");
    await field("Say").fill("Goodbye!");
    await addAfter("Finish / return a value");
    await page.getByTestId("conversation-end").getByText("The conversation ends after the last step.").waitFor();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await picture("first-bot-2-outline");

    await page.getByRole("button", { name: "Save…" }).click();
    await page.getByLabel("What changed? (optional)").fill("The coffee order");
    await page.getByRole("button", { name: "Save version" }).click();
    await page.getByText("Saved as version 2.").waitFor();
  });

  test("five conversations kept as tests, all passing", async () => {
    await page.getByRole("tab", { name: "Try it" }).click();
    await page.getByLabel("Pace").selectOption({ label: "instant" });

    await conversation([["small", "small, got it."], ["yes", "So that's one small coffee, milk: yes."]], "Goodbye!");
    await page.getByPlaceholder("The conversation has ended").waitFor();
    await saveTest("Straight path");

    await conversation([["a large one please", "large, got it."], ["no", "So that's one large coffee, milk: no."]], "Goodbye!");
    await saveTest("A large one please");

    await conversation([["small please", "small, got it."], ["yes", "Goodbye!"]]);
    await saveTest("Small please");

    await conversation([["purple", "Sorry, I didn't get that. Small or large?"], ["big", "large, got it."], ["no", "Goodbye!"]]);
    await saveTest("Purple is asked again");

    // Changing their mind after the milk question: the size changes, the milk is asked again.
    await conversation([["small", "Would you like milk?"], ["actually large", "large, got it."]]);
    await page.locator(".bubble.bot", { hasText: "Would you like milk?" }).nth(1).waitFor();
    await say("yes", "So that's one large coffee, milk: yes.");
    await page.locator(".bubble.bot", { hasText: "Goodbye!" }).waitFor();
    await page.getByPlaceholder("The conversation has ended").waitFor();
    assert.equal(await page.locator(".bubble.bot", { hasText: "Welcome to the coffee bar" }).count(), 1, "greeted once");
    await picture("first-bot-3-chat");
    await saveTest("Actually large");

    await page.getByRole("button", { name: "Run tests (5)" }).click();
    const results = page.getByTestId("test-result");
    for (const name of ["Straight path", "A large one please", "Small please", "Purple is asked again", "Actually large"]) {
      await results.filter({ hasText: name }).getByText("passes", { exact: true }).waitFor();
    }
    assert.equal(await results.getByText("diverges", { exact: true }).count(), 0);
    await picture("first-bot-4-tests");
  });
});

describe("safe editing", () => {
  test("changing a step's kind keeps every step it held", async () => {
    await page.evaluate(() => { window.location.hash = "#/"; });
    await page.getByLabel("Name of the new policy").fill("Kinds");
    await page.getByRole("button", { name: "Create" }).click();
    await page.getByRole("heading", { name: "Kinds" }).waitFor();
    await page.getByRole("tab", { name: "Step" }).click();
    await row("/main/@do/1").click();
    await field("Kind of step").selectOption({ label: "Do steps in order" });
    assert.match(await label("/main/@do/1/@do/0"), /say “Great, let's begin\.”/);
    assert.match(await label("/main/@do/1/@do/1"), /say “No problem, take your time\.”/);
    await field("Kind of step").selectOption({ label: "Choose one of several options" });
    assert.match(await label("/main/@do/1/@fork/1"), /No problem, take your time/);
    // A say cannot hold steps: they follow it, and the studio says so.
    await field("Kind of step").selectOption({ label: "Say something" });
    await page.getByText("The 2 steps that were inside now follow it.").waitFor();
    assert.match(await label("/main/@do/2"), /Great, let's begin/);
    assert.match(await label("/main/@do/3"), /No problem, take your time/);
    await picture("safe-editing-kind");
  });

  test("words in “the user says” become an intent; warnings are counted apart from errors", async () => {
    await page.getByRole("button", { name: "Undo" }).click();
    await page.getByRole("button", { name: "Undo" }).click();
    await page.getByRole("button", { name: "Undo" }).click();
    await row("/main/@do/1/@fork/0").click();
    const says = field("The user says (an intent, or new words)");
    await says.fill("ready now");
    await page.getByText("“ready now” is not an intent yet").waitFor();
    await page.getByTestId("validity").getByText("No errors · 1 warning").waitFor();
    await page.locator(".problems").getByText("“ready now” is not an intent of this policy").waitFor();
    await picture("user-says-intent");
    // The field offers to make the words an intent (named after them, the words its example).
    await page.getByRole("button", { name: "Make “ready now” an intent" }).click();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    assert.match(await label("/main/@do/1/@fork/0"), /if the user says “ready_now”/);
    // The validator's one-click fix does the same for words typed anywhere else.
    await row("/main/@do/1/@fork/1").click();
    await field("The user says (an intent, or new words)").fill("not yet");
    await page.getByTestId("validity").getByText("No errors · 1 warning").waitFor();
    await page.locator(".problems").getByRole("button", { name: "Make it an intent", exact: true }).click();
    await page.getByTestId("validity").getByText("No problems").waitFor();
    await page.getByRole("tab", { name: "Fluents, utility & intents" }).click();
    await page.getByText("ready_now").first().waitFor();
    await page.getByRole("tab", { name: "Outline" }).click();
  });

  test("a value is text or a variable, chosen apart (no backticks)", async () => {
    await row("/main/@do/0").click();
    await addAfter("Remember a value");
    await field("Remember as (variable name)").fill("mood");
    await field("Value").fill("happy");
    assert.match(await label("/main/@do/1"), /^remember mood = “happy”$/);
    await page.getByLabel("Value: kind of value").selectOption({ label: "a variable" });
    await field("Value").fill("mood");
    assert.match(await label("/main/@do/1"), /^remember mood = mood$/);
    await field("Value").fill("my mood");
    await page.getByText("“my mood” is not a variable name").waitFor();
    assert.match(await label("/main/@do/1"), /^remember mood = mood$/);
    await page.getByRole("button", { name: "Delete" }).click();
  });

  test("a JSON mistake in the code view keeps the last good outline, marked out of date", async () => {
    await row("/main/@do/0").click();
    await page.getByRole("tab", { name: "Code" }).click();
    const line = page.locator(".cm-line", { hasText: '"@act": "`Hello! Are you ready to start?`",' });
    await line.click();
    await page.keyboard.press("End");
    await page.keyboard.press("Backspace");  // the comma before "note"
    await page.getByRole("tab", { name: "Outline" }).click();
    const banner = page.getByRole("alert").filter({ hasText: /The code view has a JSON mistake at line \d+, column \d+/ });
    await banner.waitFor();
    await page.getByTestId("stale-outline").waitFor();
    assert.match(await label("/main/@do/0"), /say “Hello! Are you ready to start\?”/);
    await picture("stale-outline");
    await page.getByRole("button", { name: "Undo" }).click();
    assert.equal(await page.getByTestId("stale-outline").count(), 0);
  });
});
