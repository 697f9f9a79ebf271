/**
 * Readable names for the DMPL server's API shapes.
 *
 * The shapes are GENERATED: `./schema.ts` is written by openapi-typescript from `./openapi.json`,
 * the server's OpenAPI document as `dmpl openapi` prints it. After changing a route or a response
 * model, run `npm run gen:api` (in web/); never edit those two files by hand (a test fails when
 * they are stale). This module only names the generated shapes and narrows the few places where
 * the API is open on purpose: JSON values (`unknown` in the schema), log entries by `type`, and
 * the plan explanations inside them.
 */
import type { components } from "./schema";
import type { Turn } from "../dmpl/transcripts";

type Schemas = components["schemas"];

export type Json = null | boolean | number | string | Json[] | { [key: string]: Json };
export type JsonObject = { [key: string]: Json };

/** The one error shape of every 4xx/5xx answer: `{errors: [...], error_count?}`. */
export type ErrorBody = Schemas["ErrorBody"];
export type ErrorItem = Schemas["ErrorItem"];
/** A validation error or warning of a document, as the server reports it. */
export type ApiIssue = Schemas["Issue"];

/** An issue as the studio shows it: the server's (validation or request error) or its own. */
export type Issue = Pick<ApiIssue, "pointer" | "message"> &
  Partial<Pick<ApiIssue, "code" | "suggestion">> & { severity?: "error" | "warning" };

export type ValidationReport = Schemas["ValidationReport"];

export type PolicySummary = Schemas["PolicySummary"];
/** A policy's id in a URL: the studio keeps some as the strings it read from one. */
export type PolicyRef = PolicySummary["id"] | string;
export type PolicySaved = Schemas["PolicySaved"];
export type PolicyDetail = Schemas["PolicyDetail"] & { document: Json };
export type VersionSummary = Schemas["VersionSummary"];
export type VersionDetail = Schemas["VersionDetail"] & { document: Json };

/** `GET /api/whoami`: the display name the caller's token carries, if any. */
export type WhoAmI = Schemas["WhoAmI"];

/** A generated shape without its open index signature (`Omit` and friends keep the named keys). */
type Named<T> = { [K in keyof T as string extends K ? never : K]: T[K] };

/** What the NLU made of a text input: the server always sends every field. */
export type Understood = Required<Named<Schemas["Understood"]>>;
/** A `nlu` trace entry: what the NLU understood of a text input (the trace shows it per turn). */
export type NluEntry = { type: "nlu"; text: string } & Understood;

/** A saved test conversation as sent to the server: seed, opening acts, each input and its acts. */
export type PolicyTestBody = Pick<Schemas["PolicyTestCreate"], "name" | "seed"> & {
  start: Json[];
  steps: { input: { text?: string; intent?: string; event?: string }; acts: Json[] }[];
};

/** A saved test conversation as the server keeps it (`/api/policies/{id}/tests`). */
export type PolicyTest = Pick<Schemas["PolicyTestPublic"], "id" | "policy_id" | "created_at" | "updated_at"> &
  PolicyTestBody & {
    /** Set when the stored row cannot be read (start and steps are then empty): why. */
    problem?: string | null;
  };

/** A transcript in the JSON form: what `dmpl evaluate` and "Learn from transcripts" read. */
export type TranscriptJson = Schemas["TranscriptOfTest"] & { meta: JsonObject; turns: Turn[] };
export type TranscriptSetSummary = Schemas["TranscriptSetSummary"];

export type SessionStatus = "suspended" | "idle" | "ended" | "running" | string;

/** Any entry of a session's log, as the schema gives it (`type` and the fields of that type). */
export type LogEntry = Schemas["LogEntry"];

export interface ActEvent {
  type: "act";
  seq: number;
  payload: Json;
  pointer?: string;
}
export interface CancelledEvent {
  type: "cancelled";
  seqs: number[];
}
export interface ErrorEvent {
  type: "error";
  code: string;
  pointer?: string | null;
  message: string;
}
export interface DiagnosticEvent {
  type: "diagnostic";
  code: string;
  pointer?: string | null;
  message?: string;
  [key: string]: Json | undefined;
}
export interface EndEvent {
  type: "end";
  result: Json;
}
/** Any other event the server adds (input records, plan explanations, ...). */
export interface OtherEvent {
  type: string;
  [key: string]: Json | undefined;
}
/** A log entry narrowed by its `type` (docs/server.md, "The log"). */
export type SessionEvent =
  | ActEvent
  | CancelledEvent
  | ErrorEvent
  | DiagnosticEvent
  | EndEvent
  | OtherEvent;

/** A turn's answer (`POST …/input`) or a start's (`POST /api/sessions`), its entries narrowed. */
export type TurnResult = Pick<Schemas["TurnAnswer"], "status"> &
  Partial<Pick<Schemas["TurnAnswer"], "outcome" | "input_id">> & {
    id?: string;
    /** What the NLU understood of a text input (null when the input named its intent). */
    understood?: Understood | null;
    events: SessionEvent[];
  };
export type SessionStarted = Schemas["SessionStarted"] & { events: SessionEvent[] };

export type SessionDetail = Schemas["SessionDetail"] & { variables: JsonObject; path: string[] };
export type SessionSummary = Schemas["SessionSummary"];
export type EventsPage = Schemas["EventsPage"] & { events: SessionEvent[] };

/** One branch a planning fork weighed (semantics §6.3; `value` is "-inf" when it reaches nothing). */
export interface PlanBranch {
  index: number;
  pointer: string;
  value: number | string | null;
  utility?: number | string | null;
  passes?: number | null;
  handler?: boolean;
  outcome?: string | null;
  error?: string | null;
  acts?: Json[];
  gains?: { rule: string; pointer?: string | null; delta: number }[];
}

/** A plan or replan trace entry: why a planning fork chose what it chose. */
export interface PlanEntry {
  type: "plan" | "replan";
  pointer: string;
  reason?: string;
  /** A re-plan that switched without weighing: the earlier branch applies, or it handles the input. */
  switch?: "first_eligible" | "handler";
  recorded?: number;
  /** Set on a re-plan caused by input while acts were still being delivered. */
  barge_in?: boolean;
  chosen?: number | null;
  branches?: PlanBranch[];
  horizon?: number;
  continuing?: PlanBranch;
  [key: string]: unknown;
}

/** A compile error of the appendix A text syntax, by line and column. */
export type CompileError = Issue & Partial<Pick<ErrorItem, "line" | "column">>;

export type SynthesisStatus = "queued" | "running" | "done" | "failed" | "cancelled" | "interrupted";

export interface SynthesisScore {
  name: string;
  synthesized: number;
  baseline: number;
}

/** `POST /api/synthesis/{id}/rescore`: the learned policy and an edit of it, scored alike. */
export type Rescore = Schemas["Rescore"];
export type RescoreMetric = Schemas["MetricChange"];
export type RescoreTranscript = Schemas["TranscriptChange"];

/** A synthesis job; `result` is narrowed to what a finished job holds. */
export type SynthesisJob = Schemas["Job"] & {
  status: SynthesisStatus | string;
  best_costs: number[];
  result: {
    policy_id: number;
    version?: number;
    report?: Json;
    scores?: SynthesisScore[];
  } | null;
};
