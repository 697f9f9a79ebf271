import { getAt, insertAt, joinPointer, parsePointer, removeAt, setAt } from "./pointer";

describe("JSON Pointer", () => {
  it("round-trips escaped tokens", () => {
    expect(parsePointer("/a~1b/c~0d/0")).toEqual(["a/b", "c~d", "0"]);
    expect(joinPointer(["a/b", "c~d", 0])).toBe("/a~1b/c~0d/0");
  });
  it("reads nested values and reports missing ones as undefined", () => {
    const doc = { main: { "@do": [{ "@act": "`hi`" }] } };
    expect(getAt(doc, "/main/@do/0/@act")).toBe("`hi`");
    expect(getAt(doc, "/main/@do/3")).toBeUndefined();
    expect(getAt(doc, "")).toBe(doc);
  });
  it("writes without touching the original and shares untouched branches", () => {
    const doc = { a: { x: 1 }, b: [1, 2, 3] };
    const next = setAt(doc, "/b/1", 20) as typeof doc;
    expect(doc.b).toEqual([1, 2, 3]);
    expect(next.b).toEqual([1, 20, 3]);
    expect(next.a).toBe(doc.a);
    expect(removeAt(doc, "/a")).toEqual({ b: [1, 2, 3] });
    expect(insertAt(doc, "/b", 0, 0)).toEqual({ a: { x: 1 }, b: [0, 1, 2, 3] });
  });
  it("rejects a path through a scalar", () => {
    expect(() => setAt({ a: 1 }, "/a/b", 2)).toThrow(/Cannot descend/);
  });
});
