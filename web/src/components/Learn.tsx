import { useEffect, useRef, useState, type DragEvent } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { Json } from "../api/types";
import { parseTranscriptFile, type Problem, type Transcript } from "../dmpl/transcripts";
import { go } from "../state/route";

interface Job {
  id: string | number;
  status: string;
  progress?: number;
  best_costs?: number[];
  message?: string;
  result?: { policy_id: number | string; version?: number; scores?: { name: string; synthesized: number; baseline: number }[] } | null;
}

/** A small line plot of the best cost so far. */
function CostPlot({ costs }: { costs: number[] }) {
  if (costs.length < 2) return null;
  const w = 420;
  const h = 120;
  const max = Math.max(...costs);
  const min = Math.min(...costs);
  const pts = costs.map((c, i) => `${(i / (costs.length - 1)) * w},${h - ((c - min) / (max - min || 1)) * (h - 10) - 5}`).join(" ");
  return (
    <svg width={w} height={h} role="img" aria-label={`Best cost fell from ${max} to ${min}`} style={{ background: "#fcfbf8", border: "1px solid var(--line)", borderRadius: 6 }}>
      <polyline points={pts} fill="none" stroke="var(--accent)" strokeWidth={2} />
    </svg>
  );
}

function ScoreChart({ scores }: { scores: { name: string; synthesized: number; baseline: number }[] }) {
  const bar = (v: number, color: string) => <div style={{ height: 10, width: `${Math.max(0, Math.min(1, v)) * 100}%`, background: color, borderRadius: 3 }} />;
  return (
    <table className="kv" aria-label="Scores against the 4-gram baseline">
      <thead><tr><th>transcript</th><th>synthesized policy / 4-gram baseline</th></tr></thead>
      <tbody>
        {scores.map((s) => (
          <tr key={s.name}>
            <td>{s.name}</td>
            <td>{bar(s.synthesized, "var(--accent)")}<div style={{ height: 3 }} />{bar(s.baseline, "#c9c3b7")}<span className="small muted">{s.synthesized.toFixed(2)} vs {s.baseline.toFixed(2)}</span></td>
          </tr>
        ))}
      </tbody>
    </table>
  );
}

