import type { Json } from "../api/types";
import { parseExpr, printExpr } from "./expr";
import { compileCondition, compileValue, readCondition, readValue, type Condition, type PlainValue } from "./plain";
import { compileTemplate, templateOf } from "./template";

const ok = <T,>(r: { ok: true; value: T } | { ok: false; message: string }): T => {
  if (!r.ok) throw new Error(r.message);
  return r.value;
};

describe("Say templates", () => {
  it("compile placeholders with to_str and read back as the same text", () => {
    const t = "So that's one {size} coffee";
    const dmpl = ok(compileTemplate(t));
    expect(dmpl).toEqual(["+", "`So that's one `", ["to_str", "size"], "` coffee`"]);
    expect(templateOf(dmpl)).toBe(t);
    expect(ok(compileTemplate("Hello!"))).toBe("`Hello!`");
    expect(ok(compileTemplate("{size}"))).toEqual(["to_str", "size"]);
    for (const text of ["Hello!", "{size}", "{a}{b}", "Milk: {milk}.", "braces {{like this}} stay", "", "x {order.size} y"]) {
      expect(templateOf(ok(compileTemplate(text)))).toBe(text);
    }
  });
  it("writes literal braces as {{ and }}", () => {
    expect(ok(compileTemplate("a {{b}} c"))).toBe("`a {b} c`");
    expect(templateOf("`a {b} c`")).toBe("a {{b}} c");
  });
  it("reports a broken placeholder where it is", () => {
    const r = compileTemplate("one {big size} coffee");
    expect(r.ok).toBe(false);
    if (!r.ok) {
      expect(r.at).toBe(4);
      expect(r.message).toMatch(/variable name between the braces/);
    }
    expect(compileTemplate("one {size coffee").ok).toBe(false);
    expect(compileTemplate("one size} coffee").ok).toBe(false);
  });
  it("lists the names a template uses", () => {
    const r = compileTemplate("{size} and {milk}");
    expect(r.ok && r.names).toEqual(["size", "milk"]);
  });
  it("is not a template when the JSON is something else", () => {
    expect(templateOf(["+", "`a`", "x"])).toBeNull();
    expect(templateOf({ "`text`": "`hi`" })).toBeNull();
  });
});

describe("the readable expression syntax", () => {
  const pairs: [string, Json][] = [
    ['size == "large" and not milk', ["&&", ["==", "size", "`large`"], ["!", "milk"]]],
    ["a + b + c", ["+", "a", "b", "c"]],
    ["(a + b) + c", ["+", ["+", "a", "b"], "c"]],
    ["count >= 3 or done", ["||", [">=", "count", 3], "done"]],
    ["len(items) > 2", [">", ["len", "items"], 2]],
    ['input("yes")', ["input", "`yes`"]],
    ["size != null", ["!=", "size", null]],
    ["[1, 2, x]", ["", 1, 2, "x"]],
    ["-x * 2", ["*", ["-", "x"], 2]],
    ["-5", -5],
    ["true", true],
  ];
  it.each(pairs)("%s ⇄ DMPL", (text, dmpl) => {
    expect(ok(parseExpr(text))).toEqual(dmpl);
    expect(printExpr(dmpl)).toBe(text);
  });
  it("accepts the typeset symbols and keyword spellings", () => {
    expect(ok(parseExpr("a ≠ b ∧ ¬c"))).toEqual(["&&", ["!=", "a", "b"], ["!", "c"]]);
    expect(ok(parseExpr("a && b || c"))).toEqual(["||", ["&&", "a", "b"], "c"]);
  });
  it("says where the text is wrong", () => {
    const r = parseExpr("size == ");
    expect(r.ok).toBe(false);
    if (!r.ok) expect(r.message).toMatch(/missing at the end/);
    const chained = parseExpr("a < b < c");
    expect(!chained.ok && chained.message).toMatch(/do not chain/);
    const quote = parseExpr('size == "large');
    expect(!quote.ok && quote.at).toBe(8);
    expect(parseExpr("").ok).toBe(false);
  });
  it("prints nothing for JSON it cannot write exactly", () => {
    expect(printExpr({ a: 1 })).toBeNull();
    expect(printExpr("two words")).toBeNull();
  });
});

describe("plain values", () => {
  const values: [PlainValue, Json][] = [
    [{ kind: "text", text: "small" }, "`small`"],
    [{ kind: "text", text: "a {size} one" }, ["+", "`a `", ["to_str", "size"], "` one`"]],
    [{ kind: "variable", name: "size" }, "size"],
    [{ kind: "number", n: 3 }, 3],
    [{ kind: "yesno", yes: true }, true],
    [{ kind: "words" }, ["get", "`text`", "_input"]],
    [{ kind: "intent" }, ["get", "`intent`", "_input"]],
    [{ kind: "nothing" }, null],
  ];
  it.each(values)("%j ⇄ DMPL", (v, dmpl) => {
    expect(ok(compileValue(v))).toEqual(dmpl);
    expect(readValue(dmpl)).toEqual(v);
  });
  it("keeps text and a variable apart: no backticks for the writer", () => {
    expect(ok(compileValue({ kind: "text", text: "small" }))).not.toEqual(ok(compileValue({ kind: "variable", name: "small" })));
  });
  it("refuses a variable name with spaces, at the field", () => {
    const r = compileValue({ kind: "variable", name: "my size" });
    expect(!r.ok && r.message).toMatch(/not a variable name/);
  });
  it("is null for an expression beyond plain values", () => {
    expect(readValue(["+", "a", 1])).toBeNull();
  });
});

describe("conditions in words", () => {
  const conds: [Condition, Json][] = [
    [{ join: "&&", clauses: [{ not: false, kind: "says", intent: "yes" }] }, ["input", "`yes`"]],
    [{ join: "&&", clauses: [{ not: false, kind: "known", name: "size", known: false }] }, ["==", "size", null]],
    [
      { join: "||", clauses: [{ not: false, kind: "known", name: "size", known: true }, { not: true, kind: "compare", name: "milk", op: "==", value: { kind: "text", text: "yes" } }] },
      ["||", ["!=", "size", null], ["!", ["==", "milk", "`yes`"]]],
    ],
    [{ join: "&&", clauses: [{ not: false, kind: "compare", name: "count", op: ">=", value: { kind: "number", n: 2 } }, { not: false, kind: "answered" }] }, ["&&", [">=", "count", 2], ["input"]]],
    [{ join: "&&", clauses: [{ not: false, kind: "exact", words: "small please" }] }, ["&&", ["input"], ["==", ["get", "`text`", "_input"], "`small please`"]]],
  ];
  it.each(conds)("%j ⇄ DMPL", (c, dmpl) => {
    expect(ok(compileCondition(c))).toEqual(dmpl);
    expect(readCondition(dmpl)).toEqual(c);
    // and the typed syntax reads the same JSON back
    const text = printExpr(dmpl);
    expect(text).not.toBeNull();
    expect(ok(parseExpr(text!))).toEqual(dmpl);
  });
  it("gives a message for an incomplete clause", () => {
    const r = compileCondition({ join: "&&", clauses: [{ not: false, kind: "compare", name: "", op: "==", value: { kind: "nothing" } }] });
    expect(!r.ok && r.message).toBe("Choose a variable.");
    expect(compileCondition({ join: "&&", clauses: [] }).ok).toBe(false);
  });
  it("is null beyond the builder (then the syntax shows it)", () => {
    expect(readCondition(["&&", ["||", "a", "b"], "c"])).toBeNull();
  });
});
