import { ApiClient } from "../api/client";
import type { PolicyTest, PolicyTestBody } from "../api/types";
import { importLegacyTests, legacyKey, loadTests, replay, saveTest } from "./tests";
import type { TestTranscript } from "./chat";

/** The test endpoints of one policy, in memory, with the server's rules: names unique (409), at most 200 characters (422). */
function fakeServer(policyId = 7) {
  const rows: PolicyTest[] = [];
  const calls: string[] = [];
  let next = 1;
  /** A request that fails once with this status, by method and test name. */
  const failures = new Map<string, number>();
  const json = (status: number, body?: unknown) => new Response(body === undefined ? null : JSON.stringify(body), { status });
  const fetch = async (url: string, init?: RequestInit): Promise<Response> => {
    const method = init?.method ?? "GET";
    const m = url.match(/^\/api\/policies\/(\d+)\/tests(?:\/(\d+))?$/);
    if (!m || Number(m[1]) !== policyId) return json(404, { errors: [{ pointer: "", message: "no policy", code: "not_found" }] });
    const id = m[2] === undefined ? null : Number(m[2]);
    const body = init?.body ? (JSON.parse(init.body as string) as PolicyTestBody) : null;
    calls.push(`${method} ${body?.name ?? id ?? ""}`.trim());
    const failure = failures.get(`${method} ${body?.name}`);
    if (failure !== undefined) {
      failures.delete(`${method} ${body?.name}`);
      return json(failure, { errors: [{ pointer: "", message: `failed with ${failure}`, code: "error" }] });
    }
    if (body && body.name.length > 200) return json(422, { errors: [{ pointer: "/name", message: "String should have at most 200 characters", code: "invalid" }] });
    const row = id === null ? undefined : rows.find((r) => r.id === id);
    if (id !== null && !row) return json(404, { errors: [{ pointer: "", message: "no test", code: "not_found" }] });
    const taken = (name: string, except?: number) => rows.some((r) => r.name === name && r.id !== except);
    if (method === "GET") return json(200, id === null ? rows : row);
    if (method === "POST") {
      if (taken(body!.name)) return json(409, { errors: [{ pointer: "/name", message: "taken", code: "conflict" }] });
      const made: PolicyTest = { ...body!, id: next++, policy_id: policyId, created_at: "t", updated_at: "t" };
      rows.push(made);
      return json(201, made);
    }
    if (method === "PUT") {
      if (taken(body!.name, id!)) return json(409, { errors: [{ pointer: "/name", message: "taken", code: "conflict" }] });
      Object.assign(row!, body);
      return json(200, row);
    }
    rows.splice(rows.indexOf(row!), 1);
    return json(204);
  };
  return { rows, calls, failures, api: new ApiClient({ fetch }), policyId };
}

const yes: TestTranscript = {
  name: "Says yes",
  seed: 3,
  start: ["Ready?"],
  steps: [{ input: { text: "yes" }, acts: ["Great.", { text: "Off we go", n: null }] }],
};
const no: TestTranscript = { name: "Says no", seed: 0, start: ["Ready?"], steps: [{ input: { intent: "no" }, acts: ["Fine."] }] };

const conversation = (t: { seed: number; start: unknown; steps: unknown }) => ({ seed: t.seed, start: t.start, steps: t.steps });

beforeEach(() => localStorage.clear());

