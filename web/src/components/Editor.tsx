import { lazy, Suspense, useCallback, useEffect, useMemo, useReducer, useRef, useState, type FormEvent } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { Json, PolicyDetail } from "../api/types";
import { canRemove, duplicate, insertAfter, insertInside, moveBefore, moveBy, remove, type EditResult } from "../dmpl/edits";
import { getAt, setAt } from "../dmpl/pointer";
import { hideCollapsed, isObject, isPolicyDocument, newStatement, outlineRowsSince, type Effect, type OutlineRow } from "../dmpl/statements";
import { applySuggestion } from "../dmpl/suggest";
import { draftReducer, draftText, initDraft, isDirty } from "../state/draft";
import { groupByStatement, locateIssues, type LocatedIssue } from "../state/issues";
import { useValidation } from "../state/useValidation";
import { ChatPane } from "./ChatPane";
import { DataPanels } from "./DataPanels";
import { HistoryView } from "./HistoryView";
import { Inspector } from "./Inspector";
import { LearnedScores } from "./LearnedScores";
import { eventsOf, keepsTrackPointers, setKnownEvents } from "../dmpl/events";
import { TabList } from "./TabList";
import { Outline } from "./Outline";

const GraphView = lazy(() => import("./GraphView"));
// CodeMirror is most of the bundle: load it when the code view is first opened.
const CodeView = lazy(() => import("./CodeView").then((m) => ({ default: m.CodeView })));

type View = "outline" | "code" | "graph" | "data" | "history";
type Side = "step" | "chat";
const SIDES: [Side, string][] = [["step", "Step"], ["chat", "Try it"]];
const VIEWS: [View, string][] = [
  ["outline", "Outline"],
  ["code", "Code"],
  ["graph", "Picture"],
  ["data", "Fluents, utility & intents"],
  ["history", "History"],
];

