/**
 * The "Ask for" block: one building block for filling a variable from the user's answer. It is
 * plain DMPL (no new construct), read back as one block while the statements keep its shape:
 *
 *   { "if": ["==", "size", null], "@do": [                     ask while the size is not known
 *       { "@act": <question> },
 *       { "@set": "`size_tries`", "val": 0 },                   only with a limit on failures
 *       { "await": ["input"], "@fork": [                        wait for the answer, then
 *           { "if": ["input", "`size_small`"], "@set": "`size`", "val": "`small`" },   per value
 *           { "@do": [{ "@act": <re-prompt> }, { "@hop": 2 }] }                       not understood:
 *       ]}                                                      say so and wait again (@hop 2 = the fork)
 *   ]}
 *
 * Each value is an intent of the document whose examples are the value and its synonyms, so the
 * NLU understands "a large one please". "The user may change this at any time" is a branch before
 * the conversation in the root fork (`main` becomes `{"@fork": [handler, conversation]}`):
 * `{"if": ["&&", ["!=", "size", null], ["input", "`size_large`"]], "@fork": [<the values>]}`.
 * Re-planning (§5.4) lets an eligible branch listed before the recorded one preempt it, so a later
 * "actually large", at any question, re-fills the size; the pass then ends and the next one
 * continues with the first question whose variable is still unknown.
 */
import type { Json, JsonObject } from "../api/types";
import { setAt } from "./pointer";
import { isObject } from "./statements";
import { compileTemplate, templateOf } from "./template";
import { isLiteral, literalText, toLiteral } from "./words";

export type AnswerKind = "values" | "text" | "intent";

export interface AskValue {
  value: string;
  /** The intent of the document that stands for this value. */
  intent: string;
  /** Other ways of saying it (the intent's examples besides the value itself). */
  synonyms: string[];
}

export interface Ask {
  variable: string;
  question: string;
  answer: AnswerKind;
  values: AskValue[];
  reprompt: string;
  /** Not-understood answers before giving up; 0 asks again without a limit. */
  tries: number;
  giveUp: "finish" | "value";
  giveUpSay: string;
  giveUpValue: string;
  /** Said after an answer is understood (a template); "" says nothing. */
  confirm: string;
  anytime: boolean;
  note?: string;
  id?: string;
}

const NAME = /^[A-Za-z_]\w*(?:[.-][A-Za-z_]\w*)*$/;
const WORDS: Json = ["get", "`text`", "_input"];
const INTENT: Json = ["get", "`intent`", "_input"];
const same = (a: Json | undefined, b: Json | undefined) => JSON.stringify(a) === JSON.stringify(b);
const norm = (s: string) => s.trim().replace(/\s+/g, " ").toLowerCase();

export const YES_NO: AskValue[] = [
  { value: "yes", intent: "yes", synonyms: ["yes please", "sure", "yeah", "ok"] },
  { value: "no", intent: "no", synonyms: ["no thanks", "nope", "not really"] },
];

export function newAsk(variable = "answer"): Ask {
  return {
    variable, question: "What would you like?", answer: "text", values: [], reprompt: "Sorry, I didn't get that.",
    tries: 0, giveUp: "finish", giveUpSay: "Sorry, let's stop here.", giveUpValue: "", confirm: "", anytime: false,
  };
}

/** An intent name for a value: `size_small`, `size_extra_large`. */
export function intentFor(variable: string, value: string): string {
  const slug = norm(value).replace(/[^\p{L}\p{N}]+/gu, "_").replace(/^_+|_+$/g, "");
  return `${variable}_${slug || "value"}`;
}

export type AskErrors = Partial<Record<"variable" | "question" | "reprompt" | "confirm" | "giveUpSay" | "values" | "tries", string>>;

function template(text: string, field: keyof AskErrors, errors: AskErrors): Json {
  const r = compileTemplate(text);
  if (r.ok) return r.value;
  errors[field] = r.message;
  return toLiteral(text);
}

/** What is wrong with a block, by field (empty when it compiles). */
export function askErrors(a: Ask): AskErrors {
  const errors: AskErrors = {};
  compileParts(a, errors);
  return errors;
}

function compileParts(a: Ask, errors: AskErrors) {
  if (!NAME.test(a.variable)) errors.variable = a.variable.trim() === "" ? "Name the variable the answer fills." : `“${a.variable}” is not a variable name: use letters, digits and _ (no spaces).`;
  if (a.question.trim() === "") errors.question = "Write the question.";
  const question = template(a.question, "question", errors);
  const confirm = a.confirm === "" ? null : template(a.confirm, "confirm", errors);
  const reprompt = template(a.reprompt, "reprompt", errors);
  const giveUpSay = a.giveUpSay === "" ? null : template(a.giveUpSay, "giveUpSay", errors);
  if (a.answer === "values" && a.values.length === 0) errors.values = "Add the answers that count (at least one).";
  if (a.answer === "values" && a.values.some((v) => v.value.trim() === "")) errors.values = "Every answer needs a value.";
  if (!Number.isInteger(a.tries) || a.tries < 0) errors.tries = "Write how many times (0: keep asking).";
  return { question, confirm, reprompt, giveUpSay };
}

