/** Plan explanations as the "Why" tab shows them: one readable table per planning fork. */
import type { Json, PlanBranch, PlanEntry, SessionEvent } from "../api/types";
import { getAt } from "../dmpl/pointer";
import { isObject } from "../dmpl/statements";
import { effectWords, exprWords, statementWords, wordsToString } from "../dmpl/words";

export interface GainView {
  /** "+10 greeted": the change in utility and the rule (its note, or its condition in words). */
  text: string;
  pointer: string | null;
}

export interface BranchView {
  index: number;
  pointer: string;
  label: string;
  chosen: boolean;
  /** Kept going with the branch already under way (a replan that found nothing better). */
  continuing: boolean;
  value: string;
  passes: string;
  outcome: string;
  gains: GainView[];
  handler: boolean;
  error: string | null;
}

export interface PlanView {
  kind: "plan" | "replan";
  pointer: string;
  forkLabel: string;
  reason: string;
  horizon: number | null;
  branches: BranchView[];
  /** The turn it happened in: 0 is the start, n the n-th input. */
  turn: number;
  input: string | null;
}

const OUTCOMES: Record<string, string> = {
  horizon: "looked as far ahead as allowed",
  idle: "then waits for the user",
  pop: "returns",
  end: "ends the conversation",
  error: "fails",
  budget: "planning time ran out",
};

const MAX_LABEL = 60;

function short(text: string): string {
  return text.length > MAX_LABEL ? text.slice(0, MAX_LABEL - 1) + "…" : text;
}

/** A statement's name for a writer: its note when short, else its sentence in words. */
export function statementLabel(doc: Json, pointer: string, effectOnly = false): string {
  const stmt = getAt(doc, pointer);
  if (isObject(stmt) && typeof stmt.note === "string" && stmt.note && stmt.note.length <= MAX_LABEL) return stmt.note;
  if (stmt === undefined) return pointer;
  return short(wordsToString(effectOnly ? effectWords(stmt) : statementWords(stmt)));
}

export function signed(n: number): string {
  const r = Math.round(n * 1000) / 1000;
  if (r > 0) return `+${r}`;
  if (r < 0) return `−${-r}`;
  return "0";
}

function valueText(b: PlanBranch): string {
  const v = b.value;
  if (typeof v === "number") return signed(v);
  if (v === "-inf") return b.outcome === "error" ? "fails" : "reaches nothing";
  if (v === "inf") return "unbounded";
  return v === null || v === undefined ? "—" : String(v);
}

function ruleText(doc: Json, rule: string, pointer: string | null | undefined): string {
  const entry = pointer ? getAt(doc, pointer) : undefined;
  if (isObject(entry)) {
    if (typeof entry.note === "string" && entry.note) return short(entry.note);
    if ("if" in entry) return short(wordsToString(exprWords(entry.if)));
  }
  let parsed: Json = rule;
  try {
    parsed = JSON.parse(rule) as Json;
  } catch {
    // A bare fluent name, not JSON.
  }
  return short(wordsToString(exprWords(parsed)));
}

function branchView(doc: Json, b: PlanBranch, chosen: boolean, continuing: boolean): BranchView {
  return {
    index: b.index,
    pointer: b.pointer,
    label: statementLabel(doc, b.pointer),
    chosen,
    continuing,
    value: valueText(b),
    passes: typeof b.passes === "number" ? String(b.passes) : "—",
    outcome: (b.outcome && OUTCOMES[b.outcome]) ?? b.outcome ?? "—",
    gains: (b.gains ?? []).map((g) => ({ text: `${signed(g.delta)} ${ruleText(doc, g.rule, g.pointer)}`, pointer: g.pointer ?? null })),
    handler: b.handler === true,
    error: b.error ?? null,
  };
}

export function isPlanEntry(e: SessionEvent | PlanEntry | Json): e is PlanEntry {
  return isObject(e as Json) && ((e as PlanEntry).type === "plan" || (e as PlanEntry).type === "replan") && typeof (e as PlanEntry).pointer === "string";
}

/** One plan/replan entry, read against the document the session runs. */
export function planView(doc: Json, entry: PlanEntry, turn: number, input: string | null): PlanView {
  const chosen = entry.chosen ?? null;
  const branches = (entry.branches ?? []).map((b) => branchView(doc, b, b.index === chosen, false));
  if (entry.continuing && !branches.some((b) => b.index === entry.continuing!.index)) {
    branches.push(branchView(doc, entry.continuing, chosen === null, true));
  }
  return {
    kind: entry.type,
    pointer: entry.pointer,
    forkLabel: statementLabel(doc, entry.pointer, true),
    reason: entry.reason ?? "",
    horizon: typeof entry.horizon === "number" ? entry.horizon : null,
    branches,
    turn,
    input,
  };
}

/** The plan explanations among a turn's events. */
export function plansOf(doc: Json, events: SessionEvent[], turn: number, input: string | null): PlanView[] {
  return events.filter(isPlanEntry).map((e) => planView(doc, e as PlanEntry, turn, input));
}
