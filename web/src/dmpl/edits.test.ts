import type { Json } from "../api/types";
import { canRemove, duplicate, insertAfter, insertInside, moveBefore, moveBy, remove } from "./edits";

const doc = (): Json => ({
  dmpl: "1.0",
  main: { "@do": [{ "@act": "`a`" }, { "@act": "`b`" }, { "@fork": [{ "@act": "`c`" }, { "@act": "`d`" }] }] },
  components: { Q: { "@act": "`q`" } },
});

describe("outline edits", () => {
  it("inserts after a statement and selects the new one", () => {
    const r = insertAfter(doc(), "/main/@do/0", { "@act": "`new`" });
    expect((r.doc as any).main["@do"].map((s: any) => s["@act"] ?? "fork")).toEqual(["`a`", "`new`", "`b`", "fork"]);
    expect(r.select).toBe("/main/@do/1");
  });
  it("wraps a single-statement root in a sequence when adding inside it", () => {
    const r = insertInside(doc(), "/components/Q", { "@act": "`r`" });
    expect((r.doc as any).components.Q).toEqual({ "@do": [{ "@act": "`q`" }, { "@act": "`r`" }] });
    expect(r.select).toBe("/components/Q/@do/1");
  });
  it("deletes list items and components but not main", () => {
    const r = remove(doc(), "/main/@do/2/@fork/1");
    expect((r.doc as any).main["@do"][2]["@fork"]).toHaveLength(1);
    expect(r.select).toBe("/main/@do/2/@fork/0");
    expect(canRemove(doc(), "/main")).toBe(false);
    expect(canRemove(doc(), "/components/Q")).toBe(true);
    expect(() => remove(doc(), "/main")).toThrow(/cannot be deleted/);
  });
  it("duplicates next to the original", () => {
    const r = duplicate(doc(), "/main/@do/1");
    expect((r.doc as any).main["@do"][2]).toEqual({ "@act": "`b`" });
  });
  it("moves up and down within bounds", () => {
    expect(moveBy(doc(), "/main/@do/0", -1)).toBeNull();
    const r = moveBy(doc(), "/main/@do/0", 1)!;
    expect((r.doc as any).main["@do"][1]).toEqual({ "@act": "`a`" });
    expect(r.select).toBe("/main/@do/1");
  });
  it("drags into another list, fixing the target's pointer after the removal", () => {
    const r = moveBefore(doc(), "/main/@do/0", "/main/@do/2/@fork/1")!;
    const main = (r.doc as any).main["@do"];
    expect(main).toHaveLength(2);
    expect(main[1]["@fork"].map((s: any) => s["@act"])).toEqual(["`c`", "`a`", "`d`"]);
    expect(r.select).toBe("/main/@do/1/@fork/1");
  });
  it("refuses to drop a statement into itself", () => {
    expect(moveBefore(doc(), "/main/@do/2", "/main/@do/2/@fork/0")).toBeNull();
  });
});
