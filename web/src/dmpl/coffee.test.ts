/**
 * The coffee-order bot as the studio's forms compile it is the same document the interpreter's
 * tests run (`tests/core/data/coffee_order.json`, `tests/core/test_ask_block.py`): what a writer
 * builds is what the semantics are checked on.
 */
import { readFileSync } from "node:fs";
import path from "node:path";
import type { Json, JsonObject } from "../api/types";
import { applyAsk, newAsk, YES_NO, type Ask } from "./ask";
import { compileTemplate } from "./template";

export function coffeeOrder(): Json {
  let doc: Json = {
    dmpl: "1.0",
    name: "Coffee order",
    intents: { yes: ["yes", "sure", "yes please"], no: ["no", "nope", "not now"] },
    main: { "@do": [{ "@act": "`Hi! Welcome to the coffee bar.`", note: "The greeting.", once: true }, { "@act": "`x`" }, { "@act": "`x`" }] },
  };
  const size: Ask = {
    ...newAsk("size"), question: "What size would you like, small or large?", answer: "values",
    values: [{ value: "small", intent: "size_small", synonyms: ["a small one", "little"] }, { value: "large", intent: "size_large", synonyms: ["a large one", "big"] }],
    reprompt: "Sorry, I didn't get that. Small or large?", confirm: "{size}, got it.", anytime: true,
  };
  const milk: Ask = { ...newAsk("milk"), question: "Would you like milk?", answer: "values", values: YES_NO.map((v) => ({ ...v, synonyms: v.value === "yes" ? ["sure", "yes please"] : ["nope", "not now"] })), reprompt: "Please say yes or no." };
  const r1 = applyAsk(doc, "/main/@do/1", null, size);
  if (!r1.ok) throw new Error(r1.message);
  const r2 = applyAsk(r1.doc, "/main/@fork/1/@do/2", null, milk);
  if (!r2.ok) throw new Error(r2.message);
  doc = r2.doc;
  const steps = ((doc as JsonObject).main as JsonObject)["@fork"] as JsonObject[];
  const confirm = compileTemplate("So that's one {size} coffee, milk: {milk}.");
  if (!confirm.ok) throw new Error(confirm.message);
  (steps[1]["@do"] as Json[]).push({ "@act": confirm.value }, { "@act": "`Goodbye!`" }, { "@pop": null });
  return doc;
}

it("compiles to the document the interpreter's tests run", () => {
  const file = path.resolve(__dirname, "../../../tests/core/data/coffee_order.json");
  const expected = JSON.parse(readFileSync(file, "utf8")) as Json;
  expect(coffeeOrder()).toEqual(expected);
});
