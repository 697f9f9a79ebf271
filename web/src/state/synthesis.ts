/** Following a synthesis job: its live stream, with polling when the stream is cut short. */
import type { ApiClient } from "../api/client";
import type { SynthesisJob } from "../api/types";

const FINISHED = new Set(["done", "failed", "cancelled", "interrupted"]);

export function isFinished(status: string): boolean {
  return FINISHED.has(status);
}

function sleep(ms: number, signal?: AbortSignal): Promise<void> {
  return new Promise((resolve, reject) => {
    if (signal?.aborted) return reject(signal.reason);
    const t = setTimeout(resolve, ms);
    signal?.addEventListener("abort", () => {
      clearTimeout(t);
      reject(signal.reason);
    }, { once: true });
  });
}

/**
 * Report every state of job `id` until it finishes: from the server-sent event stream, then by
 * polling every `pollMs` when the stream ends (or fails) before the job has.
 */
export async function followJob(
  api: ApiClient,
  id: SynthesisJob["id"],
  onJob: (job: SynthesisJob) => void,
  signal?: AbortSignal,
  pollMs = 700,
): Promise<SynthesisJob> {
  let last: SynthesisJob | null = null;
  const see = (job: SynthesisJob) => {
    last = job;
    onJob(job);
  };
  try {
    await api.streamSynthesis(id, see, signal);
  } catch (e) {
    if (signal?.aborted) throw e;
    // The stream is a convenience: polling gives the same objects.
  }
  for (;;) {
    const seen = last as SynthesisJob | null;
    if (seen && isFinished(seen.status)) return seen;
    if (seen) await sleep(pollMs, signal);
    const job = await api.getSynthesis(id, signal);
    see(job);
    if (isFinished(job.status)) return job;
  }
}

/** Points of a line plot of the best cost so far, `width` × `height` with `pad` inside. */
export function costPoints(costs: number[], width: number, height: number, pad = 6): [number, number][] {
  const finite = costs.filter((c) => Number.isFinite(c));
  if (finite.length === 0) return [];
  const max = Math.max(...finite);
  const min = Math.min(...finite);
  const span = max - min;
  const step = costs.length > 1 ? (width - 2 * pad) / (costs.length - 1) : 0;
  const out: [number, number][] = [];
  costs.forEach((c, i) => {
    if (!Number.isFinite(c)) return;
    // A flat line (one cost so far, or no progress) sits mid-height.
    const y = span === 0 ? 0.5 : 1 - (c - min) / span;
    out.push([pad + i * step, pad + y * (height - 2 * pad)]);
  });
  return out;
}
