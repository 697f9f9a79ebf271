/** What a DMPL statement is (semantics §3) and the outline of a document's statements. */
import type { Json, JsonObject } from "../api/types";
import { isAsk, readHandler } from "./ask";
import { childPointer, getAt } from "./pointer";

export const EFFECTS = ["@act", "@set", "@def", "@run", "@use", "@pop", "@hop", "@do", "@fork"] as const;
export type Effect = (typeof EFFECTS)[number];

export function isObject(v: Json | undefined): v is JsonObject {
  return v !== null && typeof v === "object" && !Array.isArray(v);
}

/** The effect key of a statement, or null when it has none (or is not an object). */
export function effectOf(stmt: Json | undefined): Effect | null {
  if (!isObject(stmt)) return null;
  for (const e of EFFECTS) if (e in stmt) return e;
  return null;
}

/** True when the value is a policy document rather than a bare statement (§1.1). */
export function isPolicyDocument(doc: Json): doc is JsonObject {
  return isObject(doc) && ("dmpl" in doc || "main" in doc);
}

/** Pointers of the lists of child statements a statement holds (its @do/@fork items; @def body). */
export function childLists(stmt: Json | undefined, pointer: string): { list: string | null; items: string[] } {
  const effect = effectOf(stmt);
  if (!isObject(stmt)) return { list: null, items: [] };
  if (effect === "@do" || effect === "@fork") {
    const list = childPointer(pointer, effect);
    const arr = stmt[effect];
    return { list, items: Array.isArray(arr) ? arr.map((_, i) => childPointer(list, i)) : [] };
  }
  if (effect === "@def" && isObject(stmt.val)) {
    return { list: null, items: [childPointer(pointer, "val")] };
  }
  return { list: null, items: [] };
}

export interface Root {
  /** "main" or the component name. */
  label: string;
  pointer: string;
}

/** The statement roots of a document: main, then each component. A bare statement is its own root. */
export function rootsOf(doc: Json): Root[] {
  if (!isPolicyDocument(doc)) return [{ label: "main", pointer: "" }];
  const roots: Root[] = [];
  if ("main" in doc) roots.push({ label: "main", pointer: "/main" });
  if (isObject(doc.components)) {
    for (const name of Object.keys(doc.components)) {
      roots.push({ label: name, pointer: childPointer("/components", name) });
    }
  }
  return roots;
}

export interface OutlineRow {
  pointer: string;
  depth: number;
  root: string;
  /** Pointer of the list holding this statement, when it is an item of a @do/@fork. */
  parentList: string | null;
  index: number;
  effect: Effect | null;
  hasChildren: boolean;
  /** A branch of a fork (shown as "option"). */
  inFork: boolean;
  /** A building block shown as one row: an Ask-for block, or its "change at any time" branch. */
  block?: "ask" | "handler";
}

/** The building block a statement is (shown as one row, its statements hidden), if any. */
export function blockOf(stmt: Json | undefined, effect: Effect | null): "ask" | "handler" | undefined {
  if (effect === "@do" && isAsk(stmt)) return "ask";
  if (effect === "@fork" && readHandler(stmt) !== null) return "handler";
  return undefined;
}

/** The document's statements in reading order, skipping the children of collapsed statements. */
export function outlineRows(doc: Json, collapsed: ReadonlySet<string> = new Set()): OutlineRow[] {
  const rows: OutlineRow[] = [];
  // Walks the values directly (no pointer look-ups): this runs on every edit of a large policy.
  const visit = (stmt: Json | undefined, pointer: string, depth: number, root: string, parentList: string | null, index: number, inFork: boolean): void => {
    const effect = effectOf(stmt);
    let list: string | null = null;
    let items: Json[] = [];
    let body = false;
    const block = blockOf(stmt, effect);
    if (block) {
      rows.push({ pointer, depth, root, parentList, index, effect, hasChildren: false, inFork, block });
      return;
    }
    if (effect === "@do" || effect === "@fork") {
      const arr = (stmt as JsonObject)[effect];
      if (Array.isArray(arr)) {
        list = pointer + "/" + effect;
        items = arr;
      }
    } else if (effect === "@def" && isObject((stmt as JsonObject).val)) {
      body = true;
    }
    const hasChildren = items.length > 0 || body;
    rows.push({ pointer, depth, root, parentList, index, effect, hasChildren, inFork });
    if (!hasChildren || collapsed.has(pointer)) return;
    if (body) visit((stmt as JsonObject).val, pointer + "/val", depth + 1, root, null, 0, false);
    const forkChildren = effect === "@fork";
    for (let i = 0; i < items.length; i++) visit(items[i], list + "/" + i, depth + 1, root, list, i, forkChildren);
  };
  for (const r of rootsOf(doc)) visit(getAt(doc, r.pointer), r.pointer, 0, r.label, null, 0, false);
  return rows;
}