describe("tests kept in this browser move to the server once", () => {
  it("imports them, clears the browser's list, and does not import them again", async () => {
    const srv = fakeServer();
    localStorage.setItem(legacyKey(7), JSON.stringify([yes, no]));
    const first = await loadTests(srv.api, 7);
    expect(first.importError).toBeNull();
    expect(first.tests.map((t) => [t.id, t.name])).toEqual([[1, "Says yes"], [2, "Says no"]]);
    expect(first.tests.map(conversation)).toEqual([conversation(yes), conversation(no)]);
    expect(localStorage.getItem(legacyKey(7))).toBeNull();
    const again = await loadTests(srv.api, 7);
    expect(again.tests).toEqual(first.tests);
    expect(srv.calls.filter((c) => c.startsWith("POST"))).toEqual(["POST Says yes", "POST Says no"]);
  });

  it("leaves other policies' lists alone", async () => {
    const srv = fakeServer(7);
    localStorage.setItem(legacyKey(8), JSON.stringify([yes]));
    expect((await loadTests(srv.api, 7)).tests).toEqual([]);
    expect(localStorage.getItem(legacyKey(8))).not.toBeNull();
  });

  it("keeps the server's test of the same name and adds the browser's under a numbered name", async () => {
    const srv = fakeServer();
    await srv.api.createTest(7, { ...no, name: "Says yes" });
    localStorage.setItem(legacyKey(7), JSON.stringify([yes]));
    const { tests } = await loadTests(srv.api, 7);
    expect(tests.map((t) => t.name)).toEqual(["Says yes", "Says yes (2)"]);
    expect(conversation(tests[0])).toEqual(conversation(no));
    expect(conversation(tests[1])).toEqual(conversation(yes));
  });

  it("does not store again a conversation the server already has under that name", async () => {
    const srv = fakeServer();
    // Another browser moved it already; the server sends the keys back in its own order.
    await srv.api.createTest(7, { name: "Says yes", seed: 3, start: ["Ready?"], steps: [{ input: { text: "yes" }, acts: ["Great.", { n: null, text: "Off we go" }] }] });
    localStorage.setItem(legacyKey(7), JSON.stringify([yes]));
    const { tests } = await loadTests(srv.api, 7);
    expect(tests.map((t) => t.name)).toEqual(["Says yes"]);
    expect(localStorage.getItem(legacyKey(7))).toBeNull();
  });

  it("stores each test once when two tabs import at the same time", async () => {
    const srv = fakeServer();
    localStorage.setItem(legacyKey(7), JSON.stringify([yes, no]));
    const [a, b] = await Promise.all([loadTests(srv.api, 7), loadTests(srv.api, 7)]);
    expect(srv.rows.map((r) => r.name)).toEqual(["Says yes", "Says no"]);
    expect([a.importError, b.importError]).toEqual([null, null]);
    expect(b.tests).toEqual(a.tests);
  });

  it("keeps the browser's list when the server fails, and finishes the move next time", async () => {
    const srv = fakeServer();
    localStorage.setItem(legacyKey(7), JSON.stringify([yes, no]));
    srv.failures.set("POST Says no", 503);
    const first = await loadTests(srv.api, 7);
    expect(first.importError).toMatch(/failed with 503/);
    expect(first.tests.map((t) => t.name)).toEqual(["Says yes"]);
    expect(JSON.parse(localStorage.getItem(legacyKey(7))!)).toEqual([yes, no]);
    const second = await loadTests(srv.api, 7);
    expect(second.importError).toBeNull();
    expect(second.tests.map((t) => t.name)).toEqual(["Says yes", "Says no"]);
    expect(localStorage.getItem(legacyKey(7))).toBeNull();
  });

  it("keeps in the browser only what the server refuses, and says so", async () => {
    const srv = fakeServer();
    localStorage.setItem(legacyKey(7), JSON.stringify([yes, { ...no, seed: 1.5 }]));
    srv.failures.set("POST Says no", 422);
    await expect(importLegacyTests(srv.api, 7)).rejects.toThrow("The server refused the test “Says no” saved in this browser; it stays in this browser only.");
    expect(srv.rows.map((r) => r.name)).toEqual(["Says yes"]);
    expect(JSON.parse(localStorage.getItem(legacyKey(7))!)).toEqual([{ ...no, seed: 1.5 }]);
  });

  it("shortens a long name to the server's limit, also when it needs a number", async () => {
    const srv = fakeServer();
    const long = "x".repeat(250);
    await srv.api.createTest(7, { ...no, name: "x".repeat(200) });
    localStorage.setItem(legacyKey(7), JSON.stringify([{ ...yes, name: long }]));
    const { tests, importError } = await loadTests(srv.api, 7);
    expect(importError).toBeNull();
    expect(tests[1].name).toBe("x".repeat(196) + " (2)");
  });

  it("drops what is not a test, and sends only the fields the server takes", async () => {
    const srv = fakeServer();
    const extra = { ...yes, outcome: "passes", steps: [{ input: { text: "yes", at: 1 }, acts: ["Great."], note: "x" }] };
    localStorage.setItem(legacyKey(7), JSON.stringify([extra, { name: "half" }, 5, null]));
    const { tests, importError } = await loadTests(srv.api, 7);
    expect(importError).toBeNull();
    expect(tests).toEqual([{ id: 1, name: "Says yes", seed: 3, start: ["Ready?"], steps: [{ input: { text: "yes" }, acts: ["Great."] }] }]);
    expect(localStorage.getItem(legacyKey(7))).toBeNull();
  });

  it("clears a list that is not JSON", async () => {
    const srv = fakeServer();
    localStorage.setItem(legacyKey(7), "{not json");
    expect(await loadTests(srv.api, 7)).toEqual({ tests: [], importError: null });
    expect(localStorage.getItem(legacyKey(7))).toBeNull();
    expect(srv.calls).toEqual(["GET", "GET"]);
  });
});

