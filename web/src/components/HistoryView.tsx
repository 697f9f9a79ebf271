import { useEffect, useMemo, useState } from "react";
import { useApi } from "../api/context";
import type { Json, VersionSummary } from "../api/types";
import { diffDocuments, diffSummary, type DiffEntry } from "../dmpl/diff";
import { effectOf } from "../dmpl/statements";
import { statementWords, wordsToString } from "../dmpl/words";

function entryText(e: DiffEntry): string {
  if (e.section === "fluents") return `${e.pointer.split("/").pop()} starts as ${JSON.stringify(e.value)}`;
  if (e.section === "intents") return `intent ${e.pointer.split("/").pop()}: ${Array.isArray(e.value) ? e.value.join(", ") : JSON.stringify(e.value)}`;
  if (e.section === "utility" || e.section === "settings") return JSON.stringify(e.value);
  return effectOf(e.value) ? wordsToString(statementWords(e.value)) : JSON.stringify(e.value);
}

function Cell({ e, side }: { e?: DiffEntry; side: "left" | "right" }) {
  if (!e) return <td className={side} />;
  return (
    <td className={side} title={e.pointer}>
      <span style={{ paddingLeft: e.depth * 14, display: "inline-block" }}>{entryText(e)}</span>
    </td>
  );
}

/** Versions with author, time and message; a statement-level diff of any two; restore. */
export function HistoryView({ policyId, current, onRestored }: { policyId: number | string; current: number; onRestored: () => void }) {
  const api = useApi();
  const [versions, setVersions] = useState<VersionSummary[] | null>(null);
  const [a, setA] = useState<number | null>(null);
  const [b, setB] = useState<number | null>(null);
  const [docs, setDocs] = useState<Record<number, Json>>({});
  const [error, setError] = useState<string | null>(null);
  const [onlyChanges, setOnlyChanges] = useState(true);

  useEffect(() => {
    api.listVersions(policyId).then((vs) => {
      setVersions(vs);
      const nums = vs.map((v) => v.number).sort((x, y) => x - y);
      setB(nums[nums.length - 1] ?? null);
      setA(nums.length > 1 ? nums[nums.length - 2] : nums[0] ?? null);
    }, (e: unknown) => setError(String(e)));
  }, [api, policyId, current]);

  useEffect(() => {
    for (const n of [a, b]) {
      if (n !== null && !(n in docs)) {
        api.getVersion(policyId, n).then((v) => setDocs((d) => ({ ...d, [n]: v.document })), (e: unknown) => setError(String(e)));
      }
    }
  }, [a, b, docs, api, policyId]);

  const rows = useMemo(() => (a !== null && b !== null && a in docs && b in docs ? diffDocuments(docs[a], docs[b]) : null), [a, b, docs]);
  const counts = rows ? diffSummary(rows) : null;

  const restore = async (n: number) => {
    try {
      const v = await api.getVersion(policyId, n);
      await api.savePolicy(policyId, v.document, `Restored version ${n}`);
      onRestored();
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    }
  };

  if (error) return <div className="banner error" style={{ margin: "1rem" }}>{error}</div>;
  if (!versions) return <p className="muted" style={{ padding: "1rem" }}>Loading versions…</p>;
  return (
    <div style={{ padding: "1rem 1.2rem" }}>
      <h2 style={{ marginBottom: "0.5rem" }}>Versions</h2>
      <ul className="versions" aria-label="Versions">
        <li className="muted small"><span>from</span><span>to</span><span /></li>
        {versions.slice().reverse().map((v) => (
          <li key={v.number}>
            <input type="radio" name="diff-a" aria-label={`Compare from version ${v.number}`} checked={a === v.number} onChange={() => setA(v.number)} />
            <input type="radio" name="diff-b" aria-label={`Compare to version ${v.number}`} checked={b === v.number} onChange={() => setB(v.number)} />
            <div className="row">
              <strong>v{v.number}</strong>
              <span className="grow">{v.message || <span className="muted">no message</span>}</span>
              <span className="muted small"><span data-testid="author">{v.author ? `by ${v.author}` : ""}</span> · {v.created_at ? new Date(v.created_at).toLocaleString() : ""}</span>
              {v.number !== current && <button className="small" onClick={() => void restore(v.number)}>Restore</button>}
            </div>
          </li>
        ))}
      </ul>
      {rows && counts && (
        <section aria-label="Differences" style={{ marginTop: "1.2rem" }}>
          <div className="row" style={{ marginBottom: "0.5rem" }}>
            <h2 className="grow">v{a} → v{b}</h2>
            <span className="small muted" data-testid="diff-summary">{counts.changed} changed · {counts.added} added · {counts.removed} removed</span>
            <label className="check small" style={{ margin: 0 }}><input type="checkbox" checked={onlyChanges} onChange={(e) => setOnlyChanges(e.target.checked)} /> only changes</label>
          </div>
          <table className="diff">
            <thead><tr><th className="mark" /><th>v{a}</th><th>v{b}</th></tr></thead>
            <tbody>
              {rows.filter((r) => !onlyChanges || r.kind !== "same").map((r, i) => (
                <tr key={i} className={r.kind}>
                  <td className="mark">{r.kind === "same" ? "" : r.kind}</td>
                  <Cell e={r.left} side="left" />
                  <Cell e={r.right} side="right" />
                </tr>
              ))}
            </tbody>
          </table>
          {counts.changed + counts.added + counts.removed === 0 && <p className="muted">These versions are the same.</p>}
        </section>
      )}
    </div>
  );
}
