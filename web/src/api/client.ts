/** A small typed client for the DMPL server's public API. */
import type {
  Issue,
  Json,
  JsonObject,
  PolicyDetail,
  PolicySummary,
  Rescore,
  PolicyTest,
  PolicyTestBody,
  SessionDetail,
  SessionEvent,
  SynthesisJob,
  TranscriptJson,
  TurnResult,
  ValidationReport,
  VersionDetail,
  VersionSummary,
} from "./types";
import { readSse } from "./sse";

/** What a session runs: a stored policy version (the latest when omitted) or an unsaved document. */
export type SessionTarget = { policyId: PolicySummary["id"]; version?: number } | { document: Json };

/** An HTTP error from the server, with its status and (for 422) the issues it named. */
export class ApiError extends Error {
  readonly status: number;
  readonly issues: Issue[];
  readonly body: unknown;

  constructor(status: number, message: string, issues: Issue[], body: unknown) {
    super(message);
    this.name = "ApiError";
    this.status = status;
    this.issues = issues;
    this.body = body;
  }
}

type Fetch = (input: string, init?: RequestInit) => Promise<Response>;

export interface ClientOptions {
  baseUrl?: string;
  token?: string | null;
  fetch?: Fetch;
}

function messageOf(status: number, body: unknown): { message: string; issues: Issue[] } {
  if (body && typeof body === "object") {
    const b = body as Record<string, unknown>;
    if (Array.isArray(b.errors)) {
      const issues = b.errors as Issue[];
      return { message: issues.map((i) => i.message).join("; ") || `HTTP ${status}`, issues };
    }
    if (typeof b.detail === "string") return { message: b.detail, issues: [] };
    if (Array.isArray(b.detail)) {
      // FastAPI's own request validation: [{loc, msg}].
      const issues = (b.detail as { loc?: unknown[]; msg?: string }[]).map((d) => ({
        pointer: "/" + (d.loc ?? []).slice(1).join("/"),
        message: d.msg ?? "invalid",
      }));
      return { message: issues.map((i) => i.message).join("; "), issues };
    }
    if (typeof b.message === "string") return { message: b.message, issues: [] };
  }
  const fallback: Record<number, string> = {
    401: "The server did not accept the access token.",
    404: "Not found.",
    409: "That is not possible in the current state.",
    413: "The document is too large for the server.",
    429: "Too many requests; wait a moment.",
  };
  return { message: fallback[status] ?? `The server answered ${status}.`, issues: [] };
}

/** Only the fields the server takes (it refuses unknown ones), whatever else the object carries. */
function testBody(t: PolicyTestBody): PolicyTestBody {
  return { name: t.name, seed: t.seed, start: t.start, steps: t.steps.map((s) => ({ input: s.input, acts: s.acts })) };
}

export class ApiClient {
  readonly baseUrl: string;
  token: string | null;
  private readonly fetchFn: Fetch;

  constructor(options: ClientOptions = {}) {
    this.baseUrl = (options.baseUrl ?? "").replace(/\/$/, "");
    this.token = options.token ?? null;
    this.fetchFn = options.fetch ?? ((input, init) => fetch(input, init));
  }

