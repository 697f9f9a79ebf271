/** A small typed client for the DMPL server's public API. */
import type {
  Issue,
  Json,
  JsonObject,
  PolicyDetail,
  PolicyRef,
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
  WhoAmI,
} from "./types";
import { readSse } from "./sse";

/** The text syntaxes the server compiles and formats: the dissertation's appendix A, or DMS. */
export type TextSyntax = "appendix-a" | "dms";

/** What a session runs: a stored policy version (the latest when omitted) or an unsaved document. */
export type SessionTarget = { policyId: PolicyRef; version?: number } | { document: Json };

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
  /** Who saves (history names them) when the token carries no display name. */
  author?: string | null;
  fetch?: Fetch;
}

function messageOf(status: number, body: unknown): { message: string; issues: Issue[] } {
  if (body && typeof body === "object") {
    const b = body as Record<string, unknown>;
    if (Array.isArray(b.errors)) {
      const issues = b.errors as Issue[];
      const message = issues.map((i) => i.message).join("; ") || `HTTP ${status}`;
      // The server cuts long lists (ErrorBody.error_count): say how many were left out.
      const count = typeof b.error_count === "number" ? b.error_count : issues.length;
      const more = count > issues.length ? ` (and ${count - issues.length} more)` : "";
      return { message: message + more, issues };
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
  /** Sent with every save as `author`; the server prefers the token's own display name. */
  author: string | null;
  private readonly fetchFn: Fetch;

  constructor(options: ClientOptions = {}) {
    this.baseUrl = (options.baseUrl ?? "").replace(/\/$/, "");
    this.token = options.token ?? null;
    this.author = options.author ?? null;
    this.fetchFn = options.fetch ?? ((input, init) => fetch(input, init));
  }

  async request<T>(method: string, path: string, body?: unknown, signal?: AbortSignal): Promise<T> {
    const headers: Record<string, string> = { Accept: "application/json" };
    // A form's content type (with its boundary) is the browser's to write.
    const form = body instanceof FormData;
    if (body !== undefined && !form) headers["Content-Type"] = "application/json";
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const response = await this.fetchFn(this.baseUrl + path, {
      method,
      headers,
      body: body === undefined ? undefined : form ? body : JSON.stringify(body),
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

  /** Store a transcript set: the files go as they are, one part each of a multipart form, which
   * the server spools to disk and reads one at a time (a JSON Lines file a line at a time),
   * saying every problem by file and line; so the studio never holds a large set parsed. */
  uploadTranscripts(name: string, files: { name: string; data: Blob }[]): Promise<{ id: number | string }> {
    const form = new FormData();
    form.append("name", name);
    for (const f of files) form.append("files", f.data, f.name);
    return this.request<{ id: number | string }>("POST", "/api/transcripts", form);
  }

  listPolicies(): Promise<PolicySummary[]> {
    return this.request<PolicySummary[] | { policies: PolicySummary[] }>("GET", "/api/policies").then(
      (r) => (Array.isArray(r) ? r : r.policies),
    );
  }
  /** Make a policy public (the chat widget may use it without the token) or private again. */
  setPublic(id: PolicyRef, open: boolean): Promise<PolicySummary> {
    return this.request("PATCH", `/api/policies/${id}`, { public: open });
  }
  /** Delete a policy with its versions, saved tests and conversations. */
  deletePolicy(id: PolicyRef): Promise<unknown> {
    return this.request("DELETE", `/api/policies/${id}`);
  }
  getPolicy(id: PolicyRef): Promise<PolicyDetail> {
    return this.request("GET", `/api/policies/${id}`);
  }
  createPolicy(name: string, document: Json): Promise<PolicySummary> {
    const body: Record<string, Json> = { name, document };
    if (this.author) body.author = this.author;
    return this.request("POST", "/api/policies", body);
  }
  savePolicy(id: PolicyRef, document: Json, message?: string): Promise<PolicySummary> {
    const body: Record<string, Json> = { document };
    if (message) body.message = message;
    if (this.author) body.author = this.author;
    return this.request("PUT", `/api/policies/${id}`, body);
  }
  /** The display name the token carries (null: the studio asks the writer once). */
  whoami(): Promise<WhoAmI> {
    return this.request("GET", "/api/whoami");
  }
  listVersions(id: PolicyRef): Promise<VersionSummary[]> {
    return this.request<VersionSummary[] | { versions: VersionSummary[] }>(
      "GET",
      `/api/policies/${id}/versions`,
    ).then((r) => (Array.isArray(r) ? r : r.versions));
  }
  getVersion(id: PolicyRef, n: number): Promise<VersionDetail> {
    return this.request("GET", `/api/policies/${id}/versions/${n}`);
  }
  /** The policy's saved test conversations, oldest first. */
  listTests(policyId: PolicyRef): Promise<PolicyTest[]> {
    return this.request("GET", `/api/policies/${policyId}/tests`);
  }
  /** Store a new test; a name the policy already has is a 409. */
  createTest(policyId: PolicyRef, test: PolicyTestBody): Promise<PolicyTest> {
    return this.request("POST", `/api/policies/${policyId}/tests`, testBody(test));
  }
  /** Replace a stored test (name, seed and conversation). */
  replaceTest(policyId: PolicyRef, testId: PolicyTest["id"] | string, test: PolicyTestBody): Promise<PolicyTest> {
    return this.request("PUT", `/api/policies/${policyId}/tests/${testId}`, testBody(test));
  }
  deleteTest(policyId: PolicyRef, testId: PolicyTest["id"] | string): Promise<unknown> {
    return this.request("DELETE", `/api/policies/${policyId}/tests/${testId}`);
  }
  /**
   * The policy's saved tests as transcripts, oldest first (one per test that has a turn): the
   * file `dmpl evaluate` and "Learn from transcripts" read.
   */
  testTranscripts(policyId: PolicyRef): Promise<TranscriptJson[]> {
    return this.request("GET", `/api/policies/${policyId}/tests/transcripts`);
  }
  /**
   * Compile a text file (appendix A, or DMS, the W3C Dialogue Manager Script) to a document; a
   * 422 carries errors by line and column.
   */
  compileText(text: string, source?: string, syntax: TextSyntax = "appendix-a"): Promise<{ document: Json }> {
    const body: Record<string, Json> = { text };
    if (source) body.source = source;
    if (syntax !== "appendix-a") body.syntax = syntax;
    return this.request("POST", "/api/compile", body);
  }
  /** The document as text (appendix A or DMS); a 422 when the document does not fit that syntax. */
  formatDocument(document: Json, syntax: TextSyntax = "appendix-a"): Promise<{ text: string }> {
    return this.request("POST", "/api/format", syntax === "appendix-a" ? { document } : { document, syntax });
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
  getSynthesis(id: SynthesisJob["id"] | string, signal?: AbortSignal): Promise<SynthesisJob> {
    return this.request("GET", `/api/synthesis/${id}`, undefined, signal);
  }
  /** Score an edit of a job's learned policy beside the policy as learned. */
  rescore(id: SynthesisJob["id"] | string, document: Json): Promise<Rescore> {
    return this.request("POST", `/api/synthesis/${id}/rescore`, { document });
  }
  cancelSynthesis(id: SynthesisJob["id"] | string): Promise<unknown> {
    return this.request("DELETE", `/api/synthesis/${id}`);
  }
  /** Follow a synthesis job's server-sent events until the stream ends; each message is the job. */
  async streamSynthesis(id: SynthesisJob["id"] | string, onJob: (job: SynthesisJob) => void, signal?: AbortSignal): Promise<void> {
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
