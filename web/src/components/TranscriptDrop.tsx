import { useId, useRef, useState, type DragEvent } from "react";
import { parseTranscriptFile, type Problem, type Transcript } from "../dmpl/transcripts";

/** A file as the studio shows it: read once to count it and show its problems, then kept as
 * the file itself, which is uploaded as it is (a log of thousands is never held parsed). */
export interface ReadFile {
  name: string;
  data: Blob;
  transcripts: number;
  turns: number;
  /** Its first transcript, for the preview. */
  first: Transcript | null;
  problems: Problem[];
}

export async function readFiles(list: FileList | File[]): Promise<ReadFile[]> {
  return Promise.all(Array.from(list).map(async (f) => {
    const { transcripts, problems } = parseTranscriptFile(f.name, await f.text());
    return {
      name: f.name, data: f, transcripts: transcripts.length, problems, first: transcripts[0] ?? null,
      turns: transcripts.reduce((n, t) => n + t.turns.length, 0),
    };
  }));
}

/** How many transcripts a set of files holds. */
export const transcriptCount = (files: ReadFile[]) => files.reduce((n, f) => n + f.transcripts, 0);

/** Merge newly read files into a set (a file read again replaces the old reading), by name. */
export function mergeFiles(old: ReadFile[], added: ReadFile[]): ReadFile[] {
  return [...old.filter((o) => !added.some((p) => p.name === o.name)), ...added].sort((a, b) => a.name.localeCompare(b.name));
}

interface Props {
  title: string;
  hint: string;
  /** Names the file chooser for screen readers (and the tests). */
  chooseLabel: string;
  files: ReadFile[];
  onFiles: (files: ReadFile[]) => void;
}

/** One set of transcript files: drop or choose them, see each file read, or its problems by line. */
export function TranscriptDrop({ title, hint, chooseLabel, files, onFiles }: Props) {
  const [over, setOver] = useState(false);
  const input = useRef<HTMLInputElement>(null);
  const titleId = useId();
  const add = async (list: FileList | File[]) => onFiles(mergeFiles(files, await readFiles(list)));
  const onDrop = (e: DragEvent) => {
    e.preventDefault();
    setOver(false);
    void add(e.dataTransfer.files);
  };
  const first = files.find((f) => f.first !== null)?.first ?? null;
  const problems = files.flatMap((f) => f.problems);
  return (
    <section className="card" aria-labelledby={titleId} style={{ marginBottom: "1rem" }}>
      <div className="row" style={{ marginBottom: "0.6rem" }}>
        <h2 id={titleId} className="grow">{title}</h2>
        {files.length > 0 && <button className="link small" onClick={() => onFiles([])}>clear</button>}
      </div>
      <div className={`dropzone ${over ? "over" : ""}`} onDragOver={(e) => { e.preventDefault(); setOver(true); }} onDragLeave={() => setOver(false)} onDrop={onDrop}>
        <p style={{ margin: 0 }}>{hint}</p>
        <p className="small" style={{ margin: "0.3rem 0 0" }}>
          or <button className="link" onClick={() => input.current?.click()}>choose files</button> (.tsv, .json, .jsonl)
        </p>
        <input ref={input} type="file" multiple accept=".tsv,.json,.jsonl" className="sr-only" aria-label={chooseLabel} tabIndex={-1}
          onChange={(e) => { if (e.target.files) void add(e.target.files); e.target.value = ""; }} />
      </div>
      {files.length > 0 && (
        <table className="policy-table" style={{ marginTop: "0.8rem" }} aria-label={`Files: ${title}`}>
          <thead><tr><th>File</th><th>Transcripts</th><th>Turns</th><th>Status</th></tr></thead>
          <tbody>
            {files.map((f) => (
              <tr key={f.name}>
                <td>{f.name}</td>
                <td>{f.transcripts}</td>
                <td>{f.turns}</td>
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
      {first !== null && problems.length === 0 && (
        <details style={{ marginTop: "0.6rem" }}>
          <summary>Preview the first transcript ({first.id})</summary>
          <table className="kv"><tbody>
            {first.turns.map((t, i) => <tr key={i}><td>{t.speaker}</td><td>{t.text ?? ""} <span className="muted small">{t.intent}</span></td></tr>)}
          </tbody></table>
        </details>
      )}
    </section>
  );
}