  async request<T>(method: string, path: string, body?: unknown, signal?: AbortSignal): Promise<T> {
    const headers: Record<string, string> = { Accept: "application/json" };
    if (body !== undefined) headers["Content-Type"] = "application/json";
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const response = await this.fetchFn(this.baseUrl + path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      signal,
    });
    const text = await response.text();
    let parsed: unknown = null;
    if (text) {
      try {
        parsed = JSON.parse(text);
      } catch {
        parsed = text;
      }
    }
    if (!response.ok) {
      const { message, issues } = messageOf(response.status, parsed);
      throw new ApiError(response.status, message, issues, parsed);
    }
    return parsed as T;
  }

  listPolicies(): Promise<PolicySummary[]> {
    return this.request<PolicySummary[] | { policies: PolicySummary[] }>("GET", "/api/policies").then(
      (r) => (Array.isArray(r) ? r : r.policies),
    );
  }
  getPolicy(id: PolicySummary["id"]): Promise<PolicyDetail> {
    return this.request("GET", `/api/policies/${id}`);
  }
  createPolicy(name: string, document: Json): Promise<PolicySummary> {
    return this.request("POST", "/api/policies", { name, document });
  }
  savePolicy(id: PolicySummary["id"], document: Json, message?: string): Promise<PolicySummary> {
    const body: Record<string, Json> = { document };
    if (message) body.message = message;
    return this.request("PUT", `/api/policies/${id}`, body);
  }
  listVersions(id: PolicySummary["id"]): Promise<VersionSummary[]> {
    return this.request<VersionSummary[] | { versions: VersionSummary[] }>(
      "GET",
      `/api/policies/${id}/versions`,
    ).then((r) => (Array.isArray(r) ? r : r.versions));
  }
  getVersion(id: PolicySummary["id"], n: number): Promise<VersionDetail> {
    return this.request("GET", `/api/policies/${id}/versions/${n}`);
  }
  /** The policy's saved test conversations, oldest first. */
  listTests(policyId: PolicySummary["id"]): Promise<PolicyTest[]> {
    return this.request("GET", `/api/policies/${policyId}/tests`);
  }
  /** Store a new test; a name the policy already has is a 409. */
  createTest(policyId: PolicySummary["id"], test: PolicyTestBody): Promise<PolicyTest> {
    return this.request("POST", `/api/policies/${policyId}/tests`, testBody(test));
  }
  /** Replace a stored test (name, seed and conversation). */
  replaceTest(policyId: PolicySummary["id"], testId: PolicyTest["id"], test: PolicyTestBody): Promise<PolicyTest> {
    return this.request("PUT", `/api/policies/${policyId}/tests/${testId}`, testBody(test));
  }
  deleteTest(policyId: PolicySummary["id"], testId: PolicyTest["id"]): Promise<unknown> {
    return this.request("DELETE", `/api/policies/${policyId}/tests/${testId}`);
  }
  /**
   * The policy's saved tests as transcripts, oldest first (one per test that has a turn): the
   * file `dmpl evaluate` and "Learn from transcripts" read.
   */
  testTranscripts(policyId: PolicySummary["id"]): Promise<TranscriptJson[]> {
    return this.request("GET", `/api/policies/${policyId}/tests/transcripts`);
  }
  /** Compile an appendix A text file to a document; a 422 carries errors by line and column. */
  compileText(text: string, source?: string): Promise<{ document: Json }> {
    const body: Record<string, Json> = { text };
    if (source) body.source = source;
    return this.request("POST", "/api/compile", body);
  }
  /** The appendix A text of a document; a 422 when the document does not fit the text syntax. */
  formatDocument(document: Json): Promise<{ text: string }> {
    return this.request("POST", "/api/format", { document });
  }
  validate(document: Json, signal?: AbortSignal): Promise<ValidationReport> {
    return this.request("POST", "/api/validate", { document }, signal);
  }

  /**
   * Start a session on a stored version or on an unsaved draft (`document`); with `ack`, acts stay
   * pending until acknowledged (so input can cut them off).
   */
  startSession(target: SessionTarget, options: { seed?: number; ack?: boolean } = {}): Promise<TurnResult & { id: string }> {
    const body: Record<string, Json> = {};
    if ("document" in target) body.document = target.document;
    else {
      body.policy_id = target.policyId;
      if (target.version !== undefined) body.version = target.version;
    }
    if (options.seed !== undefined) body.seed = options.seed;
    if (options.ack) body.ack = true;
    return this.request("POST", "/api/sessions", body);
  }
  sendInput(sessionId: string, input: { text?: string; intent?: string; event?: string }): Promise<TurnResult> {
    return this.request("POST", `/api/sessions/${sessionId}/input`, input);
  }
  getSession(sessionId: string): Promise<SessionDetail> {
    return this.request("GET", `/api/sessions/${sessionId}`);
  }
  sessionEvents(sessionId: string, after?: number): Promise<SessionEvent[]> {
    const q = after === undefined ? "" : `?after=${after}`;
    return this.request<SessionEvent[] | { events: SessionEvent[] }>(
      "GET",
      `/api/sessions/${sessionId}/events${q}`,
    ).then((r) => (Array.isArray(r) ? r : r.events));
  }
  ack(sessionId: string, seq: number): Promise<unknown> {
    return this.request("POST", `/api/sessions/${sessionId}/ack`, { seq });
  }
  endSession(sessionId: string): Promise<unknown> {
    return this.request("DELETE", `/api/sessions/${sessionId}`);
  }

  startSynthesis(body: { transcript_set_id: number | string; test_set_id?: number | string; seed?: number; options?: JsonObject; base?: { policy_id: number; version?: number } }): Promise<SynthesisJob> {
    return this.request("POST", "/api/synthesis", body as unknown as Json);
  }
  listSynthesis(): Promise<SynthesisJob[]> {
    return this.request<SynthesisJob[] | { jobs: SynthesisJob[] }>("GET", "/api/synthesis").then((r) => (Array.isArray(r) ? r : r.jobs));
  }
  getSynthesis(id: SynthesisJob["id"], signal?: AbortSignal): Promise<SynthesisJob> {
    return this.request("GET", `/api/synthesis/${id}`, undefined, signal);
  }
  /** Score an edit of a job's learned policy beside the policy as learned. */
  rescore(id: SynthesisJob["id"], document: Json): Promise<Rescore> {
    return this.request("POST", `/api/synthesis/${id}/rescore`, { document });
  }
  cancelSynthesis(id: SynthesisJob["id"]): Promise<unknown> {
    return this.request("DELETE", `/api/synthesis/${id}`);
  }
  /** Follow a synthesis job's server-sent events until the stream ends; each message is the job. */
  async streamSynthesis(id: SynthesisJob["id"], onJob: (job: SynthesisJob) => void, signal?: AbortSignal): Promise<void> {
    const headers: Record<string, string> = { Accept: "text/event-stream" };
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const response = await this.fetchFn(`${this.baseUrl}/api/synthesis/${id}/stream`, { headers, signal });
    if (!response.ok) {
      const text = await response.text();
      let parsed: unknown = text;
      try {
        parsed = JSON.parse(text);
      } catch {
        // not JSON: keep the text
      }
      const { message, issues } = messageOf(response.status, parsed);
      throw new ApiError(response.status, message, issues, parsed);
    }
    await readSse(response, (m) => {
      if (m.event !== "message" || !m.data) return;
      try {
        onJob(JSON.parse(m.data) as SynthesisJob);
      } catch {
        // A message that is not a job (a keep-alive with data) is not ours to show.
      }
    });
  }
}