describe("saving a test", () => {
  it("creates a new name and replaces a known one in place", async () => {
    const srv = fakeServer();
    const made = await saveTest(srv.api, 7, [], yes);
    const other = await saveTest(srv.api, 7, [made], no);
    const again = await saveTest(srv.api, 7, [made, other], { ...yes, seed: 9 });
    expect(again.id).toBe(made.id);
    expect(srv.rows.map((r) => [r.id, r.name, r.seed])).toEqual([[1, "Says yes", 9], [2, "Says no", 0]]);
  });

  it("replaces a test of that name another browser saved meanwhile", async () => {
    const srv = fakeServer();
    await srv.api.createTest(7, { ...no, name: "Says yes" });
    const stored = await saveTest(srv.api, 7, [], yes);
    expect(stored.id).toBe(1);
    expect(srv.rows.map(conversation)).toEqual([conversation(yes)]);
  });

  it("reports a failure", async () => {
    const srv = fakeServer();
    srv.failures.set("POST Says yes", 500);
    await expect(saveTest(srv.api, 7, [], yes)).rejects.toThrow("failed with 500");
    expect(srv.rows).toEqual([]);
  });
});

describe("replaying a test", () => {
  /** A session server whose bot answers each input from `script` (acts with their statements). */
  function bot(script: Record<string, { payload: string; pointer: string }[]>, endAfter?: string) {
    let ended = false;
    const fetch = async (url: string, init?: RequestInit): Promise<Response> => {
      const method = init?.method ?? "GET";
      if (method === "DELETE") return new Response(null, { status: 204 });
      if (url.startsWith("/api/sessions?") || url === "/api/sessions") {
        return new Response(JSON.stringify({ id: "s1", status: "suspended", events: [{ type: "act", seq: 0, payload: "Which size?", pointer: "/main/@do/0" }] }), { status: 201 });
      }
      const text = (JSON.parse(init!.body as string) as { text: string }).text;
      if (ended) return new Response(JSON.stringify({ errors: [{ pointer: "", message: "the session has ended", code: "session_ended" }] }), { status: 409 });
      if (text === endAfter) ended = true;
      return new Response(JSON.stringify({ status: "suspended", events: (script[text] ?? []).map((a, i) => ({ type: "act", seq: i + 1, ...a })) }));
    };
    return new ApiClient({ fetch });
  }
  const t: TestTranscript = {
    name: "large", seed: 0, start: ["Which size?"],
    steps: [{ input: { text: "large" }, acts: ["Milk?"] }, { input: { text: "no" }, acts: ["One large, no milk.", "Bye."] }, { input: { text: "thanks" }, acts: ["You're welcome."] }],
  };
  it("names the statement behind the first differing act and records the whole new output", async () => {
    const api = bot({
      large: [{ payload: "Milk?", pointer: "/main/@do/1" }],
      no: [{ payload: "One large, no milk.", pointer: "/main/@do/2" }, { payload: "Goodbye!", pointer: "/main/@do/3" }],
      thanks: [{ payload: "You're welcome.", pointer: "/main/@do/4" }],
    });
    const o = await replay(api, { document: {} }, t);
    expect(o).toMatchObject({ passed: false, at: 1, pointer: "/main/@do/3", actual: ["One large, no milk.", "Goodbye!"] });
    expect(o.run).toEqual({
      start: ["Which size?"],
      steps: [{ input: { text: "large" }, acts: ["Milk?"] }, { input: { text: "no" }, acts: ["One large, no milk.", "Goodbye!"] }, { input: { text: "thanks" }, acts: ["You're welcome."] }],
      stoppedEarly: null,
    });
  });
  it("keeps the new output up to where the new conversation ended", async () => {
    const api = bot({ large: [{ payload: "Bye.", pointer: "/main/@do/9" }] }, "large");
    const o = await replay(api, { document: {} }, t);
    expect(o).toMatchObject({ passed: false, at: 0, pointer: "/main/@do/9" });
    expect(o.run?.steps).toHaveLength(1);
    expect(o.run?.stoppedEarly).toBe("the session has ended");
  });
});
