/** The chat pane's conversation: bubbles from session events, revealed at a reading pace. */
import type { Json, SessionEvent } from "../api/types";

export type BotState = "queued" | "shown" | "cut";

export type ChatItem =
  | { kind: "bot"; seq: number; payload: Json; pointer: string | null; state: BotState }
  | { kind: "user"; text: string; intent: string | null }
  | { kind: "sys"; text: string; tone: "info" | "error" | "event"; pointer: string | null };

/** Append a turn's events: acts queue up, a cancellation cuts the acts it names. */
export function applyEvents(items: ChatItem[], events: SessionEvent[]): ChatItem[] {
  let out = items.slice();
  for (const e of events) {
    if (e.type === "act" && typeof e.seq === "number") {
      const pointer = typeof e.pointer === "string" ? e.pointer : null;
      out.push({ kind: "bot", seq: e.seq, payload: (e.payload ?? null) as Json, pointer, state: "queued" });
    } else if (e.type === "cancelled" && Array.isArray(e.seqs)) {
      const cut = new Set(e.seqs as number[]);
      out = out.map((it) => (it.kind === "bot" && cut.has(it.seq) ? { ...it, state: "cut" } : it));
    } else if (e.type === "error") {
      const pointer = typeof e.pointer === "string" ? e.pointer : null;
      out.push({ kind: "sys", tone: "error", text: `Error (${String(e.code)}): ${String(e.message)}`, pointer });
    } else if (e.type === "diagnostic") {
      const pointer = typeof e.pointer === "string" ? e.pointer : null;
      out.push({ kind: "sys", tone: "error", text: `${String(e.code).replace(/_/g, " ")}: ${String(e.message ?? "")}`, pointer });
    } else if (e.type === "end") {
      const r = e.result;
      out.push({ kind: "sys", tone: "info", text: r === null || r === undefined ? "The conversation ended." : `The conversation ended with ${JSON.stringify(r)}.`, pointer: null });
    }
  }
  return out;
}

/** The next act waiting to be shown, if any. */
export function nextQueued(items: ChatItem[]): number | null {
  for (const it of items) if (it.kind === "bot" && it.state === "queued") return it.seq;
  return null;
}

export function reveal(items: ChatItem[], seq: number): ChatItem[] {
  return items.map((it) => (it.kind === "bot" && it.seq === seq && it.state === "queued" ? { ...it, state: "shown" } : it));
}

/** Show every queued act at once (the server did not cancel them, so they were delivered). */
export function revealAll(items: ChatItem[]): ChatItem[] {
  return items.map((it) => (it.kind === "bot" && it.state === "queued" ? { ...it, state: "shown" } : it));
}

export function payloadText(payload: Json): string {
  if (typeof payload === "string") return payload;
  if (payload && typeof payload === "object" && !Array.isArray(payload) && typeof payload.text === "string") return payload.text;
  if (payload && typeof payload === "object" && !Array.isArray(payload) && typeof payload.intent === "string") return payload.intent;
  return JSON.stringify(payload);
}

/** A saved conversation that "Run tests" replays (semantics §9.1: same seed and inputs, same acts). */
export interface TestTranscript {
  name: string;
  seed: number;
  start: Json[];
  steps: { input: { text?: string; intent?: string; event?: string }; acts: Json[] }[];
}

export interface TestOutcome {
  name: string;
  passed: boolean;
  /** Index of the first diverging step (-1: the start), when it failed. */
  at: number | null;
  expected: Json[];
  actual: Json[];
  error?: string;
}

export function sameActs(a: Json[], b: Json[]): boolean {
  return JSON.stringify(a) === JSON.stringify(b);
}
