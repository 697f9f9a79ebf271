/**
 * The picture of a policy: its And-Or tree (forks are OR nodes, sequences AND nodes, the rest
 * leaves), laid out in document order, top to bottom, with no crossing edges.
 *
 * Every statement is a card whose label (its short note, else its sentence in the outline's
 * words) is wrapped onto as many lines as it needs, never cut. A sequence's steps hang below it,
 * one under the other, from a spine on its left; a fork's options hang below it side by side in
 * rows of at most `columns`, each row from its own bar. Collapsed statements show how many steps
 * they hide. `fitCollapse` chooses what to collapse so that the whole picture reads at
 * fit-to-screen.
 */
import type { Json } from "../api/types";
import { getAt } from "./pointer";
import { isObject, outlineRows, type OutlineRow } from "./statements";
import { statementWords, wordsToString } from "./words";

export type NodeKind = "or" | "and" | "leaf";

export interface GraphNode {
  id: string;
  kind: NodeKind;
  /** The whole label, and the lines it is wrapped onto. */
  label: string;
  lines: string[];
  /** The statement's note when it is longer than a name (shown on hover). */
  note: string | null;
  /** Top-left corner and size. */
  x: number;
  y: number;
  width: number;
  height: number;
  depth: number;
  /** Has children (can be collapsed); `hidden` counts the statements a collapse hides. */
  collapsible: boolean;
  collapsed: boolean;
  hidden: number;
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

export interface GraphOptions {
  collapsed?: ReadonlySet<string>;
  /** Options of a fork per row (a larger fork wraps onto more rows). */
  columns?: number;
}

export const MAX_NODES = 400;
export const CARD_WIDTH = 220;
/** Characters per label line at the card's 12 px font. */
export const LINE_CHARS = 28;
const LINE_HEIGHT = 15;
const PAD_Y = 8;
const INDENT = 26;
const GAP_Y = 14;
const GAP_X = 18;
const DROP = 16;
const MARGIN = 12;
const NAME_CHARS = 60;
/** Steps of a sequence per column: a longer one continues in the next column. */
export const SEQ_ROWS = 12;

/** `text` on lines of at most `width` characters, broken between words (a longer word is split). */
export function wrapLabel(text: string, width = LINE_CHARS): string[] {
  const lines: string[] = [];
  let line = "";
  for (const word of text.split(/\s+/).filter(Boolean)) {
    let w = word;
    while (w.length > width) {
      if (line) {
        lines.push(line);
        line = "";
      }
      lines.push(w.slice(0, width));
      w = w.slice(width);
    }
    if (!w) continue;
    if (!line) line = w;
    else if (line.length + 1 + w.length <= width) line += " " + w;
    else {
      lines.push(line);
      line = w;
    }
  }
  if (line || lines.length === 0) lines.push(line);
  return lines;
}

/** A statement's name in the picture: its note when it is short enough to be a name, else its words. */
export function nodeLabel(stmt: Json | undefined): { label: string; note: string | null } {
  const note = isObject(stmt) && typeof stmt.note === "string" && stmt.note.trim() ? stmt.note.trim() : null;
  if (note !== null && note.length <= NAME_CHARS) return { label: note, note: null };
  return { label: wordsToString(statementWords(stmt)), note };
}

interface Tree {
  row: OutlineRow;
  kind: NodeKind;
  label: string;
  lines: string[];
  note: string | null;
  children: Tree[];
  /** Statements below it in the document (all of them, drawn or not). */
  size: number;
}

function kindOf(r: OutlineRow): NodeKind {
  return r.effect === "@fork" ? "or" : r.effect === "@do" ? "and" : "leaf";
}

/** The outline rows (first MAX_NODES) as trees, one per root. */
function trees(doc: Json): { roots: Tree[]; omitted: number; all: number } {
  const rows = outlineRows(doc);
  const kept = rows.slice(0, MAX_NODES);
  const roots: Tree[] = [];
  const stack: Tree[] = [];
  for (const r of kept) {
    const { label, note } = nodeLabel(getAt(doc, r.pointer));
    const full = r.depth === 0 ? `${r.root}: ${label}` : label;
    const t: Tree = { row: r, kind: kindOf(r), label: full, lines: wrapLabel(full), note, children: [], size: 0 };
    while (stack.length > r.depth) stack.pop();
    if (r.depth === 0) roots.push(t);
    else stack[stack.length - 1]?.children.push(t);
    stack.push(t);
  }
  const count = (t: Tree): number => (t.size = t.children.reduce((n, c) => n + 1 + count(c), 0));
  roots.forEach(count);
  return { roots, omitted: rows.length - kept.length, all: rows.length };
}

interface Placed {
  width: number;
  height: number;
}

/** Lays out the trees of `doc`; collapsed statements hide their children. */
export function buildGraph(doc: Json, options: GraphOptions = {}): PolicyGraph {
  const { roots, omitted } = trees(doc);
  return layoutTrees(roots, omitted, options);
}

function layoutTrees(roots: Tree[], omitted: number, options: GraphOptions): PolicyGraph {
  const collapsed = options.collapsed ?? new Set<string>();
  const columns = Math.max(1, options.columns ?? 4);
  const nodes: GraphNode[] = [];
  const edges: GraphEdge[] = [];

  // Places `t` with its top-left at (x, y); returns the size of it and everything below it.
  const place = (t: Tree, x: number, y: number): Placed => {
    const lines = t.lines;
    const isCollapsed = t.children.length > 0 && collapsed.has(t.row.pointer);
    const extra = isCollapsed ? 1 : 0; // the "n steps hidden" line
    const h = PAD_Y * 2 + LINE_HEIGHT * (lines.length + extra);
    nodes.push({
      id: t.row.pointer, kind: t.kind, label: t.label, lines, note: t.note, x, y, width: CARD_WIDTH, height: h,
      depth: t.row.depth, collapsible: t.children.length > 0, collapsed: isCollapsed, hidden: isCollapsed ? t.size : 0,
    });
    let width = CARD_WIDTH;
    let bottom = y + h;
    if (t.children.length === 0 || isCollapsed) return { width, height: h };
    const spineX = x + 12;
    let rowTop = y + h + GAP_Y;
    let spineEnd = y + h;
    // A fork's options side by side, a row at a time: a bar from the spine, a drop to each.
    for (let i = 0; t.kind === "or" && i < t.children.length; i += columns) {
      const row = t.children.slice(i, i + columns);
      let cx = x + INDENT;
      let rowHeight = 0;
      const tops: number[] = [];
      for (const c of row) {
        const p = place(c, cx, rowTop + DROP);
        tops.push(cx + CARD_WIDTH / 2);
        cx += p.width + GAP_X;
        rowHeight = Math.max(rowHeight, p.height);
      }
      edges.push({ from: t.row.pointer, to: "", points: [{ x: spineX, y: rowTop }, { x: tops[tops.length - 1], y: rowTop }] });
      row.forEach((c, k) => edges.push({ from: t.row.pointer, to: c.row.pointer, points: [{ x: tops[k], y: rowTop }, { x: tops[k], y: rowTop + DROP }] }));
      spineEnd = rowTop;
      width = Math.max(width, cx - GAP_X - x);
      bottom = rowTop + DROP + rowHeight;
      rowTop = bottom + GAP_Y;
    }
    if (t.kind !== "or") {
      // Steps one under another; a long sequence goes on in a further column to the right.
      const top = y + h + GAP_Y;
      let colX = x;
      for (let i = 0; i < t.children.length; i += SEQ_ROWS) {
        const col = t.children.slice(i, i + SEQ_ROWS);
        const sx = colX + 12;
        if (i > 0) edges.push({ from: t.row.pointer, to: "", points: [{ x: spineX, y: top - GAP_Y / 2 }, { x: sx, y: top - GAP_Y / 2 }] });
        let cy = top;
        let colWidth = 0;
        let end = top;
        for (const c of col) {
          const p = place(c, colX + INDENT, cy);
          const tick = cy + PAD_Y + LINE_HEIGHT / 2;
          edges.push({ from: t.row.pointer, to: c.row.pointer, points: [{ x: sx, y: tick }, { x: colX + INDENT, y: tick }] });
          end = tick;
          colWidth = Math.max(colWidth, INDENT + p.width);
          cy += p.height + GAP_Y;
        }
        edges.push({ from: t.row.pointer, to: "", points: [{ x: sx, y: i > 0 ? top - GAP_Y / 2 : y + h }, { x: sx, y: end }] });
        bottom = Math.max(bottom, cy - GAP_Y);
        width = Math.max(width, colX + colWidth - x);
        colX += colWidth + GAP_X;
      }
      return { width, height: bottom - y };
    }
    edges.push({ from: t.row.pointer, to: "", points: [{ x: spineX, y: y + h }, { x: spineX, y: spineEnd }] });
    return { width, height: bottom - y };
  };

  let y = MARGIN;
  let width = 0;
  for (const r of roots) {
    const p = place(r, MARGIN, y);
    y += p.height + GAP_Y * 2;
    width = Math.max(width, p.width);
  }
  return { nodes, edges, width: width + MARGIN * 2, height: Math.max(y - GAP_Y * 2 + MARGIN, MARGIN * 2), omitted };
}

export interface Viewport {
  width: number;
  height: number;
}

/** The scale at which the whole graph fits the viewport (never above 1). */
export function fitScale(g: Pick<PolicyGraph, "width" | "height">, view: Viewport): number {
  if (g.width <= 0 || g.height <= 0) return 1;
  return Math.min(1, view.width / g.width, view.height / g.height);
}

/** Below this scale a 12 px label is too small to read. */
export const MIN_READABLE_SCALE = 0.8;

/**
 * What to collapse so that the picture reads at fit-to-screen: the deepest statements first
 * (the biggest of a depth first), until the whole picture fits `view` at `minScale` or more,
 * and the fork/sequence layout (options per row) that fits best. The root stays open.
 */
export function fitCollapse(doc: Json, view: Viewport, minScale = MIN_READABLE_SCALE): { collapsed: Set<string>; columns: number } {
  const { roots, omitted } = trees(doc);
  const candidates: Tree[] = [];
  const walk = (t: Tree) => {
    if (t.children.length > 0 && t.row.depth > 0) candidates.push(t);
    t.children.forEach(walk);
  };
  roots.forEach(walk);
  candidates.sort((a, b) => b.row.depth - a.row.depth || b.size - a.size || (a.row.pointer < b.row.pointer ? -1 : 1));
  const collapsed = new Set<string>();
  const best = () => {
    // On a tie (a small picture fits at 100 % either way) the wider rows win: options side by side.
    let top = { columns: 6, scale: 0 };
    for (const columns of [6, 5, 4, 3, 2]) {
      const s = fitScale(layoutTrees(roots, omitted, { collapsed, columns }), view);
      if (s > top.scale + 1e-9) top = { columns, scale: s };
    }
    return top;
  };
  let now = best();
  for (const t of candidates) {
    if (now.scale >= minScale) break;
    // Collapsing a statement inside one already collapsed changes nothing on screen.
    if ([...collapsed].some((c) => t.row.pointer.startsWith(c + "/"))) continue;
    collapsed.add(t.row.pointer);
    now = best();
  }
  // Inner collapses under an outer one are kept: expanding the outer shows its first level only.
  return { collapsed, columns: now.columns };
}

/** True when `id` is on the path, or hides (collapsed) a statement that is. */
export function onPath(node: Pick<GraphNode, "id" | "collapsed">, path: ReadonlySet<string>): boolean {
  if (path.has(node.id)) return true;
  if (!node.collapsed) return false;
  const prefix = node.id + "/";
  for (const p of path) if (p.startsWith(prefix)) return true;
  return false;
}
