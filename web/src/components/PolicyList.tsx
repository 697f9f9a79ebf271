import { useCallback, useEffect, useRef, useState, type FormEvent } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { Json, PolicySummary } from "../api/types";
import { downloadJson, starterDocument } from "../dmpl/starter";
import { go } from "../state/route";

function when(iso?: string): string {
  if (!iso) return "";
  const d = new Date(iso);
  return isNaN(d.getTime()) ? iso : d.toLocaleString();
}

export function PolicyList({ onAuthError }: { onAuthError: () => void }) {
  const api = useApi();
  const [policies, setPolicies] = useState<PolicySummary[] | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [problems, setProblems] = useState<{ pointer: string; message: string }[]>([]);
  const [name, setName] = useState("");
  const fileRef = useRef<HTMLInputElement>(null);

  const fail = useCallback((e: unknown) => {
    if (e instanceof ApiError && e.status === 401) return onAuthError();
    setError(e instanceof Error ? e.message : String(e));
    setProblems(e instanceof ApiError ? e.issues : []);
  }, [onAuthError]);

  const load = useCallback(() => {
    api.listPolicies().then(setPolicies, fail);
  }, [api, fail]);
  useEffect(load, [load]);

  const create = async (policyName: string, document: Json) => {
    setError(null);
    setProblems([]);
    try {
      const created = await api.createPolicy(policyName, document);
      go(`#/policies/${created.id}`);
    } catch (e) {
      fail(e);
    }
  };

  const onCreate = (e: FormEvent) => {
    e.preventDefault();
    const n = name.trim();
    if (!n) return setError("Give the new policy a name.");
    void create(n, starterDocument(n));
  };

  const onImport = async (file: File) => {
    setError(null);
    const text = await file.text();
    const base = file.name.replace(/\.[^.]+$/, "");
    if (/\.json$/i.test(file.name)) {
      let doc: Json;
      try {
        doc = JSON.parse(text) as Json;
      } catch (e) {
        return setError(`${file.name} is not valid JSON: ${e instanceof Error ? e.message : e}`);
      }
      const docName = doc && typeof doc === "object" && !Array.isArray(doc) && typeof doc.name === "string" ? doc.name : base;
      return create(docName, doc);
    }
    try {
      const compiled = await api.compileText(text, file.name);
      await create(base, compiled.document);
    } catch (e) {
      fail(e);
    }
  };

  const duplicate = async (p: PolicySummary) => {
    try {
      const full = await api.getPolicy(p.id);
      await create(`${p.name} (copy)`, full.document);
    } catch (e) {
      fail(e);
    }
  };

  const exportJson = async (p: PolicySummary) => {
    try {
      const full = await api.getPolicy(p.id);
      downloadJson(`${p.name}.json`, full.document);
    } catch (e) {
      fail(e);
    }
  };

  return (
    <main className="page">
      <div className="row" style={{ marginBottom: "1rem" }}>
        <h1 className="grow">Policies</h1>
      </div>
      <section className="card" aria-labelledby="new-title" style={{ marginBottom: "1rem" }}>
        <h2 id="new-title" style={{ marginBottom: "0.6rem" }}>Start a policy</h2>
        <form className="row" onSubmit={onCreate}>
          <label htmlFor="new-name" className="sr-only">Name of the new policy</label>
          <input id="new-name" placeholder="Name, e.g. Cake shop" value={name} onChange={(e) => setName(e.target.value)} style={{ maxWidth: 360 }} />
          <button className="primary" type="submit">Create</button>
          <span className="muted small">or</span>
          <button type="button" onClick={() => fileRef.current?.click()}>Import a file…</button>
          <input ref={fileRef} type="file" accept=".json,.dmpl,.txt" className="sr-only" aria-label="Import a JSON document or an appendix A text file"
            onChange={(e) => { const f = e.target.files?.[0]; if (f) void onImport(f); e.target.value = ""; }} />
          <span className="muted small">a JSON document or an appendix A text file</span>
        </form>
        {error && (
          <div className="banner error" role="alert">
            {error}
            {problems.length > 0 && (
              <ul>{problems.map((p, i) => <li key={i}><code>{p.pointer || "(document)"}</code> {p.message}</li>)}</ul>
            )}
          </div>
        )}
      </section>
      <section className="card" aria-labelledby="list-title">
        <h2 id="list-title" className="sr-only">All policies</h2>
        {policies === null ? (
          <p className="muted">Loading…</p>
        ) : policies.length === 0 ? (
          <p className="muted">No policies yet. Create one above or import a file.</p>
        ) : (
          <table className="policy-table">
            <thead>
              <tr><th>Name</th><th>Version</th><th>Last changed</th><th><span className="sr-only">Actions</span></th></tr>
            </thead>
            <tbody>
              {policies.map((p) => (
                <tr key={p.id}>
                  <td><a href={`#/policies/${p.id}`}>{p.name}</a></td>
                  <td>v{p.version}</td>
                  <td className="muted small">{when(p.updated_at ?? p.created_at)}</td>
                  <td style={{ textAlign: "right" }}>
                    <div className="row" style={{ justifyContent: "flex-end" }}>
                      <button onClick={() => void duplicate(p)} aria-label={`Duplicate ${p.name}`}>Duplicate</button>
                      <button onClick={() => void exportJson(p)} aria-label={`Export ${p.name} as JSON`}>Export JSON</button>
                    </div>
                  </td>
                </tr>
              ))}
            </tbody>
          </table>
        )}
      </section>
    </main>
  );
}
