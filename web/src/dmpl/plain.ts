/**
 * Plain values and conditions built in words, as a writer chooses them in the step form, and
 * their DMPL. Every reader (`readValue`, `readCondition`) gives back a model only when compiling
 * it yields exactly the same JSON, so the form never shows something it would change on save.
 */
import type { Json } from "../api/types";
import { compileTemplate, templateOf } from "./template";
import { isLiteral, literalText, toLiteral } from "./words";

export type PlainValue =
  | { kind: "text"; text: string }
  | { kind: "variable"; name: string }
  | { kind: "number"; n: number }
  | { kind: "yesno"; yes: boolean }
  | { kind: "words" }
  | { kind: "intent" }
  | { kind: "nothing" };

export type Compiled = { ok: true; value: Json } | { ok: false; message: string };

const NAME = /^[A-Za-z_]\w*(?:[.-][A-Za-z_]\w*)*$/;
const WORDS: Json = ["get", "`text`", "_input"];
const INTENT: Json = ["get", "`intent`", "_input"];
const same = (a: Json | undefined, b: Json | undefined) => JSON.stringify(a) === JSON.stringify(b);

export function compileValue(v: PlainValue): Compiled {
  switch (v.kind) {
    case "text": {
      const r = compileTemplate(v.text);
      return r.ok ? { ok: true, value: r.value } : { ok: false, message: r.message };
    }
    case "variable":
      return NAME.test(v.name) ? { ok: true, value: v.name } : { ok: false, message: v.name.trim() === "" ? "Choose a variable." : `“${v.name}” is not a variable name: use letters, digits and _ (no spaces).` };
    case "number":
      return Number.isFinite(v.n) ? { ok: true, value: v.n } : { ok: false, message: "Write a number." };
    case "yesno":
      return { ok: true, value: v.yes };
    case "words":
      return { ok: true, value: WORDS };
    case "intent":
      return { ok: true, value: INTENT };
    case "nothing":
      return { ok: true, value: null };
  }
}

/** The plain value a DMPL expression is, or null when it is an expression beyond the plain forms. */
export function readValue(e: Json | undefined): PlainValue | null {
  if (e === undefined) return null;
  let v: PlainValue | null = null;
  if (e === null) v = { kind: "nothing" };
  else if (typeof e === "boolean") v = { kind: "yesno", yes: e };
  else if (typeof e === "number") v = { kind: "number", n: e };
  else if (typeof e === "string" && !isLiteral(e) && NAME.test(e)) v = { kind: "variable", name: e };
  else if (same(e, WORDS)) v = { kind: "words" };
  else if (same(e, INTENT)) v = { kind: "intent" };
  else {
    const t = templateOf(e);
    if (t !== null) v = { kind: "text", text: t };
  }
  if (v === null) return null;
  const back = compileValue(v);
  return back.ok && same(back.value, e) ? v : null;
}

export const COMPARISONS = [
  ["==", "is"],
  ["!=", "is not"],
  [">", "is more than"],
  [">=", "is at least"],
  ["<", "is less than"],
  ["<=", "is at most"],
] as const;
export type Comparison = (typeof COMPARISONS)[number][0];

export type Clause = { not: boolean } & (
  | { kind: "says"; intent: string }
  | { kind: "exact"; words: string }
  | { kind: "answered" }
  | { kind: "known"; name: string; known: boolean }
  | { kind: "compare"; name: string; op: Comparison; value: PlainValue }
);
export interface Condition {
  join: "&&" | "||";
  clauses: Clause[];
}

function compileClause(c: Clause): Compiled {
  let out: Json;
  switch (c.kind) {
    case "says":
      if (c.intent.trim() === "") return { ok: false, message: "Choose an intent, or write the words the user says." };
      out = ["input", toLiteral(c.intent)];
      break;
    case "exact":
      if (c.words.trim() === "") return { ok: false, message: "Write the exact words." };
      out = ["&&", ["input"], ["==", WORDS, toLiteral(c.words)]];
      break;
    case "answered":
      out = ["input"];
      break;
    case "known":
      if (!NAME.test(c.name)) return { ok: false, message: "Choose a variable." };
      out = [c.known ? "!=" : "==", c.name, null];
      break;
    case "compare": {
      if (!NAME.test(c.name)) return { ok: false, message: "Choose a variable." };
      const v = compileValue(c.value);
      if (!v.ok) return v;
      out = [c.op, c.name, v.value];
      break;
    }
  }
  return { ok: true, value: c.not ? ["!", out] : out };
}

export function compileCondition(c: Condition): Compiled {
  if (c.clauses.length === 0) return { ok: false, message: "Add a condition." };
  const parts: Json[] = [];
  for (const cl of c.clauses) {
    const r = compileClause(cl);
    if (!r.ok) return r;
    parts.push(r.value);
  }
  return { ok: true, value: parts.length === 1 ? parts[0] : [c.join, ...parts] };
}

function readClause(e: Json): Clause | null {
  let not = false;
  if (Array.isArray(e) && e[0] === "!" && e.length === 2) {
    not = true;
    e = e[1];
  }
  if (!Array.isArray(e)) return null;
  const [op, a, b] = e;
  if (op === "input" && e.length === 1) return { not, kind: "answered" };
  if (op === "input" && e.length === 2 && isLiteral(a)) return { not, kind: "says", intent: literalText(a) };
  if (op === "&&" && e.length === 3 && same(a, ["input"]) && Array.isArray(b) && b[0] === "==" && same(b[1], WORDS) && isLiteral(b[2])) {
    return { not, kind: "exact", words: literalText(b[2] as string) };
  }
  if ((op === "==" || op === "!=") && e.length === 3 && typeof a === "string" && NAME.test(a) && b === null) {
    return { not, kind: "known", name: a, known: op === "!=" };
  }
  const cmp = COMPARISONS.find(([o]) => o === op);
  if (cmp && e.length === 3 && typeof a === "string" && NAME.test(a)) {
    const value = readValue(b);
    if (value) return { not, kind: "compare", name: a, op: cmp[0], value };
  }
  return null;
}

/** A condition in words, or null when it is beyond what the builder shows (then: the syntax). */
export function readCondition(e: Json | undefined): Condition | null {
  if (e === undefined) return null;
  let c: Condition | null = null;
  const one = readClause(e);
  if (one) c = { join: "&&", clauses: [one] };
  else if (Array.isArray(e) && (e[0] === "&&" || e[0] === "||") && e.length >= 3) {
    const clauses = e.slice(1).map(readClause);
    if (clauses.every((x): x is Clause => x !== null)) c = { join: e[0], clauses };
  }
  if (c === null) return null;
  const back = compileCondition(c);
  return back.ok && same(back.value, e) ? c : null;
}
