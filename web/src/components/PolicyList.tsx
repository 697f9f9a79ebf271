import { useCallback, useEffect, useRef, useState, type FormEvent } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { CompileError, Json, PolicySummary } from "../api/types";
import { downloadJson, downloadText, starterDocument } from "../dmpl/starter";
import { placeErrors, type PlacedError } from "../dmpl/textErrors";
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
  const [textErrors, setTextErrors] = useState<PlacedError[]>([]);
  const [name, setName] = useState("");
  const fileRef = useRef<HTMLInputElement>(null);

  const fail = useCallback((e: unknown) => {
    if (e instanceof ApiError && e.status === 401) return onAuthError();
    setError(e instanceof Error ? e.message : String(e));
    setProblems(e instanceof ApiError ? e.issues : []);
    setTextErrors([]);
  }, [onAuthError]);

  const load = useCallback(() => {
    api.listPolicies().then(setPolicies, fail);
  }, [api, fail]);
  useEffect(load, [load]);

  const create = async (policyName: string, document: Json) => {
    setError(null);
    setProblems([]);
    setTextErrors([]);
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
    setProblems([]);
    setTextErrors([]);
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
    let compiled: { document: Json };
    try {
      compiled = await api.compileText(text, file.name, /\.dms$/i.test(file.name) ? "dms" : "appendix-a");
    } catch (e) {
      if (e instanceof ApiError && e.status === 422 && e.issues.length) {
        setError(`${file.name} has ${e.issues.length === 1 ? "a mistake" : `${e.issues.length} mistakes`}; nothing was imported.`);
        setTextErrors(placeErrors(file.name, text, e.issues as CompileError[]));
        return;
      }
      return fail(e);
    }
    const d = compiled.document;
    const docName = d && typeof d === "object" && !Array.isArray(d) && typeof d.name === "string" ? d.name : base;
    await create(docName, d);
  };

  const duplicate = async (p: PolicySummary) => {
    try {
      const full = await api.getPolicy(p.id);
      await create(`${p.name} (copy)`, full.document);
    } catch (e) {
      fail(e);
    }
  };

  const remove = async (p: PolicySummary) => {
    if (!window.confirm(`Delete “${p.name}” with all its versions, saved tests and conversations? This cannot be undone.`)) return;
    setError(null);
    try {
      await api.deletePolicy(p.id);
      setPolicies((ps) => (ps ?? []).filter((q) => q.id !== p.id));
    } catch (e) {
      fail(e);
    }
  };

  const togglePublic = async (p: PolicySummary, open: boolean) => {
    setError(null);
    const mark = (value: boolean) =>
      setPolicies((ps) => (ps ?? []).map((q) => (q.id === p.id ? { ...q, public: value } : q)));
    mark(open); // at once; put back if the server refuses
    try {
      mark((await api.setPublic(p.id, open)).public);
    } catch (e) {
      mark(p.public);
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

  const exportText = async (p: PolicySummary) => {
    setError(null);
    try {
      const full = await api.getPolicy(p.id);
      const { text } = await api.formatDocument(full.document);
      downloadText(`${p.name}.dmpl`, text);
    } catch (e) {
      if (e instanceof ApiError && e.status === 422) {
        setError(`“${p.name}” does not fit the appendix A text syntax; export it as JSON instead.`);
        setProblems(e.issues);
        return;
      }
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
          <input ref={fileRef} type="file" accept=".json,.dmpl,.dms,.txt" className="sr-only" aria-label="Import a JSON document or an appendix A text file (or a DMS script)"
            onChange={(e) => { const f = e.target.files?.[0]; if (f) void onImport(f); e.target.value = ""; }} />
          <span className="muted small">a JSON document or an appendix A text file</span>
        </form>
        {error && (
          <div className="banner error" role="alert">
            {error}
            {problems.length > 0 && textErrors.length === 0 && (
              <ul>{problems.map((p, i) => <li key={i}><code>{p.pointer || "(document)"}</code> {p.message}</li>)}</ul>
            )}
            {textErrors.length > 0 && (
              <ul className="text-errors" aria-label="Mistakes in the file">
                {textErrors.map((t, i) => (
                  <li key={i}>
                    <strong>{t.where}</strong>: {t.message}
                    {t.excerpt !== null && (
                      <pre aria-hidden="true">{t.excerpt}{t.caret !== null && "\n" + " ".repeat(t.caret) + "^"}</pre>
                    )}
                  </li>
                ))}
              </ul>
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
              <tr><th>Name</th><th>Version</th><th>Last changed</th><th title="Public policies can be embedded in web sites with the chat widget (docs/widget.md)">Public</th><th><span className="sr-only">Actions</span></th></tr>
            </thead>
            <tbody>
              {policies.map((p) => (
                <tr key={p.id}>
                  <td>
                    <a href={`#/policies/${p.id}`}>{p.name}</a>
                    {p.description && (
                      <p className="muted small" title={p.description}
                        style={{ margin: "0.2rem 0 0", maxWidth: "46rem", display: "-webkit-box", WebkitLineClamp: 2, WebkitBoxOrient: "vertical", overflow: "hidden" }}>
                        {p.description}
                      </p>
                    )}
                  </td>
                  <td>v{p.version}</td>
                  <td className="muted small">{when(p.updated_at ?? p.created_at)}</td>
                  <td>
                    <input type="checkbox" checked={p.public === true} aria-label={`${p.name} is public (the chat widget may use it)`}
                      onChange={(e) => void togglePublic(p, e.target.checked)} />
                  </td>
                  <td style={{ textAlign: "right" }}>
                    <div className="row" style={{ justifyContent: "flex-end" }}>
                      <button onClick={() => void duplicate(p)} aria-label={`Duplicate ${p.name}`}>Duplicate</button>
                      <button onClick={() => void exportJson(p)} aria-label={`Export ${p.name} as JSON`}>Export JSON</button>
                      <button onClick={() => void exportText(p)} aria-label={`Export ${p.name} as text`}>Export text</button>
                      <button onClick={() => void remove(p)} aria-label={`Delete ${p.name}`}>Delete</button>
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