/** The child statements a statement's outline rows come from (its @do/@fork items, or a @def body). */
function outlineChildren(stmt: Json | undefined): { effect: Effect | null; items: Json[] | null; body: Json | undefined } {
  const effect = effectOf(stmt);
  if (blockOf(stmt, effect)) return { effect: null, items: null, body: undefined };
  if (effect === "@do" || effect === "@fork") {
    const arr = (stmt as JsonObject)[effect];
    return { effect, items: Array.isArray(arr) ? arr : null, body: undefined };
  }
  if (effect === "@def" && isObject((stmt as JsonObject).val)) return { effect, items: null, body: (stmt as JsonObject).val };
  return { effect, items: null, body: undefined };
}

/** True when two statements give the same outline rows; shared subtrees are not walked. */
function sameShape(a: Json | undefined, b: Json | undefined): boolean {
  if (a === b) return true;
  const x = outlineChildren(a);
  const y = outlineChildren(b);
  if (x.effect !== y.effect) return false;
  if ((x.body === undefined) !== (y.body === undefined)) return false;
  if (x.body !== undefined && !sameShape(x.body, y.body)) return false;
  if (x.items === null || y.items === null) return x.items === y.items;
  if (x.items.length !== y.items.length) return false;
  if (x.items === y.items) return true;
  for (let i = 0; i < x.items.length; i++) if (x.items[i] !== y.items[i] && !sameShape(x.items[i], y.items[i])) return false;
  return true;
}

/**
 * The outline rows of `doc`, reusing `prev.rows` (the same array) when the edit since `prev.doc`
 * left the outline's shape alone, as typing in a form field does. Snapshots share unchanged
 * subtrees, so the check walks only the edited path, not a 1 MB policy.
 */
export function outlineRowsSince(prev: { doc: Json; rows: OutlineRow[] } | null, doc: Json): OutlineRow[] {
  if (prev === null) return outlineRows(doc);
  if (prev.doc === doc) return prev.rows;
  const a = rootsOf(prev.doc);
  const b = rootsOf(doc);
  const same = a.length === b.length && a.every((r, i) => r.pointer === b[i].pointer && sameShape(getAt(prev.doc, r.pointer), getAt(doc, r.pointer)));
  return same ? prev.rows : outlineRows(doc);
}

/** The rows left when the children of `collapsed` statements are hidden (children follow their parent). */
export function hideCollapsed(rows: OutlineRow[], collapsed: ReadonlySet<string>): OutlineRow[] {
  if (collapsed.size === 0) return rows;
  const out: OutlineRow[] = [];
  let hiding: string | null = null;
  for (const r of rows) {
    if (hiding !== null && r.pointer.startsWith(hiding)) continue;
    hiding = null;
    out.push(r);
    if (r.hasChildren && collapsed.has(r.pointer)) hiding = r.pointer + "/";
  }
  return out;
}

/** Starting statements for each kind, as a writer adds them. */
export function newStatement(effect: Effect): JsonObject {
  switch (effect) {
    case "@act":
      return { "@act": "`Hello!`" };
    case "@set":
      return { "@set": "`name`", val: "`value`" };
    case "@def":
      return { "@def": ["", "`double`", "`x`"], val: { "@pop": ["*", 2, "x"] } };
    case "@run":
      return { "@run": "`Component`" };
    case "@use":
      return { "@use": "`Component`" };
    case "@pop":
      return { "@pop": null };
    case "@hop":
      return { "@hop": 1 };
    case "@do":
      return { "@do": [{ "@act": "`Hello!`" }] };
    case "@fork":
      return { "@fork": [{ if: ["input", "`yes`"], "@act": "`Great.`" }] };
  }
}

/** A bare statement's plain words label for the kind picker. */
export const EFFECT_LABELS: Record<Effect, string> = {
  "@act": "Say something",
  "@set": "Remember a value",
  "@def": "Define an operator",
  "@run": "Run a component",
  "@use": "Use a component's definitions",
  "@pop": "Finish / return a value",
  "@hop": "Go back to an enclosing step",
  "@do": "Do steps in order",
  "@fork": "Choose one of several options",
};
