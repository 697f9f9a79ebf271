/** A statement-level, side-by-side diff between two versions of a document. */
import type { Json } from "../api/types";
import { childPointer, getAt } from "./pointer";
import { effectOf, isObject, isPolicyDocument, outlineRows } from "./statements";

export interface DiffEntry {
  /** Where it lives in its own version. */
  pointer: string;
  depth: number;
  /** The section: "main", a component name, "fluents", "utility", "intents" or "settings". */
  section: string;
  /** The entry without its child statements, as compact JSON: what "changed" means. */
  own: string;
  value: Json;
}

export type DiffKind = "same" | "changed" | "added" | "removed";
export interface DiffRow {
  kind: DiffKind;
  left?: DiffEntry;
  right?: DiffEntry;
}

function ownOf(stmt: Json | undefined): Json {
  if (!isObject(stmt)) return stmt ?? null;
  const effect = effectOf(stmt);
  if (effect === "@do" || effect === "@fork") {
    const items = stmt[effect];
    return { ...stmt, [effect]: Array.isArray(items) ? "…" : items };
  }
  return stmt;
}

/** Every statement and setting of a document in reading order. */
export function diffEntries(doc: Json): DiffEntry[] {
  const out: DiffEntry[] = [];
  if (isPolicyDocument(doc)) {
    for (const key of ["name", "description", "nlu"]) {
      if (key in doc) out.push({ pointer: `/${key}`, depth: 0, section: "settings", own: JSON.stringify([key, doc[key]]), value: doc[key] });
    }
    for (const key of ["fluents", "intents"] as const) {
      const obj = doc[key];
      if (isObject(obj)) {
        for (const [name, v] of Object.entries(obj)) {
          out.push({ pointer: childPointer(`/${key}`, name), depth: 0, section: key, own: JSON.stringify([name, v]), value: v });
        }
      }
    }
    if (Array.isArray(doc.utility)) {
      doc.utility.forEach((rule, i) =>
        out.push({ pointer: `/utility/${i}`, depth: 0, section: "utility", own: JSON.stringify(rule), value: rule }),
      );
    }
  }
  for (const row of outlineRows(doc)) {
    const stmt = getAt(doc, row.pointer);
    const own = ownOf(stmt);
    out.push({ pointer: row.pointer, depth: row.depth, section: row.root, own: row.root + "\u0000" + JSON.stringify(own), value: own });
  }
  return out;
}

const LCS_CELLS = 4_000_000;

/** Indices of the longest common subsequence of two key lists (pairs [i, j]). */
function lcs(a: string[], b: string[]): [number, number][] {
  const n = a.length;
  const m = b.length;
  if (n * m > LCS_CELLS) {
    // Too large to align exactly: pair equal entries greedily in order.
    const pairs: [number, number][] = [];
    let j = 0;
    for (let i = 0; i < n && j < m; i++) {
      if (a[i] === b[j]) pairs.push([i, j++]);
    }
    return pairs;
  }
  const table = new Uint32Array((n + 1) * (m + 1));
  const at = (i: number, j: number): number => i * (m + 1) + j;
  for (let i = n - 1; i >= 0; i--) {
    for (let j = m - 1; j >= 0; j--) {
      table[at(i, j)] = a[i] === b[j] ? table[at(i + 1, j + 1)] + 1 : Math.max(table[at(i + 1, j)], table[at(i, j + 1)]);
    }
  }
  const pairs: [number, number][] = [];
  let i = 0;
  let j = 0;
  while (i < n && j < m) {
    if (a[i] === b[j]) {
      pairs.push([i++, j++]);
    } else if (table[at(i + 1, j)] >= table[at(i, j + 1)]) i++;
    else j++;
  }
  return pairs;
}

/** Pair up a run of removed and added entries: same section and position become "changed". */
function gapRows(left: DiffEntry[], right: DiffEntry[]): DiffRow[] {
  const rows: DiffRow[] = [];
  let i = 0;
  let j = 0;
  while (i < left.length || j < right.length) {
    const l = left[i];
    const r = right[j];
    if (l && r && l.section === r.section) {
      rows.push({ kind: "changed", left: l, right: r });
      i++;
      j++;
    } else if (l && (!r || left.length - i >= right.length - j)) {
      rows.push({ kind: "removed", left: l });
      i++;
    } else {
      rows.push({ kind: "added", right: r });
      j++;
    }
  }
  return rows;
}

export function diffDocuments(before: Json, after: Json): DiffRow[] {
  const a = diffEntries(before);
  const b = diffEntries(after);
  const pairs = lcs(a.map((e) => e.own), b.map((e) => e.own));
  const rows: DiffRow[] = [];
  let i = 0;
  let j = 0;
  for (const [pi, pj] of [...pairs, [a.length, b.length] as [number, number]]) {
    rows.push(...gapRows(a.slice(i, pi), b.slice(j, pj)));
    if (pi < a.length && pj < b.length) rows.push({ kind: "same", left: a[pi], right: b[pj] });
    i = pi + 1;
    j = pj + 1;
  }
  return rows;
}

export function diffSummary(rows: DiffRow[]): Record<DiffKind, number> {
  const counts: Record<DiffKind, number> = { same: 0, changed: 0, added: 0, removed: 0 };
  for (const r of rows) counts[r.kind]++;
  return counts;
}
