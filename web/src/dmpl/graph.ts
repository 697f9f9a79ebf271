/** The And-Or structure of a policy (forks are OR nodes, sequences AND nodes, the rest leaves), laid out by dagre. */
import { Graph, layout } from "@dagrejs/dagre";
import type { Json } from "../api/types";
import { getAt } from "./pointer";
import { outlineRows } from "./statements";
import { statementWords, wordsToString } from "./words";

export type NodeKind = "or" | "and" | "leaf";

export interface GraphNode {
  id: string;
  kind: NodeKind;
  label: string;
  x: number;
  y: number;
  width: number;
  height: number;
}

export interface GraphEdge {
  from: string;
  to: string;
  points: { x: number; y: number }[];
}

export interface PolicyGraph {
  nodes: GraphNode[];
  edges: GraphEdge[];
  width: number;
  height: number;
  /** Statements left out because the picture would be unreadable. */
  omitted: number;
}

export const MAX_NODES = 400;
const LABEL_CHARS = 34;

function short(s: string): string {
  return s.length > LABEL_CHARS ? s.slice(0, LABEL_CHARS - 1) + "…" : s;
}

export function buildGraph(doc: Json): PolicyGraph {
  const rows = outlineRows(doc);
  const kept = rows.slice(0, MAX_NODES);
  const g = new Graph();
  g.setGraph({ rankdir: "TB", nodesep: 18, ranksep: 36, marginx: 12, marginy: 12 });
  g.setDefaultEdgeLabel(() => ({}));
  const ids = new Set(kept.map((r) => r.pointer));
  const info = new Map<string, { kind: NodeKind; label: string }>();
  for (const r of kept) {
    const kind: NodeKind = r.effect === "@fork" ? "or" : r.effect === "@do" ? "and" : "leaf";
    const words = wordsToString(statementWords(getAt(doc, r.pointer)));
    const label = (r.depth === 0 ? `${r.root}: ` : "") + short(kind === "or" ? "OR · " + words : kind === "and" ? "AND · " + words : words);
    info.set(r.pointer, { kind, label });
    g.setNode(r.pointer, { width: Math.max(90, label.length * 6.6 + 20), height: 30 });
  }
  for (const r of kept) {
    if (r.parentList === null) continue;
    const parent = r.parentList.slice(0, r.parentList.lastIndexOf("/"));
    if (ids.has(parent)) g.setEdge(parent, r.pointer);
  }
  // A @def body hangs below its definition.
  for (const r of kept) {
    if (r.pointer.endsWith("/val")) {
      const parent = r.pointer.slice(0, -4);
      if (ids.has(parent)) g.setEdge(parent, r.pointer);
    }
  }
  // Siblings keep document order, left to right.
  const constraints: { left: string; right: string }[] = [];
  for (let i = 1; i < kept.length; i++) {
    const cur = kept[i];
    if (cur.parentList === null || cur.index === 0) continue;
    const left = kept.slice(0, i).reverse().find((r) => r.parentList === cur.parentList && r.index === cur.index - 1);
    if (left) constraints.push({ left: left.pointer, right: cur.pointer });
  }
  layout(g, { constraints });
  const nodes: GraphNode[] = kept.map((r) => {
    const n = g.node(r.pointer);
    const i = info.get(r.pointer)!;
    return { id: r.pointer, kind: i.kind, label: i.label, x: n.x, y: n.y, width: n.width, height: n.height };
  });
  const edges: GraphEdge[] = g.edges().map((e) => ({ from: e.v, to: e.w, points: g.edge(e).points ?? [] }));
  const graph = g.graph();
  return { nodes, edges, width: graph.width ?? 0, height: graph.height ?? 0, omitted: rows.length - kept.length };
}
