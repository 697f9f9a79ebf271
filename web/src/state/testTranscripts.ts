/** A policy's saved tests as one transcript file, for `dmpl evaluate` or "Learn from transcripts". */
import type { ApiClient } from "../api/client";
import type { PolicyRef } from "../api/types";

/** `<policy name>-tests.json`; characters that file systems refuse (and control characters) become `_`. */
export function transcriptsFileName(policyName: string): string {
  const safe = policyName.replace(/[\\/:*?"<>|\u0000-\u001f\u007f]/g, "_").trim();
  return `${safe || "policy"}-tests.json`;
}

export interface TranscriptsFile {
  filename: string;
  /** The file's content: the server's transcripts as a JSON array, pretty-printed. */
  text: string;
  count: number;
}

/**
 * The file of the policy's tests as the server has them now (another browser may have saved
 * some), named after the policy's current name; `null` when no test has a turn to write (an
 * empty list is not a transcript file the importers take).
 */
export async function testTranscriptsFile(api: ApiClient, policyId: PolicyRef): Promise<TranscriptsFile | null> {
  const [transcripts, policy] = await Promise.all([api.testTranscripts(policyId), api.getPolicy(policyId)]);
  if (transcripts.length === 0) return null;
  return { filename: transcriptsFileName(policy.name), text: JSON.stringify(transcripts, null, 2) + "\n", count: transcripts.length };
}
