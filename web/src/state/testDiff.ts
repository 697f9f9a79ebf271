/** A failing test's new output: the diff a writer reads before accepting it, and the test it becomes. */
import type { Json } from "../api/types";
import { payloadText, sameActs, type TestTranscript } from "./chat";

/** What the bot says now for a test's inputs (the whole conversation, not only up to the divergence). */
export interface NewRun {
  start: Json[];
  steps: { input: { text?: string; intent?: string }; acts: Json[] }[];
  /** The run stopped before every input was sent (the conversation ended, or the server refused one). */
  stoppedEarly: string | null;
}

export interface DiffRow {
  /** "At the start", or "After input 2 (“actually large”)". */
  where: string;
  expected: string[];
  actual: string[];
  changed: boolean;
}

function inputText(input: { text?: string; intent?: string }): string {
  return input.text ?? (input.intent ? `intent ${input.intent}` : "");
}

/** Index of the first act that differs (an act missing on one side counts), or -1 when the lists are the same. */
export function firstDifference(expected: Json[], actual: Json[]): number {
  const n = Math.max(expected.length, actual.length);
  for (let i = 0; i < n; i++) {
    if (i >= expected.length || i >= actual.length || !sameActs([expected[i]], [actual[i]])) return i;
  }
  return -1;
}

/** Turn by turn: what the test expects and what the bot says now. */
export function outputDiff(t: TestTranscript, run: NewRun): DiffRow[] {
  const rows: DiffRow[] = [{
    where: "At the start",
    expected: t.start.map(payloadText),
    actual: run.start.map(payloadText),
    changed: !sameActs(t.start, run.start),
  }];
  t.steps.forEach((s, i) => {
    const now = run.steps[i];
    rows.push({
      where: `After input ${i + 1} (“${inputText(s.input)}”)`,
      expected: s.acts.map(payloadText),
      actual: now ? now.acts.map(payloadText) : [run.stoppedEarly ? `(not run: ${run.stoppedEarly})` : "(not run)"],
      changed: !now || !sameActs(s.acts, now.acts),
    });
  });
  return rows;
}

/** The test with the new output as its expectation: the same name, seed and inputs (those that ran). */
export function acceptedTest(t: TestTranscript, run: NewRun): TestTranscript {
  return { name: t.name, seed: t.seed, start: run.start.slice(), steps: run.steps.map((s) => ({ input: { ...s.input }, acts: s.acts.slice() })) };
}
