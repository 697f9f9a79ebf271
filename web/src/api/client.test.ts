import { ApiClient, ApiError } from "./client";

function fakeFetch(status: number, body: unknown, seen: { url?: string; init?: RequestInit } = {}) {
  return async (url: string, init?: RequestInit) => {
    seen.url = url;
    seen.init = init;
    return new Response(JSON.stringify(body), { status });
  };
}

describe("API client", () => {
  it("sends the bearer token and JSON body", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ baseUrl: "http://x/", token: "t0k", fetch: fakeFetch(201, { id: 1, name: "n", version: 1 }, seen) });
    const created = await api.createPolicy("n", { "@act": "`hi`" });
    expect(created.id).toBe(1);
    expect(seen.url).toBe("http://x/api/policies");
    expect((seen.init!.headers as Record<string, string>).Authorization).toBe("Bearer t0k");
    expect(JSON.parse(seen.init!.body as string)).toEqual({ name: "n", document: { "@act": "`hi`" } });
  });
  it("uploads a transcript set's files as they are, one part each", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ token: "t0k", fetch: fakeFetch(201, { id: 3 }, seen) });
    const log = '{"id": "a", "turns": []}\n{"id": "b", "turns": []}\n';
    const tsv = "speaker\tintent\ttext\nuser\t\thi\n";
    const files = [{ name: "log.jsonl", data: new Blob([log]) }, { name: "c.tsv", data: new Blob([tsv]) }];
    expect((await api.uploadTranscripts("logs", files)).id).toBe(3);
    expect(seen.url).toBe("/api/transcripts");
    const headers = seen.init!.headers as Record<string, string>;
    expect(headers["Content-Type"]).toBeUndefined();
    expect(headers.Authorization).toBe("Bearer t0k");
    const form = seen.init!.body as FormData;
    expect(form.get("name")).toBe("logs");
    const parts = form.getAll("files") as File[];
    expect(parts.map((f) => f.name)).toEqual(["log.jsonl", "c.tsv"]);
    expect(await Promise.all(parts.map((f) => f.text()))).toEqual([log, tsv]);
  });
  it("turns a 422 into an error carrying the issues", async () => {
    const api = new ApiClient({ fetch: fakeFetch(422, { errors: [{ pointer: "/main", message: "bad" }] }) });
    const err = await api.createPolicy("n", {}).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.status).toBe(422);
    expect(err.issues).toEqual([{ pointer: "/main", message: "bad" }]);
  });
  it("says how many errors a cut list left out", async () => {
    const errors = [{ pointer: "", message: "a.tsv:2: bad", code: "bad_transcript" }];
    const api = new ApiClient({ fetch: fakeFetch(422, { errors, error_count: 150000 }) });
    const err = await api.validate({}).catch((e) => e);
    expect(err.message).toBe("a.tsv:2: bad (and 149999 more)");
    expect(err.issues).toEqual(errors);
  });
  it("explains FastAPI's own shape errors by pointer", async () => {
    const api = new ApiClient({ fetch: fakeFetch(422, { detail: [{ loc: ["body", "document"], msg: "Field required" }] }) });
    const err = await api.validate({}).catch((e) => e);
    expect(err.issues[0]).toEqual({ pointer: "/document", message: "Field required" });
  });
  it("accepts lists wrapped in an object", async () => {
    const api = new ApiClient({ fetch: fakeFetch(200, { policies: [{ id: 2, name: "a", version: 3 }] }) });
    expect((await api.listPolicies())[0].version).toBe(3);
  });
  it("starts a session on an unsaved draft, or on a stored version", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ fetch: fakeFetch(201, { id: "s1", status: "idle", events: [] }, seen) });
    await api.startSession({ document: { "@act": "`hi`" } }, { seed: 4, ack: true });
    expect(JSON.parse(seen.init!.body as string)).toEqual({ document: { "@act": "`hi`" }, seed: 4, ack: true });
    await api.startSession({ policyId: 7, version: 2 });
    expect(JSON.parse(seen.init!.body as string)).toEqual({ policy_id: 7, version: 2 });
  });
  it("stores a policy's test with only the fields the server takes", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ fetch: fakeFetch(200, { id: 4 }, seen) });
    const t = { id: 4, name: "t", seed: 1, start: ["hi"], steps: [{ input: { text: "yes" }, acts: ["ok"] }], outcome: "x" };
    await api.replaceTest(7, 4, t);
    expect(seen.url).toBe("/api/policies/7/tests/4");
    expect(seen.init!.method).toBe("PUT");
    expect(JSON.parse(seen.init!.body as string)).toEqual({ name: "t", seed: 1, start: ["hi"], steps: [{ input: { text: "yes" }, acts: ["ok"] }] });
    await api.deleteTest(7, 4);
    expect([seen.init!.method, seen.url]).toEqual(["DELETE", "/api/policies/7/tests/4"]);
  });
  it("keeps a compile error's line and column", async () => {
    const api = new ApiClient({ fetch: fakeFetch(422, { errors: [{ pointer: "", message: "expected 'end'", line: 3, column: 5, code: "syntax" }] }) });
    const err = await api.compileText("Action (x)\n", "a.dmpl").catch((e) => e);
    expect(err.issues[0]).toMatchObject({ line: 3, column: 5, message: "expected 'end'" });
  });
  it("names the text syntax only when it is DMS", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ fetch: fakeFetch(200, { document: {}, text: "" }, seen) });
    await api.compileText('act "hi"', "a.dms", "dms");
    expect(JSON.parse(seen.init!.body as string)).toEqual({ text: 'act "hi"', source: "a.dms", syntax: "dms" });
    await api.compileText("Action\n");
    expect(JSON.parse(seen.init!.body as string)).toEqual({ text: "Action\n" });
    await api.formatDocument({ "@act": 1 }, "dms");
    expect([seen.url, JSON.parse(seen.init!.body as string)]).toEqual(["/api/format", { document: { "@act": 1 }, syntax: "dms" }]);
  });
  it("follows a synthesis job's event stream", async () => {
    const frames = ['data: {"id":"j","status":"running","progress":0.5,"best_costs":[3]}\n\n', ': keep-alive\n\n', 'data: {"id":"j","status":"done","progress":1,"best_costs":[3,2]}\n\n'];
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({
      token: "t",
      fetch: async (url, init) => {
        seen.url = url;
        seen.init = init;
        return new Response(frames.join(""), { status: 200, headers: { "Content-Type": "text/event-stream" } });
      },
    });
    const jobs: string[] = [];
    await api.streamSynthesis("j", (j) => jobs.push(`${j.status}:${j.best_costs?.join(",")}`));
    expect(jobs).toEqual(["running:3", "done:3,2"]);
    expect(seen.url).toBe("/api/synthesis/j/stream");
    expect((seen.init!.headers as Record<string, string>).Authorization).toBe("Bearer t");
  });
  it("reports a stream the server refuses", async () => {
    const api = new ApiClient({ fetch: fakeFetch(404, { detail: "no such synthesis job" }) });
    const err = await api.streamSynthesis("x", () => undefined).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.message).toBe("no such synthesis job");
  });
});
