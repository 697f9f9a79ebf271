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

/** A branch named for a writer, with its statement. */
export interface NamedBranch {
  label: string;
  pointer: string;
}

export interface PlanView {
  /** A planning fork's plan or re-plan (from the server), or a first-that-applies / random choice (read from the acts). */
  kind: "plan" | "replan" | "choice";
  /** What kind of choice it was, in words ("chose by value", "first option that applies", …). */
  how: string;
  /** The branch taken (every kind of choice names it; null when the fork kept or found nothing). */
  chosenBranch: NamedBranch | null;
  /** A re-plan's branch that was under way before it. */
  previous: NamedBranch | null;
  bargeIn: boolean;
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

const branchPointer = (fork: string, index: number) => `${fork}/@fork/${index}`;
const named = (doc: Json, fork: string, index: number | null | undefined): NamedBranch | null =>
  typeof index === "number" ? { label: statementLabel(doc, branchPointer(fork, index)), pointer: branchPointer(fork, index) } : null;

/**
 * The reason in the writer's names: a switch that weighed nothing (the server's `switch`) is said
 * with both branches named from the document (notes, else words), and a barge-in says so first.
 */
function reasonOf(entry: PlanEntry, chosen: NamedBranch | null, previous: NamedBranch | null): string {
  let reason = entry.reason ?? "";
  if (entry.switch && chosen && previous) {
    const body = entry.switch === "first_eligible"
      ? `Switched to “${chosen.label}”: it applies now, and this fork takes the first option that applies; it comes before “${previous.label}”, which was under way.`
      : `Switched to “${chosen.label}” because it handles what the user just said; “${previous.label}” was under way.`;
    reason = entry.barge_in ? `The user spoke while the bot was still talking (barge-in), so the path under way was reconsidered. ${body}` : body;
  }
  return reason;
}

function howOf(entry: PlanEntry): string {
  const barge = entry.barge_in ? "barge-in: " : "";
  if (entry.switch === "first_eligible") return `${barge}re-planned · first option that applies`;
  if (entry.switch === "handler") return `${barge}re-planned · the option that handles the input`;
  return entry.type === "replan" ? `${barge}re-planned · by value (utility)` : "planned · by value (utility)";
}

/** One plan/replan entry, read against the document the session runs. */
export function planView(doc: Json, entry: PlanEntry, turn: number, input: string | null): PlanView {
  const chosen = entry.chosen ?? null;
  const branches = (entry.branches ?? []).map((b) => branchView(doc, b, b.index === chosen, false));
  if (entry.continuing && !branches.some((b) => b.index === entry.continuing!.index)) {
    branches.push(branchView(doc, entry.continuing, chosen === null, true));
  }
  const chosenBranch = named(doc, entry.pointer, chosen);
  const previous = named(doc, entry.pointer, typeof entry.recorded === "number" ? entry.recorded : entry.continuing?.index);
  return {
    kind: entry.type,
    how: howOf(entry),
    chosenBranch,
    previous,
    bargeIn: entry.barge_in === true,
    pointer: entry.pointer,
    forkLabel: statementLabel(doc, entry.pointer, true),
    reason: reasonOf(entry, chosenBranch, previous),
    horizon: typeof entry.horizon === "number" ? entry.horizon : null,
    branches,
    turn,
    input,
  };
}

/** The statements enclosing `pointer`, innermost first (the pointer itself included). */
export function enclosingStatements(pointer: string): string[] {
  const out: string[] = [];
  let p = pointer;
  for (;;) {
    out.push(p);
    const m = /\/(?:@do|@fork)\/\d+$|\/val$/.exec(p);
    if (!m) break;
    p = p.slice(0, m.index);
  }
  return out;
}

const isPlanning = (scheme: Json | undefined): boolean => isObject(scheme) && (typeof scheme.depth === "number" || isObject(scheme.mcts));

/** Why an option did not apply, in words: its condition, or its "only once" spent. */
function notApplying(b: Json | undefined): string {
  if (!isObject(b)) return "";
  const parts: string[] = [];
  if ("if" in b) parts.push(`only if ${wordsToString(exprWords(b.if))}`);
  if (b.once === true) parts.push("only once");
  return parts.join(", ");
}

/**
 * The choices of ordinary forks that a turn's acts came through: an act at `…/@fork/2/…` means
 * that fork took option 3. A first-that-applies fork took it because the options before it did
 * not apply (their conditions are said); a random fork picked it among those that applied.
 * Planning forks explain themselves in the server's plan entries. One entry per fork and option.
 */
export function choicesOf(doc: Json, events: SessionEvent[], turn: number, input: string | null): PlanView[] {
  const seen = new Set<string>();
  const out: PlanView[] = [];
  for (const e of events) {
    if (e.type !== "act" || typeof e.pointer !== "string") continue;
    for (const p of enclosingStatements(e.pointer).reverse()) {
      const m = /\/@fork\/(\d+)$/.exec(p);
      if (!m || seen.has(p)) continue;
      seen.add(p);
      const fork = p.slice(0, m.index);
      const stmt = getAt(doc, fork);
      if (!isObject(stmt) || isPlanning(stmt.scheme) || !Array.isArray(stmt["@fork"])) continue;
      const index = Number(m[1]);
      const chosenBranch = named(doc, fork, index);
      if (!chosenBranch) continue;
      const random = isObject(stmt.scheme) && stmt.scheme.random === true;
      const before = stmt["@fork"].slice(0, index).map((b, i) => {
        const label = statementLabel(doc, branchPointer(fork, i));
        // A label in words already says its condition and "(only once per conversation)".
        const why = label.startsWith("if ") || label.endsWith("(only once per conversation)") ? "" : notApplying(b);
        return `“${label}”${why ? ` (${why})` : ""}`;
      });
      const reason = random
        ? "Picked at random among the options that applied."
        : before.length === 0
          ? "It is the first option, and it applies."
          : `It is the first option here that applies; before it, ${before.join(", ")} did not apply.`;
      out.push({
        kind: "choice", how: random ? "chose at random" : "first option that applies", chosenBranch, previous: null, bargeIn: false,
        pointer: fork, forkLabel: statementLabel(doc, fork, true), reason, horizon: null, branches: [], turn, input,
      });
    }
  }
  return out;
}

/** The plan explanations among a turn's events, then the ordinary forks its acts came through. */
export function plansOf(doc: Json, events: SessionEvent[], turn: number, input: string | null): PlanView[] {
  return [...events.filter(isPlanEntry).map((e) => planView(doc, e as PlanEntry, turn, input)), ...choicesOf(doc, events, turn, input)];
}