function understood(a: Ask, confirm: Json | null, cond: Json | undefined, val: Json): JsonObject {
  const set: JsonObject = { "@set": toLiteral(a.variable), val };
  const body: JsonObject = confirm === null ? set : { "@do": [set, { "@act": confirm }] };
  return cond === undefined ? body : { if: cond, ...body };
}

function answerBranches(a: Ask, confirm: Json | null): JsonObject[] {
  if (a.answer === "text") return [understood(a, confirm, undefined, WORDS)];
  if (a.answer === "intent") return [understood(a, confirm, ["!=", INTENT, null], INTENT)];
  return a.values.map((v) => understood(a, confirm, ["input", toLiteral(v.intent)], toLiteral(v.value)));
}

/** The block's statement (the handler and the intents are separate: `applyAsk`). */
export function compileAsk(a: Ask): JsonObject {
  const p = compileParts(a, {});
  const tries = `${a.variable}_tries`;
  const branches = answerBranches(a, p.confirm);
  if (a.answer !== "text") {
    const again: JsonObject[] = [{ "@act": p.reprompt }, { "@hop": 2 }];
    if (a.tries === 0) branches.push({ "@do": again });
    else {
      branches.push({ if: ["<", tries, a.tries - 1], "@do": [{ "@set": toLiteral(tries), val: ["+", tries, 1] }, ...again] });
      const say: JsonObject[] = p.giveUpSay === null ? [] : [{ "@act": p.giveUpSay }];
      const then: JsonObject = a.giveUp === "finish" ? { "@pop": null } : { "@set": toLiteral(a.variable), val: toLiteral(a.giveUpValue) };
      branches.push({ "@do": [...say, then] });
    }
  }
  const steps: JsonObject[] = [{ "@act": p.question }];
  if (a.answer !== "text" && a.tries > 0) steps.push({ "@set": toLiteral(tries), val: 0 });
  steps.push({ await: ["input"], "@fork": branches });
  const out: JsonObject = { if: ["==", a.variable, null], "@do": steps };
  if (a.note !== undefined) out.note = a.note;
  if (a.id !== undefined) out.id = a.id;
  return out;
}

/** The branch of the root fork that re-fills the variable from a later input, or null. */
export function compileHandler(a: Ask): JsonObject | null {
  if (!a.anytime || a.answer !== "values" || a.values.length === 0) return null;
  const p = compileParts(a, {});
  const inputs: Json[] = a.values.map((v) => ["input", toLiteral(v.intent)]);
  const heard = inputs.length === 1 ? inputs[0] : ["||", ...inputs];
  return { if: ["&&", ["!=", a.variable, null], heard], "@fork": answerBranches(a, p.confirm) };
}

function textOf(e: Json | undefined): string | null {
  return templateOf(e);
}

/** A branch that fills the variable: its condition, value and confirmation. */
function readUnderstood(b: Json, variable: string): { cond: Json | undefined; val: Json; confirm: string } | null {
  if (!isObject(b)) return null;
  let set: Json | undefined = b;
  let confirm = "";
  if (Array.isArray(b["@do"])) {
    const list = b["@do"];
    if (list.length !== 2 || !isObject(list[1])) return null;
    const c = textOf(list[1]["@act"]);
    if (c === null) return null;
    confirm = c;
    set = list[0];
  }
  if (!isObject(set) || set["@set"] !== toLiteral(variable) || set.val === undefined) return null;
  return { cond: b.if, val: set.val, confirm };
}

/**
 * The block a statement is, or null when it does not have the block's exact shape. `intents`
 * supplies each value's synonyms, `doc` (optional) whether the root fork has its handler.
 */
