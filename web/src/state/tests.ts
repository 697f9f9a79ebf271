/** Saved test conversations (kept on the server, per policy) and replaying them against a draft or a version. */
import { ApiError, type ApiClient, type SessionTarget } from "../api/client";
import type { Json, PolicyRef, PolicyTest } from "../api/types";
import { sameActs, type TestOutcome, type TestTranscript } from "./chat";
import { firstDifference, type NewRun } from "./testDiff";

/** A test as the studio holds it: the transcript and the server's id for it. */
export type SavedTest = TestTranscript & { id: PolicyTest["id"] };

type PolicyId = PolicyRef;

/** Where the studio kept a policy's tests before the server stored them. */
export const legacyKey = (policyId: PolicyId) => `dmpl-studio.tests.${policyId}`;

/** The server's names are at most this long. */
const MAX_NAME = 200;
/** How many names an imported test may try ("name", "name (2)", …) before giving up. */
const MAX_TRIES = 20;

const saved = (t: PolicyTest): SavedTest => ({ id: t.id, name: t.name, seed: t.seed, start: t.start, steps: t.steps });

const canonical = (v: unknown): string =>
  JSON.stringify(v, (_k, x: unknown) =>
    x && typeof x === "object" && !Array.isArray(x)
      ? Object.fromEntries(Object.entries(x as Record<string, unknown>).sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)))
      : x,
  );

/** The same recorded conversation (seed, opening acts, inputs and their acts), whatever the name. */
const sameConversation = (a: TestTranscript, b: TestTranscript): boolean =>
  canonical([a.seed, a.start, a.steps]) === canonical([b.seed, b.start, b.steps]);

/** The names an imported test may take: its own, then "name (2)", "name (3)", … within the server's limit. */
function candidateNames(name: string): string[] {
  const out = [name.slice(0, MAX_NAME)];
  for (let n = 2; n <= MAX_TRIES; n++) {
    const suffix = ` (${n})`;
    out.push(name.slice(0, MAX_NAME - suffix.length) + suffix);
  }
  return out;
}

const isObject = (v: unknown): v is Record<string, unknown> => typeof v === "object" && v !== null && !Array.isArray(v);

/** A test as an older studio wrote it, checked and cut down to the fields the server takes; null if it is not one. */
function asTranscript(v: unknown): TestTranscript | null {
  if (!isObject(v) || typeof v.name !== "string" || !v.name || typeof v.seed !== "number") return null;
  if (!Array.isArray(v.start) || !Array.isArray(v.steps)) return null;
  const steps: TestTranscript["steps"] = [];
  for (const s of v.steps) {
    if (!isObject(s) || !isObject(s.input) || !Array.isArray(s.acts)) return null;
    const input: { text?: string; intent?: string } = {};
    if (typeof s.input.text === "string") input.text = s.input.text;
    if (typeof s.input.intent === "string") input.intent = s.input.intent;
    steps.push({ input, acts: s.acts as Json[] });
  }
  return { name: v.name, seed: v.seed, start: v.start as Json[], steps };
}

/** The entries of the browser's old list, or null when there is none (or nothing readable in it). */
function readLegacy(storage: Storage, policyId: PolicyId): unknown[] | null {
  const raw = storage.getItem(legacyKey(policyId));
  if (raw === null) return null;
  try {
    const parsed: unknown = JSON.parse(raw);
    return Array.isArray(parsed) ? parsed : [];
  } catch {
    return [];
  }
}

/** Store one old test unless the server has it already (under its name or a numbered one); false if refused (422). */
async function importOne(api: ApiClient, policyId: PolicyId, t: TestTranscript, stored: PolicyTest[]): Promise<boolean> {
  const names = candidateNames(t.name);
  for (let attempt = 0; attempt < MAX_TRIES; attempt++) {
    if (stored.some((s) => names.includes(s.name) && sameConversation(s, t))) return true;
    const name = names.find((n) => !stored.some((s) => s.name === n));
    if (name === undefined) break;
    try {
      stored.push(await api.createTest(policyId, { ...t, name }));
      return true;
    } catch (e) {
      if (e instanceof ApiError && e.status === 422) return false;
      if (!(e instanceof ApiError && e.status === 409)) throw e;
      // Another tab or browser took the name meanwhile (perhaps with this very test): look again.
      stored.splice(0, stored.length, ...(await api.listTests(policyId)));
    }
  }
  throw new Error(`no free name for the test “${t.name}”`);
}

/**
 * Move the tests an older studio kept in this browser to the server, once: each is stored unless
 * the server already has the same conversation under its name, a taken name gets “(2)”, “(3)”, …,
 * and the browser's copy is removed when all are on the server. Tests the server refuses stay in
 * the browser (and are reported); any other failure leaves the browser's list as it was.
 */