export function Editor({ policyId, onAuthError }: { policyId: string; onAuthError: () => void }) {
  const api = useApi();
  const [policy, setPolicy] = useState<PolicyDetail | null>(null);
  const [loadError, setLoadError] = useState<string | null>(null);
  const [draft, dispatch] = useReducer(draftReducer, null, () => initDraft(null));
  const [view, setView] = useState<View>("outline");
  const [side, setSide] = useState<Side>("step");
  const [selected, setSelected] = useState<string | null>(null);
  const [collapsed, setCollapsed] = useState<ReadonlySet<string>>(new Set());
  const [notice, setNotice] = useState<{ kind: "ok" | "error"; text: string } | null>(null);
  const [path, setPath] = useState<ReadonlySet<string>>(new Set());
  const saveDialog = useRef<HTMLDialogElement>(null);
  const [message, setMessage] = useState("");
  const [saving, setSaving] = useState(false);

  const load = useCallback(async () => {
    try {
      const p = await api.getPolicy(policyId);
      setPolicy(p);
      dispatch({ type: "load", doc: p.document });
      // A learned policy's bookkeeping opens folded: "what the bot keeps track of".
      setCollapsed(new Set(keepsTrackPointers(p.document)));
      setSelected(isPolicyDocument(p.document) ? "/main" : "");
    } catch (e) {
      if (e instanceof ApiError && e.status === 401) return onAuthError();
      setLoadError(e instanceof Error ? e.message : String(e));
    }
  }, [api, policyId, onAuthError]);
  useEffect(() => {
    void load();
  }, [load]);

  const doc = draft.history.present;
  useMemo(() => setKnownEvents(eventsOf(doc)), [doc]);  // for the outline's words
  // Typing in a form field keeps the outline's shape: reuse the rows rather than re-walk 1 MB.
  const outlineCache = useRef<{ doc: Json; rows: OutlineRow[] } | null>(null);
  const allRows = useMemo(() => {
    if (!policy) return [];
    const rows = outlineRowsSince(outlineCache.current, doc);
    outlineCache.current = { doc, rows };
    return rows;
  }, [doc, policy]);
  const rows = useMemo(() => hideCollapsed(allRows, collapsed), [allRows, collapsed]);
  const statementSet = useMemo(() => new Set(allRows.map((r) => r.pointer)), [allRows]);
  const sizeHint = useMemo(() => (policy ? JSON.stringify(policy.document).length : 0), [policy]);
  const codeText = useMemo(() => (view === "code" ? draftText(draft) : ""), [view, draft]);
  const validation = useValidation(api, doc, sizeHint, policy !== null && draft.syntaxError === null);
  const issues = useMemo<LocatedIssue[]>(() => {
    const r = validation.report;
    return r ? locateIssues(r.errors, r.warnings, statementSet) : [];
  }, [validation.report, statementSet]);
  const byStatement = useMemo(() => groupByStatement(issues), [issues]);
  const errorCount = issues.filter((i) => i.severity === "error").length;
  const dirty = isDirty(draft);

  const edit = useCallback((next: Json, field?: string) => dispatch({ type: "edit", doc: next, field }), []);
  const apply = (r: EditResult | null) => {
    if (!r) return;
    edit(r.doc);
    setSelected(r.select);
  };
  const guarded = (fn: () => EditResult | null) => {
    try {
      apply(fn());
    } catch (e) {
      setNotice({ kind: "error", text: e instanceof Error ? e.message : String(e) });
    }
  };
  const canApply = useCallback((i: LocatedIssue) => applySuggestion(doc, i) !== null, [doc]);
  const onApply = useCallback((i: LocatedIssue) => {
    const next = applySuggestion(doc, i);
    if (next !== null) {
      edit(next);
      setSelected(i.at);
    }
  }, [doc, edit]);

  // Undo/redo for the whole editor, whichever view has the focus.
  useEffect(() => {
    const onKey = (e: KeyboardEvent) => {
      if (!(e.ctrlKey || e.metaKey)) return;
      const k = e.key.toLowerCase();
      if (k === "z" && !e.shiftKey) dispatch({ type: "undo" });
      else if ((k === "z" && e.shiftKey) || k === "y") dispatch({ type: "redo" });
      else if (k === "s") saveDialog.current?.showModal();
      else return;
      e.preventDefault();
    };
    window.addEventListener("keydown", onKey);
    return () => window.removeEventListener("keydown", onKey);
  }, []);

  useEffect(() => {
    const warn = (e: BeforeUnloadEvent) => {
      if (dirty) e.preventDefault();
    };
    window.addEventListener("beforeunload", warn);
    return () => window.removeEventListener("beforeunload", warn);
  }, [dirty]);

  const save = async (e: FormEvent) => {
    e.preventDefault();
    if (!policy || draft.syntaxError) return;
    setSaving(true);
    try {
      const r = await api.savePolicy(policy.id, doc, message.trim() || undefined);
      dispatch({ type: "saved", doc });
      setPolicy({ ...policy, version: r.version });
      setNotice({ kind: "ok", text: `Saved as version ${r.version}.` });
      setMessage("");
      saveDialog.current?.close();
    } catch (err) {
      const text = err instanceof ApiError && err.issues.length
        ? `Not saved: ${err.issues.length} problem${err.issues.length > 1 ? "s" : ""} to fix first (${err.issues[0].message}).`
        : `Not saved: ${err instanceof Error ? err.message : String(err)}`;
      setNotice({ kind: "error", text });
      saveDialog.current?.close();
    } finally {
      setSaving(false);
    }
  };

  const selectStatement = useCallback((pointer: string) => {
    let p = pointer;
    while (p !== "" && !statementSet.has(p)) p = p.slice(0, p.lastIndexOf("/"));
    if (statementSet.has(p)) setSelected(p);
  }, [statementSet]);
  const jumpTo = useCallback((pointer: string) => {
    selectStatement(pointer);
    setSide("step");
    setView((v) => (v === "code" ? v : "outline"));
  }, [selectStatement]);

  if (loadError) return <main className="page"><div className="banner error" role="alert">Could not open the policy: {loadError}</div></main>;
  if (!policy) return <main className="page"><p className="muted">Opening…</p></main>;

  const components = isPolicyDocument(doc) && isObject(doc.components) ? Object.keys(doc.components) : [];
  const sel = selected !== null && getAt(doc, selected) !== undefined ? selected : null;
  const intents = isPolicyDocument(doc) && isObject(doc.intents) ? Object.keys(doc.intents) : [];

  return (
    <main className="editor">
      <div className="editor-head">
        <a href="#/" aria-label="Back to policies">←</a>
        <h1>{policy.name}</h1>
        <span className={`status ${dirty ? "dirty" : ""}`} aria-live="polite">
          v{policy.version}{dirty ? " · unsaved changes" : " · saved"}
        </span>
        <span className="status" aria-live="polite" data-testid="validity">
          {draft.syntaxError ? "The JSON has a mistake" : validation.checking ? "Checking…" : validation.failure ? `Could not check: ${validation.failure}` :
            validation.report ? (errorCount ? `${errorCount} problem${errorCount > 1 ? "s" : ""}` : "No problems") : ""}
        </span>
        <span className="grow" />
        <LearnedScores policyId={policy.id} document={doc} />
        {notice && <span className={`banner ${notice.kind}`} role="status" style={{ margin: 0, padding: "0.2rem 0.6rem" }}>{notice.text}</span>}
        <button onClick={() => dispatch({ type: "undo" })} disabled={draft.history.past.length === 0 && !draft.syntaxError} title="Undo (Ctrl+Z)">Undo</button>
        <button onClick={() => dispatch({ type: "redo" })} disabled={draft.history.future.length === 0} title="Redo (Ctrl+Shift+Z)">Redo</button>
        <button className="primary" onClick={() => saveDialog.current?.showModal()} disabled={!dirty || draft.syntaxError !== null}>Save…</button>
      </div>
      <div className="editor-body">
        <div className="editor-main">
          <TabList label="Views of the policy" tabs={VIEWS} value={view} onChange={setView} idPrefix="tab" controls="view-panel" />
          <div className="view" id="view-panel" role="tabpanel" aria-labelledby={`tab-${view}`}>
            {view === "outline" && (
              draft.syntaxError ? (
                <div className="banner error" style={{ margin: "1rem" }}>The code view has a JSON mistake (line {draft.syntaxError.line}); fix it there or undo to see the outline.</div>
              ) : (
                <Outline
                  doc={doc}
                  rows={rows}
                  selected={sel}
                  collapsed={collapsed}
                  issues={byStatement}
                  path={path}
                  onSelect={setSelected}
                  onToggle={(p) => setCollapsed((c) => {
                    const n = new Set(c);
                    if (n.has(p)) n.delete(p);
                    else n.add(p);
                    return n;
                  })}
                  onMove={(p, d) => guarded(() => moveBy(doc, p, d))}
                  onMoveBefore={(p, t) => guarded(() => moveBefore(doc, p, t))}
                  onDelete={(p) => canRemove(doc, p) && guarded(() => remove(doc, p))}
                  onDuplicate={(p) => guarded(() => duplicate(doc, p))}
                  onOpen={() => {
                    setSide("step");
                    document.querySelector<HTMLElement>(".side-body select, .side-body input")?.focus();
                  }}
                />
              )
            )}
            {view === "code" && (
              <Suspense fallback={<p className="muted" style={{ padding: "1rem" }}>Opening the code view…</p>}>
                <CodeView text={codeText} onText={(t) => dispatch({ type: "text", text: t })} issues={issues} syntaxError={draft.syntaxError}
                  selected={sel} onCursor={selectStatement} onApply={onApply} canApply={canApply} />
              </Suspense>
            )}
            {view === "graph" && (
              <Suspense fallback={<p className="muted" style={{ padding: "1rem" }}>Drawing…</p>}>
                <GraphView doc={doc} selected={sel} path={path} onJump={jumpTo} />
              </Suspense>
            )}
            {view === "data" && isPolicyDocument(doc) && <DataPanels doc={doc} issues={issues} onChange={edit} />}
            {view === "data" && !isPolicyDocument(doc) && <p className="page muted">This policy is a bare statement; it has no fluents, utility or intents.</p>}
            {view === "history" && (
              <HistoryView policyId={policy.id} current={policy.version} onRestored={() => { void load(); setNotice({ kind: "ok", text: "Version restored." }); }} />
            )}
          </div>
          {view !== "history" && view !== "data" && issues.length > 0 && (
            <div className="problems" aria-label="Problems">
              {issues.map((i, k) => (
                <div key={k} className="problem">
                  <span className={`badge ${i.severity}`}>{i.severity === "error" ? "error" : "warning"}</span>
                  <button className="link" onClick={() => jumpTo(i.at)}>{i.message}</button>
                  <span className="where">{i.pointer || "(document)"}</span>
                  {i.suggestion && canApply(i) && <button className="small" onClick={() => onApply(i)}>Apply “{i.suggestion}”</button>}
                </div>
              ))}
            </div>
          )}
        </div>
        <aside className="side" aria-label="Step details and chat">
          <TabList label="Side panel" tabs={SIDES} value={side} onChange={setSide} />
          <div className="side-body">
            <div hidden={side !== "step"}>
              {sel !== null ? (
                <Inspector
                  key={sel}
                  doc={doc}
                  pointer={sel}
                  issues={byStatement.get(sel) ?? []}
                  components={components}
                  onChange={(stmt, field) => edit(setAt(doc, sel, stmt), `${sel}#${field}`)}
                  onApply={onApply}
                  canApply={canApply}
                  onAddAfter={(e: Effect) => guarded(() => insertAfter(doc, sel, newStatement(e)))}
                  onAddInside={(e: Effect) => guarded(() => insertInside(doc, sel, newStatement(e)))}
                  onDuplicate={() => guarded(() => duplicate(doc, sel))}
                  onDelete={() => guarded(() => remove(doc, sel))}
                  canDelete={canRemove(doc, sel)}
                  onMove={(d) => guarded(() => moveBy(doc, sel, d))}
                />
              ) : (
                <p className="muted">Select a step in the outline to edit it.</p>
              )}
            </div>
            <div hidden={side !== "chat"} style={{ height: "100%" }}>
              <ChatPane policyId={policy.id} document={doc} runnable={draft.syntaxError === null} intents={intents} onJump={jumpTo} onPath={setPath} />
            </div>
          </div>
        </aside>
      </div>
      <dialog ref={saveDialog} aria-labelledby="save-title">
        <form onSubmit={save}>
          <h2 id="save-title" style={{ marginBottom: "0.6rem" }}>Save a new version</h2>
          {errorCount > 0 && <div className="banner error">There {errorCount === 1 ? "is 1 problem" : `are ${errorCount} problems`}; the server will refuse to save until they are fixed.</div>}
          <div className="field">
            <label htmlFor="save-message">What changed? (optional)</label>
            <input id="save-message" value={message} onChange={(e) => setMessage(e.target.value)} autoFocus />
          </div>
          <div className="row" style={{ justifyContent: "flex-end" }}>
            <button type="button" onClick={() => saveDialog.current?.close()}>Cancel</button>
            <button className="primary" type="submit" disabled={saving}>{saving ? "Saving…" : "Save version"}</button>
          </div>
        </form>
      </dialog>
    </main>
  );
}
