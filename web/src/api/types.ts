/** Shapes of the DMPL server's public API (issue 4), as the studio uses them. */
import type { Turn } from "../dmpl/transcripts";

export type Json = null | boolean | number | string | Json[] | { [key: string]: Json };
export type JsonObject = { [key: string]: Json };

export interface Issue {
  pointer: string;
  message: string;
  suggestion?: string | null;
  code?: string;
  severity?: "error" | "warning";
}

export interface ValidationReport {
  valid: boolean;
  errors: Issue[];
  warnings: Issue[];
}

export interface PolicySummary {
  id: number | string;
  name: string;
  version: number;
  updated_at?: string;
  created_at?: string;
}

export interface PolicyDetail extends PolicySummary {
  document: Json;
}

export interface VersionSummary {
  number: number;
  author?: string | null;
  created_at?: string | null;
  message?: string | null;
  content_hash?: string | null;
}

export interface VersionDetail extends VersionSummary {
  document: Json;
}

/** A saved test conversation as sent to the server: seed, opening acts, each input and its acts. */
export interface PolicyTestBody {
  name: string;
  seed: number;
  start: Json[];
  steps: { input: { text?: string; intent?: string }; acts: Json[] }[];
}

/** A saved test conversation as the server keeps it (`/api/policies/{id}/tests`). */
export interface PolicyTest extends PolicyTestBody {
  id: number;
  policy_id: number;
  created_at: string;
  updated_at: string;
  /** Set when the stored row cannot be read (start and steps are then empty): why. */
  problem?: string | null;
}

/** A transcript in the JSON form: what `dmpl evaluate` and "Learn from transcripts" read. */
export interface TranscriptJson {
  id: string;
  meta: JsonObject;
  turns: Turn[];
}

export type SessionStatus = "suspended" | "idle" | "ended" | "running" | string;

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
export type SessionEvent =
  | ActEvent
  | CancelledEvent
  | ErrorEvent
  | DiagnosticEvent
  | EndEvent
  | OtherEvent;

export interface TurnResult {
  id?: string;
  status: SessionStatus;
  events: SessionEvent[];
}

export interface SessionDetail {
  id: string;
  status: SessionStatus;
  variables?: JsonObject;
  policy_id?: number | string;
  version?: number;
  path?: string[];
  trace?: Json[];
}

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
  chosen?: number | null;
  branches?: PlanBranch[];
  horizon?: number;
  continuing?: PlanBranch;
  [key: string]: unknown;
}

/** A compile error of the appendix A text syntax, by line and column. */
export interface CompileError extends Issue {
  line?: number | null;
  column?: number | null;
}

export type SynthesisStatus = "queued" | "running" | "done" | "failed" | "cancelled" | "interrupted";

export interface SynthesisScore {
  name: string;
  synthesized: number;
  baseline: number;
}

export interface SynthesisJob {
  id: string | number;
  status: SynthesisStatus | string;
  progress?: number;
  best_costs?: number[];
  message?: string | null;
  /** Runs begun: a job whose worker died runs again, up to the server's limit. */
  attempts?: number;
  result?: {
    policy_id: number | string;
    version?: number;
    report?: Json;
    scores?: SynthesisScore[];
  } | null;
}
