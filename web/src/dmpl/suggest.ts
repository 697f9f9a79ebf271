/** Turning a validator's suggestion into an edit of the document, when it can be done safely. */
import type { Issue, Json } from "../api/types";
import { getAt, setAt } from "./pointer";
import { EFFECTS, isObject } from "./statements";
import { isLiteral, toLiteral } from "./words";

const STATEMENT_KEYS = new Set<string>([...EFFECTS, "if", "await", "once", "val", "args", "import", "scheme", "id", "note"]);
const DOCUMENT_KEYS = new Set(["dmpl", "name", "description", "fluents", "utility", "preferences", "intents", "nlu", "components", "main"]);
const NLU_KEYS = new Set(["threshold"]);

function distance(a: string, b: string): number {
  const d = Array.from({ length: a.length + 1 }, (_, i) => [i, ...Array<number>(b.length).fill(0)]);
  for (let j = 1; j <= b.length; j++) d[0][j] = j;
  for (let i = 1; i <= a.length; i++) {
    for (let j = 1; j <= b.length; j++) {
      d[i][j] = Math.min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] === b[j - 1] ? 0 : 1));
    }
  }
  return d[a.length][b.length];
}

/** The bare suggested word: validators often write `"@act"` or did you mean "@act"?. */
function suggestedWord(suggestion: string): string {
  const quoted = /["“'`]([^"”'`]+)["”'`]/.exec(suggestion);
  const word = quoted ? quoted[1] : suggestion;
  return word.replace(/^(did you mean|use|try)\s+/i, "").replace(/[?.!]$/, "").trim();
}

/** Rename `key` to `to` keeping the object's key order. */
function renameKey(obj: { [k: string]: Json }, key: string, to: string): { [k: string]: Json } {
  const out: { [k: string]: Json } = {};
  for (const [k, v] of Object.entries(obj)) out[k === key ? to : k] = v;
  return out;
}

/** RFC 7386 JSON merge patch. */
function mergePatch(target: Json | undefined, patch: Json): Json {
  if (!isObject(patch)) return patch;
  const out: { [k: string]: Json } = isObject(target) ? { ...target } : {};
  for (const [k, v] of Object.entries(patch)) {
    if (v === null) delete out[k];
    else out[k] = mergePatch(out[k], v);
  }
  return out;
}

/** The button's words for a one-click fix that is more than a spelling (writer warnings). */
export function suggestionLabel(issue: Issue): string | null {
  if (issue.code === "input_not_intent") return "Make it an intent";
  if (issue.code === "condition_before_wait") return "Wait first, then check";
  return null;
}

/** The document with the issue's suggestion applied, or null when it is advice for a person. */
export function applySuggestion(doc: Json, issue: Issue): Json | null {
  if (!issue.suggestion) return null;
  // Writer warnings carry their fix as JSON: a merge patch of the document, or the new statement.
  if (issue.code === "input_not_intent" || issue.code === "condition_before_wait") {
    let fix: Json;
    try {
      fix = JSON.parse(issue.suggestion) as Json;
    } catch {
      return null;
    }
    if (issue.code === "input_not_intent") return isObject(doc) && isObject(fix) ? mergePatch(doc, fix) : null;
    return getAt(doc, issue.pointer) !== undefined && isObject(fix) ? setAt(doc, issue.pointer, fix) : null;
  }
  const target = getAt(doc, issue.pointer);
  if (target === undefined) return null;
  const word = suggestedWord(issue.suggestion);
  if (isObject(target)) {
    const allowed = issue.pointer === "" && "main" in target ? DOCUMENT_KEYS : issue.pointer === "/nlu" ? NLU_KEYS : STATEMENT_KEYS;
    if (!allowed.has(word) || word in target) return null;
    const unknown = Object.keys(target).filter((k) => !allowed.has(k) && !DOCUMENT_KEYS.has(k));
    const near = unknown
      .map((k) => ({ k, d: distance(k.toLowerCase(), word.toLowerCase()) }))  // "NLU" is a near miss of "nlu"
      .filter((c) => c.d <= Math.max(2, Math.floor(word.length / 2)))
      .sort((a, b) => a.d - b.d);
    if (near.length === 0) return null;
    return setAt(doc, issue.pointer, renameKey(target, near[0].k, word));
  }
  // A misspelt name in a value: keep the writer's form (a literal stays a literal).
  if (isLiteral(target)) return setAt(doc, issue.pointer, toLiteral(word));
  try {
    return setAt(doc, issue.pointer, JSON.parse(issue.suggestion) as Json);
  } catch {
    return typeof target === "string" ? setAt(doc, issue.pointer, word) : null;
  }
}
