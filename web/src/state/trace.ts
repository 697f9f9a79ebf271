/** The chat's trace in a writer's words: what the NLU understood of each input, and which step spoke. */
import type { Json, NluEntry } from "../api/types";
import { getAt } from "../dmpl/pointer";
import { isObject } from "../dmpl/statements";
import { enclosingStatements as enclosing, statementLabel } from "./plans";

/** What the server says it understood (`understood` of a turn response): a `nlu` entry without its type/text. */
export type Understood = Omit<NluEntry, "type" | "text">;

export const percent = (v: number): string => `${Math.round(Math.max(0, Math.min(1, v)) * 100)}%`;

/**
 * One user turn's reading in words, e.g. "understood as size.large (83% sure) · runner-up
 * size.small (41%)"; `given` is an intent the writer picked in the chat (the NLU was not asked).
 */
export function understoodWords(u: Understood | null | undefined, given: string | null = null): string {
  if (given) return `intent ${given}, chosen in the chat (the NLU was not asked)`;
  if (!u) return "";
  const second = u.runner_up ? ` · runner-up ${u.runner_up.intent} (${percent(u.runner_up.confidence)})` : "";
  if (u.intent !== null) {
    const sure = u.exact ? "an example word for word, 100% sure" : `${percent(u.confidence)} sure`;
    return `understood as ${u.intent} (${sure})${second}`;
  }
  if (u.best === null) return "no intent: the policy has no examples, so only its exact words can match";
  const needed = u.threshold !== null ? `, below the ${percent(u.threshold)} needed` : "";
  return `not understood: closest is ${u.best} at ${percent(u.confidence)}${needed}${u.runner_up && u.runner_up.intent !== u.best ? second : ""}`;
}

/** True when the reading is below the threshold (the trace marks it). */
export const notUnderstood = (u: Understood | null | undefined): boolean => !!u && u.intent === null;

const NAME = 60;

/**
 * The step an act came from, for a writer: its own note when short; else, when the act's words
 * would only repeat what the bubble says, the nearest enclosing step with a short note ("ask
 * about cavities"); else the statement in words. The pointer stays for the hover title.
 */
export function stepName(doc: Json, pointer: string): { label: string; pointer: string } {
  const own = getAt(doc, pointer);
  if (isObject(own) && typeof own.note === "string" && own.note.trim() && own.note.length <= NAME) return { label: own.note.trim(), pointer };
  for (const p of enclosing(pointer).slice(1)) {
    const s = getAt(doc, p);
    if (isObject(s) && typeof s.note === "string" && s.note.trim() && s.note.length <= NAME) return { label: `in “${s.note.trim()}”`, pointer };
  }
  return { label: statementLabel(doc, pointer), pointer };
}