export function readAsk(stmt: Json | undefined, intents: JsonObject = {}, doc?: Json): Ask | null {
  if (!isObject(stmt) || !Array.isArray(stmt.if) || stmt.if.length !== 3 || stmt.if[0] !== "==" || stmt.if[2] !== null) return null;
  const variable = stmt.if[1];
  const steps = stmt["@do"];
  if (typeof variable !== "string" || !NAME.test(variable) || !Array.isArray(steps) || steps.length < 2 || steps.length > 3) return null;
  const first = steps[0];
  const question = isObject(first) ? textOf(first["@act"]) : null;
  const wait = steps[steps.length - 1];
  if (question === null || !isObject(wait) || !same(wait.await, ["input"]) || !Array.isArray(wait["@fork"])) return null;
  const branches = wait["@fork"];
  const a: Ask = { ...newAsk(variable), question, reprompt: "", giveUpSay: "" };
  let i = 0;
  const b0 = readUnderstood(branches[0], variable);
  if (b0 === null) return null;
  a.confirm = b0.confirm;
  if (b0.cond === undefined && same(b0.val, WORDS)) {
    a.answer = "text";
    i = 1;
  } else if (same(b0.cond, ["!=", INTENT, null]) && same(b0.val, INTENT)) {
    a.answer = "intent";
    i = 1;
  } else {
    a.answer = "values";
    for (; i < branches.length; i++) {
      const b = readUnderstood(branches[i], variable);
      if (b === null || !Array.isArray(b.cond) || b.cond[0] !== "input" || !isLiteral(b.cond[1]) || !isLiteral(b.val)) break;
      const intent = literalText(b.cond[1] as string);
      const value = literalText(b.val as string);
      const examples = Array.isArray(intents[intent]) ? (intents[intent] as Json[]).filter((x): x is string => typeof x === "string") : [];
      a.values.push({ value, intent, synonyms: examples.filter((x) => norm(x) !== norm(value)) });
    }
  }
  const fallback = branches[i];
  if (a.answer !== "text") {
    if (!isObject(fallback) || !Array.isArray(fallback["@do"])) return null;
    const again = fallback["@do"];
    const sayAgain = again[again.length - 2];
    const r = isObject(sayAgain) ? textOf(sayAgain["@act"]) : null;
    if (r === null) return null;
    a.reprompt = r;
    if (Array.isArray(fallback.if) && typeof fallback.if[2] === "number") {
      a.tries = fallback.if[2] + 1;
      const giveUp = branches[i + 1];
      if (!isObject(giveUp) || !Array.isArray(giveUp["@do"])) return null;
      const gsteps = giveUp["@do"];
      const last = gsteps[gsteps.length - 1];
      if (gsteps.length === 2) {
        const g = isObject(gsteps[0]) ? textOf(gsteps[0]["@act"]) : null;
        if (g === null) return null;
        a.giveUpSay = g;
      }
      if (isObject(last) && "@set" in last && isLiteral(last.val)) {
        a.giveUp = "value";
        a.giveUpValue = literalText(last.val as string);
      }
    }
  }
  if (typeof stmt.note === "string") a.note = stmt.note;
  if (typeof stmt.id === "string") a.id = stmt.id;
  a.anytime = doc !== undefined && findHandler(doc, { ...a, anytime: true }) !== null;
  // Only the exact shape is the block: anything else a writer changed stays plain statements.
  return same(compileAsk(a), stmt) ? a : null;
}

/** True when a statement has the block's shape (cheap enough for every outline row). */
export function isAsk(stmt: Json | undefined): boolean {
  return isObject(stmt) && Array.isArray(stmt.if) && stmt.if[0] === "==" && stmt.if[2] === null && Array.isArray(stmt["@do"]) && readAsk(stmt) !== null;
}

/** The variable and values a root-fork branch re-fills, when it is an Ask block's handler. */
export function readHandler(stmt: Json | undefined): { variable: string; values: string[] } | null {
  if (!isObject(stmt) || !Array.isArray(stmt.if) || stmt.if[0] !== "&&" || stmt.if.length !== 3 || !Array.isArray(stmt["@fork"])) return null;
  const known = stmt.if[1];
  if (!Array.isArray(known) || known[0] !== "!=" || typeof known[1] !== "string" || known[2] !== null) return null;
  const variable = known[1];
  const values: string[] = [];
  for (const b of stmt["@fork"]) {
    const u = readUnderstood(b, variable);
    if (u === null || !isLiteral(u.val)) return null;
    values.push(literalText(u.val as string));
  }
  return values.length > 0 && Object.keys(stmt).length === 2 ? { variable, values } : null;
}

function rootFork(doc: Json): Json[] | null {
  const main = isObject(doc) ? doc.main : undefined;
  return isObject(main) && Array.isArray(main["@fork"]) ? main["@fork"] : null;
}

/** The index of the block's handler in the root fork, or null. */
export function findHandler(doc: Json, a: Ask): number | null {
  const h = compileHandler(a);
  const branches = rootFork(doc);
  if (h === null || branches === null) return null;
  const i = branches.findIndex((b) => same(b, h));
  return i < 0 ? null : i;
}

function mergeExamples(existing: Json | undefined, wanted: string[]): string[] {
  const want = new Map(wanted.filter((w) => w.trim() !== "").map((w) => [norm(w), w]));
  const old = Array.isArray(existing) ? existing.filter((x): x is string => typeof x === "string") : [];
  const kept = old.filter((x) => want.has(norm(x)));
  const seen = new Set(kept.map(norm));
  for (const [k, w] of want) if (!seen.has(k)) kept.push(w);
  return kept;
}

