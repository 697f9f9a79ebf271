import type { Json } from "../api/types";
import { buildGraph, MAX_NODES } from "./graph";

const doc: Json = {
  dmpl: "1.0",
  main: { "@do": [{ "@act": "`hi`" }, { await: ["input"], "@fork": [{ "@act": "`a`" }, { "@act": "`b`" }, { "@act": "`c`" }] }] },
};

describe("policy graph", () => {
  it("makes forks OR nodes, sequences AND nodes and links parents to children", () => {
    const g = buildGraph(doc);
    const kind = Object.fromEntries(g.nodes.map((n) => [n.id, n.kind]));
    expect(kind["/main"]).toBe("and");
    expect(kind["/main/@do/1"]).toBe("or");
    expect(kind["/main/@do/1/@fork/2"]).toBe("leaf");
    expect(g.edges.map((e) => `${e.from}>${e.to}`).sort()).toEqual([
      "/main/@do/1>/main/@do/1/@fork/0",
      "/main/@do/1>/main/@do/1/@fork/1",
      "/main/@do/1>/main/@do/1/@fork/2",
      "/main>/main/@do/0",
      "/main>/main/@do/1",
    ]);
  });
  it("lays siblings out left to right in document order, children below parents", () => {
    const g = buildGraph(doc);
    const at = Object.fromEntries(g.nodes.map((n) => [n.id, n]));
    expect(at["/main/@do/0"].x).toBeLessThan(at["/main/@do/1"].x);
    expect(at["/main/@do/1/@fork/0"].x).toBeLessThan(at["/main/@do/1/@fork/1"].x);
    expect(at["/main/@do/1/@fork/1"].x).toBeLessThan(at["/main/@do/1/@fork/2"].x);
    expect(at["/main/@do/1/@fork/0"].y).toBeGreaterThan(at["/main/@do/1"].y);
  });
  it("caps the picture of a huge policy and says how much it left out", () => {
    const big: Json = { dmpl: "1.0", main: { "@do": Array.from({ length: MAX_NODES + 50 }, (_, i) => ({ "@act": `\`${i}\`` })) } };
    const g = buildGraph(big);
    expect(g.nodes).toHaveLength(MAX_NODES);
    expect(g.omitted).toBe(51);
  });
});
