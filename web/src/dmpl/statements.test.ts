import type { Json } from "../api/types";
import { insertAfter, remove } from "./edits";
import { setAt } from "./pointer";
import { outlineRows, outlineRowsSince } from "./statements";

const doc: Json = {
  dmpl: "1.0",
  main: {
    "@do": [
      { "@act": "`Hello`" },
      { await: ["input"], "@fork": [{ if: ["input", "`yes`"], "@act": "`Great`" }, { "@do": [{ "@act": "`Bye`" }] }] },
      { "@def": ["", "`double`", "`x`"], val: { "@pop": ["*", 2, "x"] } },
    ],
  },
  components: { Ask: { "@act": "`Which one?`" } },
};

describe("outline rows after an edit", () => {
  const prev = { doc, rows: outlineRows(doc) };
  it("keeps the very same rows when a form field changes and the shape does not", () => {
    const typed = setAt(doc, "/main/@do/1/@fork/1/@do/0/@act", "`Goodbye`");
    expect(outlineRowsSince(prev, typed)).toBe(prev.rows);
    const noted = setAt(doc, "/main/@do/1/note", "ask first");
    expect(outlineRowsSince(prev, noted)).toBe(prev.rows);
    const body = setAt(doc, "/main/@do/2/val/@pop", 3);
    expect(outlineRowsSince(prev, body)).toBe(prev.rows);
  });
  it("walks again when a statement changes kind, or one is added, removed or renamed away", () => {
    const cases: Json[] = [
      setAt(doc, "/main/@do/0", { "@do": [{ "@act": "`Hello`" }] }),
      insertAfter(doc, "/main/@do/1/@fork/0", { "@act": "`New`" }).doc,
      remove(doc, "/main/@do/2").doc,
      setAt(doc, "/components", { Other: { "@act": "`Which one?`" } }),
      setAt(doc, "/main/@do/2/val", 4),
    ];
    for (const next of cases) {
      const rows = outlineRowsSince(prev, next);
      expect(rows).not.toBe(prev.rows);
      expect(rows).toEqual(outlineRows(next));
    }
  });
  it("starts from a full walk", () => {
    expect(outlineRowsSince(null, doc)).toEqual(prev.rows);
  });
});