export type ApplyResult = { ok: true; doc: Json; pointer: string } | { ok: false; message: string };

/**
 * Write a block at `pointer`: its statement, its values' intents, and its handler (added,
 * replaced or removed). `main` becomes a fork around the conversation the first time a handler
 * is added (and back when the last one goes); the block's new pointer is returned.
 */
export function applyAsk(doc: Json, pointer: string, before: Ask | null, a: Ask): ApplyResult {
  if (!isObject(doc) || !("main" in doc)) return { ok: false, message: "An Ask block needs a policy document." };
  let next: Json = setAt(doc, pointer, compileAsk(a));
  let ptr = pointer;
  if (a.answer === "values") {
    const intents: JsonObject = isObject((next as JsonObject).intents) ? { ...((next as JsonObject).intents as JsonObject) } : {};
    for (const v of a.values) if (v.value.trim() !== "") intents[v.intent] = mergeExamples(intents[v.intent], [v.value, ...v.synonyms]);
    next = { ...(next as JsonObject), intents };
  }
  // An intent this block made for a value that is gone (or renamed while typing) goes too,
  // unless another step still tests it.
  const gone = (before?.values ?? []).map((v) => v.intent).filter((i) => !a.values.some((v) => v.intent === i));
  if (gone.length > 0 && isObject((next as JsonObject).intents)) {
    const { intents: _drop, ...rest } = next as JsonObject;
    void _drop;
    const text = JSON.stringify(rest);
    const intents = { ...((next as JsonObject).intents as JsonObject) };
    for (const i of gone) if (!text.includes(JSON.stringify(toLiteral(i)))) delete intents[i];
    next = { ...(next as JsonObject), intents };
  }
  const oldHandler = before ? findHandler(next, before) : null;
  const handler = compileHandler(a);
  if (oldHandler === null && handler === null) return { ok: true, doc: next, pointer: ptr };
  if (handler !== null && !ptr.startsWith("/main/")) {
    return { ok: false, message: "“The user may change this at any time” works for questions in the conversation (main), not in a component." };
  }
  // Remove the old handler (shifting the block's branch index when it came before it).
  if (oldHandler !== null) {
    const main = (next as JsonObject).main as JsonObject;
    const branches = (main["@fork"] as Json[]).filter((_, i) => i !== oldHandler);
    next = setAt(next, "/main", { ...main, "@fork": branches });
    const m = /^\/main\/@fork\/(\d+)(.*)$/.exec(ptr);
    if (m && Number(m[1]) > oldHandler) ptr = `/main/@fork/${Number(m[1]) - 1}${m[2]}`;
  }
  if (handler !== null) {
    const main = (next as JsonObject).main as JsonObject;
    const m = /^\/main\/@fork\/(\d+)(.*)$/.exec(ptr);
    if (Array.isArray(main["@fork"]) && m) {
      const k = Number(m[1]);
      const branches = [...(main["@fork"] as Json[])];
      branches.splice(k, 0, handler);
      next = setAt(next, "/main", { ...main, "@fork": branches });
      ptr = `/main/@fork/${k + 1}${m[2]}`;
    } else {
      next = setAt(next, "/main", { "@fork": [handler, main] });
      ptr = "/main/@fork/1" + ptr.slice("/main".length);
    }
  } else {
    // The last handler gone: a fork around one plain branch is the conversation again.
    const main = (next as JsonObject).main as JsonObject;
    const only = Array.isArray(main["@fork"]) && main["@fork"].length === 1 && Object.keys(main).length === 1 ? main["@fork"][0] : null;
    if (isObject(only) && !("if" in only) && !("once" in only) && ptr.startsWith("/main/@fork/0")) {
      next = setAt(next, "/main", only);
      ptr = "/main" + ptr.slice("/main/@fork/0".length);
    }
  }
  return { ok: true, doc: next, pointer: ptr };
}

/** The pointer of the Ask block filling `variable` in the conversation, for "show the question". */
export function askPointerFor(doc: Json, variable: string): string | null {
  const main = isObject(doc) ? doc.main : undefined;
  if (!isObject(main) || !Array.isArray(main["@fork"])) return null;
  const branches = main["@fork"];
  for (let b = 0; b < branches.length; b++) {
    const steps = isObject(branches[b]) ? (branches[b] as JsonObject)["@do"] : undefined;
    if (!Array.isArray(steps)) continue;
    const i = steps.findIndex((s) => readAsk(s)?.variable === variable);
    if (i >= 0) return `/main/@fork/${b}/@do/${i}`;
  }
  return null;
}
