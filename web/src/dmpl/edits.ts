/** Structural edits a writer makes in the outline; each returns a new document and the pointer to select. */
import type { Json, JsonObject } from "../api/types";
import { childPointer, getAt, insertAt, isWithin, lastToken, parentPointer, removeAt, setAt } from "./pointer";
import { effectOf, isObject, type Effect } from "./statements";

export interface EditResult {
  doc: Json;
  select: string;
}

/** The list holding the statement at `pointer` and its index there, or null for roots and bodies. */
export function listPosition(doc: Json, pointer: string): { list: string; index: number } | null {
  const list = parentPointer(pointer);
  const holder = getAt(doc, list);
  const index = Number(lastToken(pointer));
  if (!Array.isArray(holder) || !Number.isInteger(index)) return null;
  const owner = getAt(doc, parentPointer(list));
  const key = lastToken(list);
  if ((key !== "@do" && key !== "@fork") || effectOf(owner) !== key) return null;
  return { list, index };
}

export function insertAfter(doc: Json, pointer: string, stmt: Json): EditResult {
  const pos = listPosition(doc, pointer);
  if (!pos) return insertInside(doc, pointer, stmt, 0);
  return { doc: insertAt(doc, pos.list, pos.index + 1, stmt), select: childPointer(pos.list, pos.index + 1) };
}

/** Add `stmt` as child number `index` of a @do/@fork (wrapping a plain statement in a @do). */
export function insertInside(doc: Json, pointer: string, stmt: Json, index = Infinity): EditResult {
  const target = getAt(doc, pointer);
  const effect = effectOf(target);
  if (effect === "@do" || effect === "@fork") {
    const list = childPointer(pointer, effect);
    const len = (getAt(doc, list) as Json[]).length;
    const at = Math.min(index, len);
    return { doc: insertAt(doc, list, at, stmt), select: childPointer(list, at) };
  }
  // A root that is a single statement becomes a sequence of it and the new one.
  const wrapped = { "@do": [target ?? null, stmt] };
  return { doc: setAt(doc, pointer, wrapped), select: childPointer(childPointer(pointer, "@do"), 1) };
}

export function canRemove(doc: Json, pointer: string): boolean {
  return listPosition(doc, pointer) !== null || parentPointer(pointer) === "/components";
}

export function remove(doc: Json, pointer: string): EditResult {
  const pos = listPosition(doc, pointer);
  if (pos) {
    const next = removeAt(doc, pointer);
    const len = (getAt(next, pos.list) as Json[]).length;
    const select = len === 0 ? parentPointer(pos.list) : childPointer(pos.list, Math.min(pos.index, len - 1));
    return { doc: next, select };
  }
  if (parentPointer(pointer) === "/components") return { doc: removeAt(doc, pointer), select: "/main" };
  throw new Error("This step cannot be deleted (it is the start of the policy).");
}

export function duplicate(doc: Json, pointer: string): EditResult {
  const stmt = getAt(doc, pointer);
  if (stmt === undefined) throw new Error(`Nothing at ${pointer}`);
  const copy = structuredClone(stmt);
  if (copy !== null && typeof copy === "object" && !Array.isArray(copy) && typeof copy.id === "string") {
    copy.id = `${copy.id}-copy`;
  }
  return insertAfter(doc, pointer, copy);
}

/** Move a statement one place up (-1) or down (+1) within its list. */
export function moveBy(doc: Json, pointer: string, delta: -1 | 1): EditResult | null {
  const pos = listPosition(doc, pointer);
  if (!pos) return null;
  const len = (getAt(doc, pos.list) as Json[]).length;
  const to = pos.index + delta;
  if (to < 0 || to >= len) return null;
  const stmt = getAt(doc, pointer) as Json;
  const without = removeAt(doc, pointer);
  return { doc: insertAt(without, pos.list, to, stmt), select: childPointer(pos.list, to) };
}

