import type { Json } from "../api/types";
import { canRemove, changeKind, duplicate, insertAfter, insertInside, moveBefore, moveBy, remove } from "./edits";
import { getAt } from "./pointer";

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

import { hideCollapsed, outlineRows } from "./statements";

describe("outline rows", () => {
  it("lists statements in reading order with depth and parent list", () => {
    const rows = outlineRows(doc());
    expect(rows.map((r) => r.pointer)).toEqual([
      "/main", "/main/@do/0", "/main/@do/1", "/main/@do/2", "/main/@do/2/@fork/0", "/main/@do/2/@fork/1", "/components/Q",
    ]);
    expect(rows[4]).toMatchObject({ depth: 2, parentList: "/main/@do/2/@fork", index: 0, inFork: true, effect: "@act" });
    expect(rows[6]).toMatchObject({ depth: 0, root: "Q" });
  });
  it("hides the children of collapsed statements, the same way whether collapsing while walking or after", () => {
    const collapsed = new Set(["/main/@do/2"]);
    const hidden = hideCollapsed(outlineRows(doc()), collapsed);
    expect(hidden.map((r) => r.pointer)).toEqual(["/main", "/main/@do/0", "/main/@do/1", "/main/@do/2", "/components/Q"]);
    expect(outlineRows(doc(), collapsed)).toEqual(hidden);
  });
});

describe("changing a step's kind keeps what it holds", () => {
  const eight: Json = { dmpl: "1.0", main: { "@do": [{ note: "n", "@do": Array.from({ length: 8 }, (_, i) => ({ "@act": `\`s${i}\`` })) }, { "@act": "`end`" }] } };
  it("a sequence becomes a choice with the same eight options", () => {
    const r = changeKind(eight, "/main/@do/0", "@fork", { "@fork": [] });
    expect((getAt(r.doc, "/main/@do/0/@fork") as Json[]).length).toBe(8);
    expect(getAt(r.doc, "/main/@do/0/note")).toBe("n");
    expect(r.moved).toBeNull();
  });
  it("a sequence that becomes a say puts its steps after it", () => {
    const r = changeKind(eight, "/main/@do/0", "@act", { "@act": "`Hello!`" });
    const list = getAt(r.doc, "/main/@do") as Json[];
    expect(list.length).toBe(10);
    expect(list[1]).toEqual({ "@act": "`s0`" });
    expect(list[9]).toEqual({ "@act": "`end`" });
    expect(r.moved).toBe("The 8 steps that were inside now follow it.");
  });
  it("at the root they follow it in a sequence", () => {
    const r = changeKind({ dmpl: "1.0", main: { "@fork": [{ "@act": "`a`" }] } }, "/main", "@pop", { "@pop": null });
    expect(getAt(r.doc, "/main")).toEqual({ "@do": [{ "@pop": null }, { "@act": "`a`" }] });
    expect(r.select).toBe("/main/@do/0");
  });
  it("a say that becomes a sequence is its first step", () => {
    const r = changeKind(doc(), "/main/@do/0", "@do", { "@do": [{ "@act": "`Hello!`" }] });
    expect(getAt(r.doc, "/main/@do/0")).toEqual({ "@do": [{ "@act": "`a`" }] });
  });
});

describe("a step that becomes an Ask block", () => {
  it("keeps its note and id on the block and its condition on a sequence around it", async () => {
    const { compileAsk, newAsk, readAsk } = await import("./ask");
    const d: Json = { dmpl: "1.0", main: { "@do": [{ if: ["input", "`go`"], note: "n", id: "q", "@act": "`Hi`" }] } };
    const r = changeKind(d, "/main/@do/0", "ask", compileAsk(newAsk("answer")));
    const outer = getAt(r.doc, "/main/@do/0") as { if: Json; "@do": Json[] };
    expect(outer.if).toEqual(["input", "`go`"]);
    const block = readAsk(outer["@do"][0]);
    expect(block?.note).toBe("n");
    expect(block?.id).toBe("q");
  });
});
