/** Backend events a policy listens for, and the bookkeeping a learned policy keeps apart. */
import type { Json } from "../api/types";
import { isObject } from "./statements";

/** The note that marks a learned policy's bookkeeping statements (dmpl_core/synthesis/emit.py). */
export const KEEPS_TRACK = "What the bot keeps track of";

const literal = (v: Json | undefined): string | null =>
  typeof v === "string" && v.length >= 2 && v.startsWith("`") && v.endsWith("`") ? v.slice(1, -1) : null;

/**
 * The labels the policy tests with `input "x"` that its NLU can never give (no intent has
 * them, or an intent with no examples declares them): only an input that carries that intent
 * itself can match, which is what a backend sends (STAR's query_success). Sorted.
 */
export function eventsOf(doc: Json): string[] {
  if (!isObject(doc)) return [];
  const intents = isObject(doc.intents) ? doc.intents : {};
  const found = new Set<string>();
  const walk = (v: Json | undefined): void => {
    if (Array.isArray(v)) {
      if (v[0] === "input" && v.length === 2) {
        const label = literal(v[1]);
        const examples = label === null ? undefined : intents[label];
        if (label !== null && (examples === undefined || (Array.isArray(examples) && examples.length === 0))) found.add(label);
      }
      v.forEach(walk);
    } else if (isObject(v)) {
      for (const [k, x] of Object.entries(v)) if (k !== "intents" && k !== "fluents") walk(x);
    }
  };
  walk(doc.main);
  walk(doc.components);
  return [...found].sort();
}

let known: ReadonlySet<string> = new Set();

/** The open policy's events, for the words of its conditions ("the backend reports …"). */
export function setKnownEvents(labels: readonly string[]): void {
  known = new Set(labels);
}

export function isKnownEvent(label: string): boolean {
  return known.has(label);
}

/** Pointers of the statements of main's @do whose note marks them as bookkeeping. */
export function keepsTrackPointers(doc: Json): string[] {
  if (!isObject(doc) || !isObject(doc.main) || !Array.isArray(doc.main["@do"])) return [];
  return doc.main["@do"].flatMap((s, i) =>
    isObject(s) && typeof s.note === "string" && s.note.startsWith(KEEPS_TRACK) ? [`/main/@do/${i}`] : []);
}
