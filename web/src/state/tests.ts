/** Saved test conversations (kept in this browser) and replaying them against a draft or a version. */
import type { ApiClient, SessionTarget } from "../api/client";
import type { Json } from "../api/types";
import { sameActs, type TestOutcome, type TestTranscript } from "./chat";

const key = (policyId: number | string) => `dmpl-studio.tests.${policyId}`;

export function loadTests(policyId: number | string): TestTranscript[] {
  try {
    const raw = localStorage.getItem(key(policyId));
    const parsed: unknown = raw ? JSON.parse(raw) : [];
    return Array.isArray(parsed) ? (parsed as TestTranscript[]) : [];
  } catch {
    return [];
  }
}

export function saveTests(policyId: number | string, tests: TestTranscript[]): void {
  localStorage.setItem(key(policyId), JSON.stringify(tests));
}

const actsOf = (events: { type: string; payload?: Json }[]): Json[] =>
  events.filter((e) => e.type === "act").map((e) => e.payload ?? null);

/** Replay one test: same seed, same inputs, no barge-in; stop at the first step whose acts differ. */
export async function replay(api: ApiClient, target: SessionTarget, t: TestTranscript): Promise<TestOutcome> {
  let sessionId: string | null = null;
  try {
    const started = await api.startSession(target, { seed: t.seed });
    sessionId = started.id;
    const first = actsOf(started.events as { type: string; payload?: Json }[]);
    if (!sameActs(first, t.start)) return { name: t.name, passed: false, at: -1, expected: t.start, actual: first };
    for (let i = 0; i < t.steps.length; i++) {
      const r = await api.sendInput(sessionId, t.steps[i].input);
      const acts = actsOf(r.events as { type: string; payload?: Json }[]);
      if (!sameActs(acts, t.steps[i].acts)) return { name: t.name, passed: false, at: i, expected: t.steps[i].acts, actual: acts };
    }
    return { name: t.name, passed: true, at: null, expected: [], actual: [] };
  } catch (e) {
    return { name: t.name, passed: false, at: null, expected: [], actual: [], error: e instanceof Error ? e.message : String(e) };
  } finally {
    if (sessionId) void api.endSession(sessionId).catch(() => undefined);
  }
}

export async function runTests(api: ApiClient, target: SessionTarget, tests: TestTranscript[]): Promise<TestOutcome[]> {
  const out: TestOutcome[] = [];
  for (const t of tests) out.push(await replay(api, target, t));
  return out;
}