/** Upload transcripts, see them parsed (or their problems), and synthesize a policy from them. */
export default function Learn() {
  const api = useApi();
  const [files, setFiles] = useState<{ name: string; transcripts: Transcript[]; problems: Problem[] }[]>([]);
  const [over, setOver] = useState(false);
  const [setId, setSetId] = useState<number | string | null>(null);
  const [job, setJob] = useState<Job | null>(null);
  const [error, setError] = useState<string | null>(null);
  const input = useRef<HTMLInputElement>(null);

  const add = async (list: FileList | File[]) => {
    const parsed = await Promise.all(Array.from(list).map(async (f) => ({ name: f.name, ...parseTranscriptFile(f.name, await f.text()) })));
    setFiles((old) => [...old.filter((o) => !parsed.some((p) => p.name === o.name)), ...parsed].sort((a, b) => a.name.localeCompare(b.name)));
    setSetId(null);
  };
  const onDrop = (e: DragEvent) => {
    e.preventDefault();
    setOver(false);
    void add(e.dataTransfer.files);
  };
  const transcripts = files.flatMap((f) => f.transcripts);
  const problems = files.flatMap((f) => f.problems);

  const upload = async () => {
    setError(null);
    try {
      const r = await api.request<{ id: number | string }>("POST", "/api/transcripts", { name: `Upload ${new Date().toISOString()}`, transcripts: transcripts as unknown as Json[] });
      setSetId(r.id);
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    }
  };

  const synthesize = async () => {
    setError(null);
    try {
      setJob(await api.request<Job>("POST", "/api/synthesis", { transcript_set_id: setId }));
    } catch (e) {
      setError(e instanceof ApiError && (e.status === 404 || e.status === 405)
        ? "This server does not offer synthesis yet (no /api/synthesis endpoint). Use `dmpl synth` on the command line meanwhile."
        : e instanceof Error ? e.message : String(e));
    }
  };

  useEffect(() => {
    if (!job || job.status === "done" || job.status === "failed") return;
    const t = setTimeout(() => {
      api.request<Job>("GET", `/api/synthesis/${job.id}`).then(setJob, (e: unknown) => setError(String(e)));
    }, 700);
    return () => clearTimeout(t);
  }, [job, api]);

  return (
    <main className="page">
      <h1 style={{ marginBottom: "1rem" }}>Learn a policy from transcripts</h1>
      <section className="card" style={{ marginBottom: "1rem" }} aria-labelledby="upload-title">
        <h2 id="upload-title" style={{ marginBottom: "0.6rem" }}>1. Transcripts</h2>
        <div className={`dropzone ${over ? "over" : ""}`} onDragOver={(e) => { e.preventDefault(); setOver(true); }} onDragLeave={() => setOver(false)} onDrop={onDrop}>
          <p style={{ margin: 0 }}>Drop transcript files here (.tsv, .json, .jsonl)</p>
          <p className="small">or <button className="link" onClick={() => input.current?.click()}>choose files</button></p>
          <input ref={input} type="file" multiple accept=".tsv,.json,.jsonl" className="sr-only" aria-label="Choose transcript files"
            onChange={(e) => { if (e.target.files) void add(e.target.files); e.target.value = ""; }} />
        </div>
        {files.length > 0 && (
          <table className="policy-table" style={{ marginTop: "0.8rem" }} aria-label="Uploaded files">
            <thead><tr><th>File</th><th>Turns</th><th>Status</th></tr></thead>
            <tbody>
              {files.map((f) => (
                <tr key={f.name}>
                  <td>{f.name}</td>
                  <td>{f.transcripts.reduce((n, t) => n + t.turns.length, 0)}</td>
                  <td>{f.problems.length ? <span className="badge error">{f.problems.length} problem{f.problems.length > 1 ? "s" : ""}</span> : <span className="small muted">read</span>}</td>
                </tr>
              ))}
            </tbody>
          </table>
        )}
        {problems.length > 0 && (
          <div className="banner error" role="alert">
            <strong>Fix these files first:</strong>
            <ul>{problems.map((p, i) => <li key={i}>{p.file}{p.line !== null ? `, line ${p.line}` : ""}: {p.reason}</li>)}</ul>
          </div>
        )}
        {transcripts.length > 0 && problems.length === 0 && (
          <details style={{ marginTop: "0.6rem" }}>
            <summary>Preview the first transcript ({transcripts[0].id})</summary>
            <table className="kv"><tbody>
              {transcripts[0].turns.map((t, i) => <tr key={i}><td>{t.speaker}</td><td>{t.text ?? ""} <span className="muted small">{t.intent}</span></td></tr>)}
            </tbody></table>
          </details>
        )}
      </section>
      <section className="card" aria-labelledby="synth-title">
        <h2 id="synth-title" style={{ marginBottom: "0.6rem" }}>2. Synthesis</h2>
        <div className="row">
          <button onClick={() => void upload()} disabled={transcripts.length === 0 || problems.length > 0 || setId !== null}>
            {setId !== null ? "Uploaded" : `Upload ${transcripts.length} transcript${transcripts.length === 1 ? "" : "s"}`}
          </button>
          <button className="primary" onClick={() => void synthesize()} disabled={setId === null || (job !== null && job.status !== "done" && job.status !== "failed")}>Start synthesis</button>
        </div>
        {error && <div className="banner error" role="alert">{error}</div>}
        {job && (
          <div style={{ marginTop: "0.8rem" }}>
            <div className="row small"><span className="grow">{job.status}{job.message ? ` — ${job.message}` : ""}</span><span>{Math.round((job.progress ?? 0) * 100)}%</span></div>
            <div className="progress" role="progressbar" aria-valuemin={0} aria-valuemax={100} aria-valuenow={Math.round((job.progress ?? 0) * 100)}><div style={{ width: `${(job.progress ?? 0) * 100}%` }} /></div>
            <div style={{ marginTop: "0.6rem" }}><CostPlot costs={job.best_costs ?? []} /></div>
            {job.result && (
              <>
                {job.result.scores && <ScoreChart scores={job.result.scores} />}
                <button className="primary" style={{ marginTop: "0.6rem" }} onClick={() => go(`#/policies/${job.result!.policy_id}`)}>Open the new policy</button>
              </>
            )}
          </div>
        )}
      </section>
    </main>
  );
}
