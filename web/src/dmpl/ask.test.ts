import type { Json, JsonObject } from "../api/types";
import { applyAsk, askErrors, compileAsk, compileHandler, intentFor, newAsk, readAsk, readHandler, YES_NO, type Ask } from "./ask";
import { getAt } from "./pointer";

const size: Ask = {
  ...newAsk("size"),
  question: "What size would you like, small or large?",
  answer: "values",
  values: [
    { value: "small", intent: "size_small", synonyms: ["a small one", "little"] },
    { value: "large", intent: "size_large", synonyms: ["a large one", "big"] },
  ],
  reprompt: "Sorry, small or large?",
  confirm: "{size}, got it.",
  anytime: true,
};

const docWith = (main: Json, intents: JsonObject = {}): JsonObject => ({ dmpl: "1.0", intents, main });

describe("the Ask block", () => {
  it("compiles to plain DMPL: ask while unknown, wait, a branch per value, re-prompt and wait again", () => {
    const s = compileAsk(size);
    expect(s.if).toEqual(["==", "size", null]);
    const steps = s["@do"] as JsonObject[];
    expect(steps[0]).toEqual({ "@act": "`What size would you like, small or large?`" });
    expect(steps[1].await).toEqual(["input"]);
    const branches = steps[1]["@fork"] as JsonObject[];
    expect(branches[0]).toEqual({ if: ["input", "`size_small`"], "@do": [{ "@set": "`size`", val: "`small`" }, { "@act": ["+", ["to_str", "size"], "`, got it.`"] }] });
    expect(branches[2]).toEqual({ "@do": [{ "@act": "`Sorry, small or large?`" }, { "@hop": 2 }] });
  });
  it("reads back as the same block (values' synonyms from the intents, the handler from main)", () => {
    const r = applyAsk(docWith({ "@do": [{ "@act": "`Hi`" }, { "@act": "`x`" }] }), "/main/@do/1", null, size);
    expect(r.ok).toBe(true);
    if (!r.ok) return;
    expect(r.pointer).toBe("/main/@fork/1/@do/1");
    const doc = r.doc as JsonObject;
    expect(doc.intents).toEqual({ size_small: ["small", "a small one", "little"], size_large: ["large", "a large one", "big"] });
    const back = readAsk(getAt(doc, r.pointer), doc.intents as JsonObject, doc);
    expect({ ...back, giveUpSay: size.giveUpSay }).toEqual(size); // (a give-up line is kept only with a limit)
    // the handler is the root fork's first branch, read as "re-fills size"
    expect(readHandler(getAt(doc, "/main/@fork/0"))).toEqual({ variable: "size", values: ["small", "large"] });
    // turning "at any time" off takes the handler away and main is a sequence again
    const off = applyAsk(doc, r.pointer, back, { ...size, anytime: false });
    expect(off.ok && off.pointer).toBe("/main/@do/1");
    expect(off.ok && getAt(off.doc, "/main/@do/0")).toEqual({ "@act": "`Hi`" });
  });
  it.each<[string, Partial<Ask>]>([
    ["free text", { answer: "text", values: [], confirm: "" }],
    ["any intent", { answer: "intent", values: [], anytime: false }],
    ["yes / no, three tries then finish", { variable: "milk", values: YES_NO, tries: 3, giveUp: "finish", giveUpSay: "Let's stop here.", anytime: false }],
    ["two tries then a value", { tries: 2, giveUp: "value", giveUpValue: "small", giveUpSay: "", anytime: false }],
  ])("%s: block → DMPL → block is stable", (_name, change) => {
    const a: Ask = { ...size, ...change };
    const r = applyAsk(docWith({ "@do": [{ "@act": "`Hi`" }] }), "/main/@do/0", null, a);
    expect(r.ok).toBe(true);
    if (!r.ok) return;
    const doc = r.doc as JsonObject;
    const back = readAsk(getAt(doc, r.pointer), (doc.intents ?? {}) as JsonObject, doc);
    expect(back).not.toBeNull();
    expect(compileAsk(back!)).toEqual(compileAsk(a));
    if (a.answer === "text") expect(back!.answer).toBe("text");
  });
  it("is plain statements again once a writer changes its shape", () => {
    const s = compileAsk(size);
    (s["@do"] as JsonObject[]).push({ "@act": "`extra`" });
    expect(readAsk(s)).toBeNull();
  });
  it("gives each field its message", () => {
    const e = askErrors({ ...size, variable: "my size", question: "", confirm: "{big size}", values: [] });
    expect(e.variable).toMatch(/not a variable name/);
    expect(e.question).toBe("Write the question.");
    expect(e.confirm).toMatch(/variable name between the braces/);
    expect(e.values).toMatch(/at least one/);
    expect(askErrors(size)).toEqual({});
  });
  it("needs values for a handler", () => {
    expect(compileHandler({ ...size, answer: "text" })).toBeNull();
    expect(intentFor("size", "Extra large!")).toBe("size_extra_large");
  });
  it("keeps an existing intent's examples in their order", () => {
    const doc = docWith({ "@do": [{ "@act": "`Hi`" }] }, { yes: ["sure", "yes"] });
    const r = applyAsk(doc, "/main/@do/0", null, { ...size, anytime: false, values: [{ value: "yes", intent: "yes", synonyms: ["sure", "yep"] }] });
    expect(r.ok && (r.doc as JsonObject).intents).toEqual({ yes: ["sure", "yes", "yep"] });
  });
});

describe("intents made while typing", () => {
  it("an intent of a value that is renamed goes when nothing else tests it", () => {
    const start = docWith({ "@do": [{ "@act": "`Hi`" }] }, { yes: ["yes"] });
    const typing: Ask = { ...size, anytime: false, values: [{ value: "s", intent: "size_s", synonyms: [] }] };
    const r1 = applyAsk(start, "/main/@do/0", null, typing);
    if (!r1.ok) throw new Error(r1.message);
    expect(Object.keys((r1.doc as JsonObject).intents as JsonObject)).toEqual(["yes", "size_s"]);
    const done: Ask = { ...typing, values: [{ value: "small", intent: "size_small", synonyms: [] }] };
    const r2 = applyAsk(r1.doc, r1.pointer, typing, done);
    if (!r2.ok) throw new Error(r2.message);
    expect((r2.doc as JsonObject).intents).toEqual({ yes: ["yes"], size_small: ["small"] });
  });
});