/** Move a statement to just before `target` (any list), as drag-and-drop does. */
export function moveBefore(doc: Json, pointer: string, target: string): EditResult | null {
  if (isWithin(target, pointer)) return null;
  const from = listPosition(doc, pointer);
  const to = listPosition(doc, target);
  if (!from || !to) return null;
  const stmt = getAt(doc, pointer) as Json;
  let index = to.index;
  // Removing an earlier sibling shifts the target one place up; so does removing an earlier
  // sibling of one of the target's ancestors, which renames the target's pointer.
  let targetList = to.list;
  const removedFromPrefix = from.list + "/";
  if (from.list === to.list && from.index < to.index) index -= 1;
  else if (targetList.startsWith(removedFromPrefix)) {
    const rest = targetList.slice(removedFromPrefix.length);
    const [first, ...tail] = rest.split("/");
    const i = Number(first);
    if (i > from.index) targetList = [from.list, String(i - 1), ...tail].join("/");
  }
  const without = removeAt(doc, pointer);
  return { doc: insertAt(without, targetList, index, stmt), select: childPointer(targetList, index) };
}

/** A kind a writer can give a step: a DMPL effect, or the Ask-for block. */
export type Kind = Effect | "ask";

const FLAG_KEYS = ["if", "await", "once", "id", "note"];

/** The statements a step holds (its @do/@fork items, or a @def body). */
function heldStatements(stmt: JsonObject): Json[] {
  const e = effectOf(stmt);
  if ((e === "@do" || e === "@fork") && Array.isArray(stmt[e])) return stmt[e] as Json[];
  if (e === "@def" && isObject(stmt.val)) return [stmt.val];
  return [];
}

/**
 * Give the step at `pointer` another kind without losing anything: a sequence and a choice swap
 * their list; a step that cannot hold steps puts the ones it held right after itself (or, at the
 * root, in a sequence with it); a plain step that becomes a sequence or a choice is its first
 * item. `moved` says what happened, for the writer.
 */
export function changeKind(doc: Json, pointer: string, kind: Kind, fresh: JsonObject): EditResult & { moved: string | null } {
  const raw = getAt(doc, pointer);
  const stmt: JsonObject = isObject(raw) ? raw : {};
  const held = heldStatements(stmt);
  const flags: JsonObject = {};
  for (const k of FLAG_KEYS) if (k in stmt) flags[k] = stmt[k];
  const container = kind === "@do" || kind === "@fork";
  const effect = effectOf(stmt);
  let next: JsonObject;
  let moved: string | null = null;
  if (kind === "ask") {
    // The block has its own condition: the step's own flags go on a sequence around it.
    const { note, id, ...guards } = flags;
    next = { ...fresh, ...(note !== undefined ? { note } : {}), ...(id !== undefined ? { id } : {}) };
    if (Object.keys(guards).length > 0) next = { ...guards, "@do": [next] };
  } else {
    next = { ...flags };
    for (const [k, v] of Object.entries(fresh)) if (!FLAG_KEYS.includes(k)) next[k] = v;
  }
  let after: Json[] = [];
  if (container && held.length > 0) next[kind] = held;
  else if (container && effect !== null && effect !== "@do" && effect !== "@fork") {
    const inner: JsonObject = {};
    for (const [k, v] of Object.entries(stmt)) if (!FLAG_KEYS.includes(k)) inner[k] = v;
    if (effect !== "@def") {
      next[kind] = [inner];
      moved = "The step is now the first one inside.";
    }
  }
  if (!container && held.length > 0) after = held;
  if (after.length === 0) return { doc: setAt(doc, pointer, next), select: pointer, moved };
  const n = after.length;
  const what = `${n} step${n === 1 ? "" : "s"} that ${n === 1 ? "was" : "were"} inside`;
  const pos = listPosition(doc, pointer);
  if (pos) {
    let d = setAt(doc, pointer, next);
    after.forEach((s, i) => (d = insertAt(d, pos.list, pos.index + 1 + i, s)));
    return { doc: d, select: pointer, moved: `The ${what} now follow${n === 1 ? "s" : ""} it.` };
  }
  const wrapped: JsonObject = { "@do": [next, ...after] };
  return { doc: setAt(doc, pointer, wrapped), select: childPointer(childPointer(pointer, "@do"), 0), moved: `The ${what} now follow${n === 1 ? "s" : ""} it in a sequence.` };
}
