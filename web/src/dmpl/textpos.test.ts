import { headSpanOf, indexText, jsonSyntaxError, pointerAtOffset, spanOf } from "./textpos";

const text = JSON.stringify({ main: { "@do": [{ "@act": "`a`" }, { "@akt": "`b`" }] } }, null, 2);

describe("text positions", () => {
  it("finds the text of a pointer and the pointer at a place", () => {
    const index = indexText(text);
    const span = spanOf(index, "/main/@do/1")!;
    expect(text.slice(span.from, span.to)).toContain("@akt");
    expect(pointerAtOffset(text, text.indexOf("`b`") + 1)).toBe("/main/@do/1/@akt");
    const head = headSpanOf(text, index, "/main/@do/1")!;
    expect(text.slice(head.from, head.to)).toBe("{");
  });
  it("falls back to the nearest existing ancestor", () => {
    const index = indexText(text);
    expect(spanOf(index, "/main/@do/9")).toEqual(spanOf(index, "/main/@do"));
  });
  it("locates syntax errors by line and column", () => {
    const err = jsonSyntaxError('{\n  "a": 1,\n}');
    expect(err).not.toBeNull();
    expect(err!.line).toBe(3);
    expect(jsonSyntaxError("[1]")).toBeNull();
  });
});
