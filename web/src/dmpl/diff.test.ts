import type { Json } from "../api/types";
import { diffDocuments, diffSummary } from "./diff";

const v1: Json = { dmpl: "1.0", fluents: { a: 1 }, main: { "@do": [{ "@act": "`hi`" }, { "@act": "`bye`" }] } };
const v2: Json = {
  dmpl: "1.0",
  fluents: { a: 2 },
  main: { "@do": [{ "@act": "`hello`" }, { "@act": "`bye`" }, { "@pop": null }] },
};

describe("statement diff", () => {
  it("pairs changed statements and finds added ones", () => {
    const rows = diffDocuments(v1, v2);
    expect(diffSummary(rows)).toEqual({ same: 2, changed: 2, added: 1, removed: 0 });
    const changed = rows.filter((r) => r.kind === "changed").map((r) => r.right!.pointer);
    expect(changed).toEqual(["/fluents/a", "/main/@do/0"]);
    expect(rows.find((r) => r.kind === "added")!.right!.pointer).toBe("/main/@do/2");
  });
  it("reports identical versions as all the same", () => {
    const rows = diffDocuments(v1, structuredClone(v1));
    expect(rows.every((r) => r.kind === "same")).toBe(true);
  });
  it("shows a change of the classifier's threshold among the settings", () => {
    const rows = diffDocuments({ ...(v1 as object), nlu: { threshold: 0.3 } } as Json,
                               { ...(v1 as object), nlu: { threshold: 0.45 } } as Json);
    const changed = rows.filter((r) => r.kind === "changed");
    expect(changed.map((r) => [r.right!.pointer, r.right!.section])).toEqual([["/nlu", "settings"]]);
  });
  it("shows a removal on the left only", () => {
    const rows = diffDocuments(v2, v1);
    const removed = rows.find((r) => r.kind === "removed")!;
    expect(removed.left!.pointer).toBe("/main/@do/2");
    expect(removed.right).toBeUndefined();
  });
});
