import { useEffect, useId, useRef, useState } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { PolicySummary, SynthesisJob } from "../api/types";
import { go } from "../state/route";
import { followJob, isFinished } from "../state/synthesis";
import { CostPlot, ScoreChart } from "./charts";
import { TranscriptDrop, transcriptCount, type ReadFile } from "./TranscriptDrop";

const STATUS_WORDS: Record<string, string> = {
  queued: "Waiting to start…",
  running: "Searching for a policy…",
  done: "Done: a new policy was made.",
  failed: "Synthesis failed.",
  cancelled: "Cancelled.",
  interrupted: "Interrupted: the server stopped while it ran; start it again.",
};

const errorText = (e: unknown) => (e instanceof Error ? e.message : String(e));

/** Upload transcripts (to learn from, and optionally to test on), synthesize a policy, open it. */
export default function Learn() {
  const api = useApi();
  const [train, setTrain] = useState<ReadFile[]>([]);
  const [test, setTest] = useState<ReadFile[]>([]);
  const [uploaded, setUploaded] = useState<{ train: number | string; test: number | string | null } | null>(null);
  const [uploading, setUploading] = useState(false);
  const [seed, setSeed] = useState(0);
  const [name, setName] = useState("Learned policy");
  const [policies, setPolicies] = useState<PolicySummary[]>([]);
  const [baseId, setBaseId] = useState<number | null>(null);
  const [job, setJob] = useState<SynthesisJob | null>(null);
  const [error, setError] = useState<string | null>(null);
  const follow = useRef<AbortController | null>(null);
  const seedId = useId();
  const nameId = useId();
  const baseSelectId = useId();
  const synthBox = useRef<HTMLElement>(null);
  const resultBox = useRef<HTMLDivElement>(null);
  const jobId = job?.id;

  // Bring the progress into view when a job starts (the file lists above can be long).
  useEffect(() => {
    if (jobId !== undefined) synthBox.current?.scrollIntoView?.({ block: "start" });
  }, [jobId]);
  const done = job?.result ? job.id : undefined;
  useEffect(() => {
    if (done !== undefined) resultBox.current?.scrollIntoView?.({ block: "end" });
  }, [done]);

  useEffect(() => () => follow.current?.abort(), []);
  useEffect(() => {
    let live = true;
    api.listPolicies().then((list) => live && setPolicies(list), () => undefined);  // (the choice is optional)
    return () => { live = false; };
  }, [api]);

  const trainCount = transcriptCount(train);
  const testCount = transcriptCount(test);
  const problems = [...train, ...test].some((f) => f.problems.length > 0);
  const active = job !== null && !isFinished(job.status);

  const changeFiles = (set: (f: ReadFile[]) => void) => (files: ReadFile[]) => {
    set(files);
    setUploaded(null);
  };

  /** Store a transcript set; set names are unique, so a taken name gets a number. */
  const uploadSet = async (base: string, files: ReadFile[]): Promise<number | string> => {
    for (let n = 1; ; n++) {
      const name = n === 1 ? base : `${base} (${n})`;
      try {
        return (await api.uploadTranscripts(name, files)).id;
      } catch (e) {
        if (!(e instanceof ApiError && e.status === 409) || n >= 50) throw e;
      }
    }
  };

  const upload = async () => {
    setError(null);
    setUploading(true);
    // The synthesized policy is named after its training set.
    const base = name.trim() || "Learned policy";
    try {
      const a = await uploadSet(base, train);
      const b = testCount ? await uploadSet(`${base}: test conversations`, test) : null;
      setUploaded({ train: a, test: b });
    } catch (e) {
      setError(errorText(e));
    } finally {
      setUploading(false);
    }
  };

  const start = async () => {
    if (!uploaded) return;
    setError(null);
    follow.current?.abort();
    const controller = new AbortController();
    follow.current = controller;
    try {
      const body: { transcript_set_id: number | string; test_set_id?: number | string; seed: number; base?: { policy_id: number } } = { transcript_set_id: uploaded.train, seed };
      if (uploaded.test !== null) body.test_set_id = uploaded.test;
      if (baseId !== null) body.base = { policy_id: baseId };
      const started = await api.startSynthesis(body);
      setJob(started);
      await followJob(api, started.id, setJob, controller.signal);
    } catch (e) {
      if (controller.signal.aborted) return;
      setError(e instanceof ApiError && (e.status === 404 || e.status === 405)
        ? "This server does not offer synthesis (no /api/synthesis endpoint); use `dmpl synth` on the command line."
        : errorText(e));
    }
  };

  const cancel = async () => {
    if (!job) return;
    try {
      await api.cancelSynthesis(job.id);
    } catch (e) {
      setError(errorText(e));
    }
  };

  const pct = Math.round((job?.progress ?? 0) * 100);
  const uploadLabel = uploaded ? "Uploaded" : uploading ? "Uploading…" : `Upload ${trainCount} + ${testCount} transcripts`;
  return (
    <main className="page">
      <h1 style={{ marginBottom: "0.3rem" }}>Learn a policy from transcripts</h1>
      <p className="muted" style={{ marginTop: 0 }}>Give example conversations; the studio learns a policy that talks the same way and scores it on the test conversations against a 4-gram baseline.</p>
      <TranscriptDrop title="1. Conversations to learn from" hint="Drop the training transcript files here" chooseLabel="Choose training transcript files" files={train} onFiles={changeFiles(setTrain)} />
      <TranscriptDrop title="2. Conversations to test on (optional)" hint="Drop the test transcript files here" chooseLabel="Choose test transcript files" files={test} onFiles={changeFiles(setTest)} />
      <section className="card" aria-labelledby="synth-title" ref={synthBox}>
        <h2 id="synth-title" style={{ marginBottom: "0.6rem" }}>3. Synthesis</h2>
        <div className="row" style={{ marginBottom: "0.6rem" }}>
          <label htmlFor={nameId} className="small muted" style={{ margin: 0, whiteSpace: "nowrap" }}>Name of the new policy</label>
          <input id={nameId} value={name} onChange={(e) => { setName(e.target.value); setUploaded(null); }} style={{ maxWidth: 320 }} disabled={active} />
        </div>
        <div className="row" style={{ marginBottom: "0.6rem" }}>
          <label htmlFor={baseSelectId} className="small muted" style={{ margin: 0, whiteSpace: "nowrap" }}>Start from</label>
          <select id={baseSelectId} value={baseId ?? ""} onChange={(e) => setBaseId(e.target.value === "" ? null : Number(e.target.value))} disabled={active}>
            <option value="">nothing: learn everything from the transcripts</option>
            {policies.map((p) => <option key={p.id} value={p.id}>{p.name}: keep its locked steps</option>)}
          </select>
        </div>
        <div className="row">
          <button onClick={() => void upload()} disabled={trainCount === 0 || problems || uploaded !== null || uploading}>{uploadLabel}</button>
          <label htmlFor={seedId} className="small muted" style={{ margin: 0 }}>Seed</label>
          <input id={seedId} type="number" min={0} value={seed} onChange={(e) => setSeed(Math.max(0, Number(e.target.value) || 0))} style={{ width: 80 }} />
          <button className="primary" onClick={() => void start()} disabled={uploaded === null || active}>Start synthesis</button>
          {active && <button onClick={() => void cancel()}>Cancel</button>}
        </div>
        {error && <div className="banner error" role="alert">{error}</div>}
        {job && (
          <div style={{ marginTop: "0.8rem" }} data-testid="synthesis">
            <div className="row small" aria-live="polite">
              <span className="grow" data-testid="synthesis-status">{STATUS_WORDS[job.status] ?? job.status}{job.message && job.status !== "done" ? ` (${job.message})` : ""}</span>
              <span>{pct}%</span>
            </div>
            <div className="progress" role="progressbar" aria-label="Synthesis progress" aria-valuemin={0} aria-valuemax={100} aria-valuenow={pct}><div style={{ width: `${pct}%` }} /></div>
            <div style={{ marginTop: "0.6rem" }}><CostPlot costs={job.best_costs ?? []} /></div>
            {job.result && (
              <div className="result" ref={resultBox}>
                {job.result.scores && job.result.scores.length > 0
                  ? <ScoreChart scores={job.result.scores} />
                  : <p className="muted small">No test conversations were given, so there are no scores.</p>}
                <button className="primary" style={{ marginTop: "0.8rem" }} onClick={() => go(`#/policies/${job.result!.policy_id}`)}>Open the new policy</button>
              </div>
            )}
          </div>
        )}
      </section>
    </main>
  );
}