export async function importLegacyTests(api: ApiClient, policyId: PolicyId, storage: Storage = localStorage): Promise<number> {
  const legacy = readLegacy(storage, policyId);
  if (legacy === null) return 0;
  const stored = await api.listTests(policyId);
  const refused: unknown[] = [];
  let moved = 0;
  for (const entry of legacy) {
    const t = asTranscript(entry);
    // An entry that is not a test could not be run before either; there is nothing to keep.
    if (t === null) continue;
    if (await importOne(api, policyId, t, stored)) moved++;
    else refused.push(entry);
  }
  if (refused.length === 0) {
    storage.removeItem(legacyKey(policyId));
    return moved;
  }
  storage.setItem(legacyKey(policyId), JSON.stringify(refused));
  const names = refused.map((r) => `“${(r as { name: string }).name}”`).join(", ");
  throw new Error(`The server refused ${refused.length === 1 ? "the test" : "the tests"} ${names} saved in this browser; ${refused.length === 1 ? "it stays" : "they stay"} in this browser only.`);
}

/** The policy's tests from the server, after moving any this browser still keeps (see `importLegacyTests`). */
export async function loadTests(api: ApiClient, policyId: PolicyId, storage: Storage = localStorage): Promise<{ tests: SavedTest[]; importError: string | null }> {
  let importError: string | null = null;
  try {
    await importLegacyTests(api, policyId, storage);
  } catch (e) {
    importError = e instanceof Error ? e.message : String(e);
  }
  return { tests: await listSavedTests(api, policyId), importError };
}

/** The policy's tests as the server has them now (another browser may have changed them). */
export async function listSavedTests(api: ApiClient, policyId: PolicyId): Promise<SavedTest[]> {
  return (await api.listTests(policyId)).map(saved);
}

/**
 * Save a conversation as a test: a new name is a new test, a name the policy has replaces that
 * test (also when another browser created it meanwhile).
 */
export async function saveTest(api: ApiClient, policyId: PolicyId, tests: SavedTest[], t: TestTranscript): Promise<SavedTest> {
  const same = tests.find((x) => x.name === t.name);
  if (same) return saved(await api.replaceTest(policyId, same.id, t));
  try {
    return saved(await api.createTest(policyId, t));
  } catch (e) {
    if (!(e instanceof ApiError && e.status === 409)) throw e;
    const theirs = (await api.listTests(policyId)).find((x) => x.name === t.name);
    if (!theirs) throw e;
    return saved(await api.replaceTest(policyId, theirs.id, t));
  }
}

/** Delete a stored test; one already gone is no error. */
export async function deleteTest(api: ApiClient, policyId: PolicyId, t: SavedTest): Promise<void> {
  try {
    await api.deleteTest(policyId, t.id);
  } catch (e) {
    if (!(e instanceof ApiError && e.status === 404)) throw e;
  }
}

type ActLike = { type: string; payload?: Json; pointer?: Json };
const actsOf = (events: ActLike[]): Json[] => events.filter((e) => e.type === "act").map((e) => e.payload ?? null);
const pointersOf = (events: ActLike[]): (string | null)[] =>
  events.filter((e) => e.type === "act").map((e) => (typeof e.pointer === "string" ? e.pointer : null));

/**
 * Replay one test: same seed, same inputs, no barge-in. The outcome names the first step whose
 * acts differ and the statement behind the first differing act; the replay goes on to the last
 * input, so that the whole new output can be accepted as the test's expectation.
 */
export async function replay(api: ApiClient, target: SessionTarget, t: TestTranscript): Promise<TestOutcome> {
  let sessionId: string | null = null;
  let failed: TestOutcome | null = null;
  const run: NewRun = { start: [], steps: [], stoppedEarly: null };
  const check = (at: number, expected: Json[], events: ActLike[]) => {
    const actual = actsOf(events);
    if (failed || sameActs(actual, expected)) return;
    const k = firstDifference(expected, actual);
    failed = { name: t.name, passed: false, at, expected, actual, pointer: pointersOf(events)[k] ?? null, run };
  };
  try {
    const started = await api.startSession(target, { seed: t.seed });
    sessionId = started.id;
    run.start = actsOf(started.events as ActLike[]);
    check(-1, t.start, started.events as ActLike[]);
    for (let i = 0; i < t.steps.length; i++) {
      let r;
      try {
        r = await api.sendInput(sessionId, t.steps[i].input);
      } catch (e) {
        if (!failed) throw e;
        // Past the divergence the new conversation may have ended: the new output stops here.
        run.stoppedEarly = e instanceof Error ? e.message : String(e);
        break;
      }
      run.steps.push({ input: t.steps[i].input, acts: actsOf(r.events as ActLike[]) });
      check(i, t.steps[i].acts, r.events as ActLike[]);
    }
    return failed ?? { name: t.name, passed: true, at: null, expected: [], actual: [] };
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
