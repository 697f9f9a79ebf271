import type { Json } from "../api/types";
import { applySuggestion, suggestionLabel } from "./suggest";

describe("applying suggestions", () => {
  it("renames a misspelt statement key, keeping its value and order", () => {
    const doc: Json = { "@fork": [{ if: true, "@akt": "`x`" }] };
    const fixed = applySuggestion(doc, { pointer: "/@fork/0", message: 'unknown key "@akt"', suggestion: "@act" });
    expect(fixed).toEqual({ "@fork": [{ if: true, "@act": "`x`" }] });
    expect(Object.keys((fixed as any)["@fork"][0])).toEqual(["if", "@act"]);
  });
  it("understands a suggestion written as a sentence", () => {
    const doc: Json = { "@akt": "`x`" };
    expect(applySuggestion(doc, { pointer: "", message: "m", suggestion: 'did you mean "@act"?' })).toEqual({ "@act": "`x`" });
  });
  it("replaces a misspelt component name and keeps it a literal", () => {
    const doc: Json = { dmpl: "1.0", main: { "@run": "`Questoin`" }, components: { Question: { "@act": "`q`" } } };
    const fixed = applySuggestion(doc, { pointer: "/main/@run", message: "no component", suggestion: "Question" });
    expect((fixed as any).main["@run"]).toBe("`Question`");
  });
  it("renames misspelt keys of the document's NLU settings", () => {
    const doc: Json = { dmpl: "1.0", NLU: { treshold: 0.4 }, main: { "@act": "`x`" } };
    const top = applySuggestion(doc, { pointer: "", message: 'unknown key "NLU"', suggestion: "nlu" });
    expect(top).toEqual({ dmpl: "1.0", nlu: { treshold: 0.4 }, main: { "@act": "`x`" } });
    const inner = applySuggestion(top as Json, { pointer: "/nlu", message: 'unknown key "treshold"', suggestion: "threshold" });
    expect((inner as any).nlu).toEqual({ threshold: 0.4 });
  });
  it("gives up on advice that is not an edit", () => {
    const doc: Json = { "@set": "`a`" };
    expect(applySuggestion(doc, { pointer: "", message: "needs val", suggestion: "add a val" })).toBeNull();
    expect(applySuggestion(doc, { pointer: "", message: "m" })).toBeNull();
  });
});

describe("writer warnings' one-click fixes", () => {
  it("makes words an intent with a merge patch of the document", () => {
    const doc = { dmpl: "1.0", intents: { yes: ["yes"] }, main: { if: ["input", "`small please`"], "@act": "`ok`" } };
    const issue = { pointer: "/main/if/1", message: "m", code: "input_not_intent", suggestion: '{"intents": {"small please": ["small please"]}}' };
    expect(suggestionLabel(issue)).toBe("Make it an intent");
    expect(applySuggestion(doc, issue)).toEqual({ ...doc, intents: { yes: ["yes"], "small please": ["small please"] } });
  });
  it("puts a step in the other order", () => {
    const doc = { dmpl: "1.0", main: { "@do": [{ if: ["input", "`yes`"], await: ["input"], "@act": "`ok`" }] } };
    const fixed = { await: ["input"], "@do": [{ if: ["input", "`yes`"], "@act": "`ok`" }] };
    const issue = { pointer: "/main/@do/0", message: "m", code: "condition_before_wait", suggestion: JSON.stringify(fixed) };
    expect(applySuggestion(doc, issue)).toEqual({ dmpl: "1.0", main: { "@do": [fixed] } });
  });
});
