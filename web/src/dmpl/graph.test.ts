import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import type { Json } from "../api/types";
import { buildGraph, CARD_WIDTH, fitCollapse, fitScale, LINE_CHARS, MAX_NODES, MIN_READABLE_SCALE, nodeLabel, onPath, SEQ_ROWS, wrapLabel, type PolicyGraph } from "./graph";
import { outlineRows } from "./statements";

const doc: Json = {
  dmpl: "1.0",
  main: {
    "@do": [
      { "@act": "`hi`" },
      { note: "ask the size", await: ["input"], "@fork": [{ "@act": "`a`" }, { "@act": "`b`" }, { "@act": "`c`" }] },
      { "@act": "`bye`" },
    ],
  },
};

const at = (g: PolicyGraph) => Object.fromEntries(g.nodes.map((n) => [n.id, n]));
const cake = JSON.parse(readFileSync(resolve(__dirname, "../../../examples/cake_vendor.json"), "utf8")) as Json;

/** A 200-statement policy of the shape writers build: topics, each with a question (also used by the flows). */
const bigPolicy = (): Json => JSON.parse(readFileSync(resolve(__dirname, "../../e2e/data/help-desk-200.json"), "utf8")) as Json;

describe("policy graph", () => {
  it("makes forks OR nodes, sequences AND nodes and links parents to children", () => {
    const g = buildGraph(doc);
    const n = at(g);
    expect(n["/main"].kind).toBe("and");
    expect(n["/main/@do/1"].kind).toBe("or");
    expect(n["/main/@do/1/@fork/2"].kind).toBe("leaf");
    expect(g.edges.filter((e) => e.to).map((e) => `${e.from}>${e.to}`).sort()).toEqual([
      "/main/@do/1>/main/@do/1/@fork/0",
      "/main/@do/1>/main/@do/1/@fork/1",
      "/main/@do/1>/main/@do/1/@fork/2",
      "/main>/main/@do/0",
      "/main>/main/@do/1",
      "/main>/main/@do/2",
    ]);
  });

  it("reads in document order: a sequence top to bottom, a fork's options left to right, the root first", () => {
    const n = at(buildGraph(doc));
    expect(n["/main"].y).toBeLessThan(n["/main/@do/0"].y);
    expect(n["/main/@do/0"].y).toBeLessThan(n["/main/@do/1"].y);
    // The next step comes after the whole fork, below its options.
    expect(n["/main/@do/2"].y).toBeGreaterThan(n["/main/@do/1/@fork/0"].y + n["/main/@do/1/@fork/0"].height);
    expect(n["/main/@do/1/@fork/0"].x).toBeLessThan(n["/main/@do/1/@fork/1"].x);
    expect(n["/main/@do/1/@fork/1"].x).toBeLessThan(n["/main/@do/1/@fork/2"].x);
    expect(n["/main/@do/1/@fork/0"].y).toBe(n["/main/@do/1/@fork/2"].y);
    expect([n["/main"].x, n["/main"].y]).toEqual([12, 12]);
  });

  it("never overlaps two cards, on the cake vendor either", () => {
    for (const g of [buildGraph(doc), buildGraph(cake), buildGraph(cake, { columns: 2 })]) {
      const boxes = g.nodes;
      for (let i = 0; i < boxes.length; i++) {
        for (let j = i + 1; j < boxes.length; j++) {
          const a = boxes[i];
          const b = boxes[j];
          const apart = a.x + a.width <= b.x || b.x + b.width <= a.x || a.y + a.height <= b.y || b.y + b.height <= a.y;
          expect(apart, `${a.id} and ${b.id}`).toBe(true);
        }
        expect(boxes[i].x + boxes[i].width).toBeLessThanOrEqual(g.width);
        expect(boxes[i].y + boxes[i].height).toBeLessThanOrEqual(g.height);
      }
    }
  });

  it("labels with short notes, else the outline's words, wrapped and never cut", () => {
    const n = at(buildGraph(doc));
    expect(n["/main/@do/1"].label).toBe("ask the size");
    expect(n["/main/@do/0"].label).toBe("say “hi”");
    expect(n["/main"].label).toBe("main: do these in order");
    const long = "x".repeat(10) + " a rather long sentence that a writer might well put into a note";
    expect(nodeLabel({ note: long, "@act": "`hi`" })).toEqual({ label: "say “hi”", note: long });
    const lines = wrapLabel("say “Our cheesecakes come in strawberry or plain, and our layer cakes in three flavors.”");
    expect(lines.length).toBeGreaterThan(2);
    expect(lines.every((l) => l.length <= LINE_CHARS)).toBe(true);
    expect(lines.join(" ")).toBe("say “Our cheesecakes come in strawberry or plain, and our layer cakes in three flavors.”");
    expect(wrapLabel("a".repeat(70))).toEqual(["a".repeat(28), "a".repeat(28), "a".repeat(14)]);
    // The card grows with its lines.
    const g = buildGraph({ dmpl: "1.0", main: { "@act": "`" + "word ".repeat(40) + "`" } });
    expect(g.nodes[0].lines.length).toBeGreaterThan(5);
    expect(g.nodes[0].height).toBeGreaterThan(15 * g.nodes[0].lines.length);
  });

  it("wraps a large fork onto rows and a long sequence onto columns", () => {
    const wide: Json = { dmpl: "1.0", main: { "@fork": Array.from({ length: 10 }, (_, i) => ({ "@act": `\`${i}\`` })) } };
    const n = at(buildGraph(wide, { columns: 4 }));
    expect(n["/main/@fork/3"].y).toBe(n["/main/@fork/0"].y);
    expect(n["/main/@fork/4"].y).toBeGreaterThan(n["/main/@fork/0"].y);
    expect(n["/main/@fork/4"].x).toBe(n["/main/@fork/0"].x);
    const long: Json = { dmpl: "1.0", main: { "@do": Array.from({ length: SEQ_ROWS + 3 }, (_, i) => ({ "@act": `\`${i}\`` })) } };
    const m = at(buildGraph(long));
    expect(m[`/main/@do/${SEQ_ROWS}`].x).toBeGreaterThan(m["/main/@do/0"].x + CARD_WIDTH);
    expect(m[`/main/@do/${SEQ_ROWS}`].y).toBe(m["/main/@do/0"].y);
  });

  it("collapses a statement: its children are not drawn, the card says how many it hides", () => {
    const g = buildGraph(doc, { collapsed: new Set(["/main/@do/1"]) });
    const n = at(g);
    expect(n["/main/@do/1/@fork/0"]).toBeUndefined();
    expect(n["/main/@do/1"]).toMatchObject({ collapsed: true, hidden: 3, collapsible: true });
    expect(n["/main/@do/2"].y).toBeLessThan(at(buildGraph(doc))["/main/@do/2"].y);
    expect(onPath(n["/main/@do/1"], new Set(["/main", "/main/@do/1/@fork/2"]))).toBe(true);
    expect(onPath(n["/main/@do/0"], new Set(["/main", "/main/@do/1/@fork/2"]))).toBe(false);
  });

  it("fits the cake vendor and a 200-statement policy on a screen at a readable size", () => {
    const view = { width: 820, height: 640 };
    const big = bigPolicy();
    expect(outlineRows(big).length).toBeGreaterThanOrEqual(200);
    for (const d of [cake, big]) {
      const before = fitScale(buildGraph(d), view);
      expect(before).toBeLessThan(MIN_READABLE_SCALE); // all of it open is too big to read
      const { collapsed, columns } = fitCollapse(d, view);
      const g = buildGraph(d, { collapsed, columns });
      expect(fitScale(g, view)).toBeGreaterThanOrEqual(MIN_READABLE_SCALE);
      expect(collapsed.has("/main")).toBe(false);
      // It collapses only what it must: the picture still shows more than the root's children.
      expect(g.nodes.length).toBeGreaterThan(10);
      expect(g.nodes[0].id).toBe("/main");
    }
    // A small policy is left open.
    expect(fitCollapse(doc, view).collapsed.size).toBe(0);
  });

  it("caps the picture of a huge policy and says how much it left out", () => {
    const big: Json = { dmpl: "1.0", main: { "@do": Array.from({ length: MAX_NODES + 50 }, (_, i) => ({ "@act": `\`${i}\`` })) } };
    const g = buildGraph(big);
    expect(g.nodes).toHaveLength(MAX_NODES);
    expect(g.omitted).toBe(51);
  });
});
