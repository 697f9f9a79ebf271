import { useCallback, useEffect, useId, useRef, useState, type FormEvent } from "react";
import { ApiError } from "../api/client";
import { useApi } from "../api/context";
import type { Issue, Json, JsonObject, SessionEvent } from "../api/types";
import {
  applyEvents,
  nextQueued,
  payloadText,
  reveal,
  revealAll,
  type ChatItem,
  type TestTranscript,
} from "../state/chat";
import { plansOf, type PlanView } from "../state/plans";
import { deleteTest, listSavedTests, loadTests, runTests, saveTest, type SavedTest } from "../state/tests";
import type { TestOutcome } from "../state/chat";
import { EventBar } from "./EventBar";
import { eventsOf } from "../dmpl/events";
import { TabList } from "./TabList";
import { TestsPanel } from "./TestsPanel";
import { WhyPanel } from "./WhyPanel";

const actsOf = (events: SessionEvent[]): Json[] =>
  events.filter((e) => e.type === "act").map((e) => (e as { payload: Json }).payload);

interface Props {
  /** The policy whose saved test conversations the pane shows and saves (on the server). */
  policyId: number | string;
  /** The draft the conversation runs: unsaved edits included. */
  document: Json;
  /** False while the draft cannot be run as it stands (a JSON mistake in the code view). */
  runnable: boolean;
  intents: string[];
  onJump: (pointer: string) => void;
  onPath: (path: ReadonlySet<string>) => void;
}

/** A test's name in a message, cut at 60 characters (as branch names are). */
const shortName = (name: string) => (name.length > 60 ? `${name.slice(0, 59)}…` : name);

const PACES: [string, number][] = [["relaxed", 1200], ["normal", 700], ["instant", 0]];

type Tab = "vars" | "trace" | "why" | "tests";
const TABS: [Tab, string][] = [["vars", "Variables"], ["trace", "Trace"], ["why", "Why"], ["tests", "Tests"]];

/** Try the draft: a chat with bubbles, barge-in, live variables, a trace, plan explanations and tests. */
export function ChatPane({ policyId, document, runnable, intents, onJump, onPath }: Props) {
  const api = useApi();
  const [sessionId, setSessionId] = useState<string | null>(null);
  const [status, setStatus] = useState<string>("");
  const [items, setItems] = useState<ChatItem[]>([]);
  const [seed, setSeed] = useState(0);
  const [pace, setPace] = useState(700);
  const [text, setText] = useState("");
  const [intent, setIntent] = useState("");
  const [variables, setVariables] = useState<JsonObject>({});
  const [changed, setChanged] = useState<ReadonlySet<string>>(new Set());
  const [plans, setPlans] = useState<PlanView[]>([]);
  const [tab, setTab] = useState<Tab>("vars");
  const [error, setError] = useState<{ text: string; issues: Issue[] } | null>(null);
  const [tests, setTests] = useState<SavedTest[]>([]);
  /** Why loading, moving, saving or removing tests failed (the last such failure). */
  const [testsError, setTestsError] = useState<string | null>(null);
  const [outcomes, setOutcomes] = useState<TestOutcome[] | null>(null);
  const [running, setRunning] = useState(false);
  /** The document the current conversation runs (the draft when it started). */
  const [ran, setRan] = useState<Json | null>(null);
  const record = useRef<TestTranscript | null>(null);
  const turn = useRef(0);
  const chain = useRef<Promise<unknown>>(Promise.resolve());
  const logBox = useRef<HTMLDivElement>(null);
  const ids = { seed: useId(), pace: useId(), text: useId(), intent: useId() };

  /** API calls of one session run in order (acks before the next input). */
  const serial = useCallback(<T,>(fn: () => Promise<T>): Promise<T> => {
    const next = chain.current.then(fn, fn);
    chain.current = next.catch(() => undefined);
    return next;
  }, []);

  const refresh = useCallback(async (id: string) => {
    try {
      const s = await api.getSession(id);
      setStatus(s.status);
      const vars = (s.variables ?? {}) as JsonObject;
      setVariables((old) => {
        const diff = new Set(Object.keys(vars).filter((k) => JSON.stringify(old[k]) !== JSON.stringify(vars[k])));
        setChanged(diff);
        return vars;
      });
      onPath(new Set(s.path ?? []));
    } catch {
      // The pane stays usable; variables are refreshed on the next turn.
    }
  }, [api, onPath]);

  const start = useCallback(async () => {
    setError(null);
    setItems([]);
    setPlans([]);
    setOutcomes(null);
    setVariables({});
    turn.current = 0;
    if (sessionId) void api.endSession(sessionId).catch(() => undefined);
    setSessionId(null);
    const doc = document;
    try {
      const r = await api.startSession({ document: doc }, { seed, ack: true });
      setSessionId(r.id);
      setRan(doc);
      setStatus(r.status);
      setItems(applyEvents([], r.events));
      setPlans(plansOf(doc, r.events, 0, null));
      record.current = { name: "", seed, start: actsOf(r.events), steps: [] };
      await refresh(r.id);
    } catch (e) {
      setError({ text: e instanceof ApiError ? `The draft cannot run: ${e.message}` : String(e), issues: e instanceof ApiError ? e.issues : [] });
    }
  }, [api, document, seed, sessionId, refresh]);

  // Reveal queued acts one by one, acknowledging each once shown (so later ones can be cut off).
  useEffect(() => {
    const seq = nextQueued(items);
    if (seq === null || !sessionId) return;
    const t = setTimeout(() => {
      setItems((its) => reveal(its, seq));
      void serial(() => api.ack(sessionId, seq)).catch(() => undefined);
    }, pace);
    return () => clearTimeout(t);
  }, [items, pace, sessionId, api, serial]);

  useEffect(() => {
    logBox.current?.scrollTo({ top: logBox.current.scrollHeight });
  }, [items]);

  useEffect(() => {
    let live = true;
    loadTests(api, policyId).then(
      ({ tests: loaded, importError }) => {
        if (!live) return;
        setTests(loaded);
        setTestsError(importError);
      },
      (e: unknown) => live && setTestsError(`The saved tests could not be loaded: ${e instanceof Error ? e.message : String(e)}`),
    );
    return () => {
      live = false;
    };
  }, [api, policyId]);

  const send = async (e: FormEvent) => {
    e.preventDefault();
    if (!sessionId) return;
    const input: { text?: string; intent?: string } = {};
    if (text.trim()) input.text = text.trim();
    if (intent) input.intent = intent;
    if (!input.text && !input.intent) return;
    setText("");
    await deliver(input);
  };

  /** One input (the user's words or intent, or a backend event) and the bot's answer. */
  const deliver = async (input: { text?: string; intent?: string; event?: string }) => {
    if (!sessionId) return;
    if (input.event !== undefined) setItems((its) => [...its, { kind: "sys", tone: "event", text: `The backend reports ${input.event}`, pointer: null }]);
    else setItems((its) => [...its, { kind: "user", text: input.text ?? "", intent: input.intent ?? null }]);
    const n = ++turn.current;
    try {
      const r = await serial(() => api.sendInput(sessionId, input));
      // Acts the server did not cancel were delivered: show them before the new turn's.
      setItems((its) => applyEvents(revealAll(applyEvents(its, r.events.filter((x) => x.type === "cancelled"))), r.events.filter((x) => x.type !== "cancelled")));
      setStatus(r.status);
      if (ran !== null) {
        const found = plansOf(ran, r.events, n, input.text ?? input.intent ?? input.event ?? null);
        if (found.length) setPlans((p) => [...p, ...found]);
      }
      record.current?.steps.push({ input, acts: actsOf(r.events) });
      await refresh(sessionId);
    } catch (err) {
      setItems((its) => [...its, { kind: "sys", tone: "error", text: err instanceof Error ? err.message : String(err), pointer: null }]);
    }
  };

  const saveAsTest = async () => {
    const rec = record.current;
    if (!rec) return;
    const name = window.prompt("Name this test conversation", `Conversation ${tests.length + 1}`);
    if (!name) return;
    try {
      const stored = await saveTest(api, policyId, tests, { ...rec, name, steps: rec.steps.slice() });
      setTests((ts) => (ts.some((t) => t.id === stored.id) ? ts.map((t) => (t.id === stored.id ? stored : t)) : [...ts.filter((t) => t.name !== name), stored]));
      setTestsError(null);
    } catch (e) {
      setTestsError(`The test “${shortName(name)}” was not saved: ${e instanceof Error ? e.message : String(e)}`);
    }
    setTab("tests");
  };

  const run = async () => {
    setTestsError(null);
    setRunning(true);
    setTab("tests");
    try {
      let current = tests;
      try {
        current = await listSavedTests(api, policyId);  // with those saved elsewhere meanwhile
        setTests(current);
      } catch {
        // (the server did not answer the list: run the tests this pane knows)
      }
      setOutcomes(await runTests(api, { document }, current));
    } finally {
      setRunning(false);
    }
  };

  const removeTest = async (name: string) => {
    const t = tests.find((x) => x.name === name);
    if (!t) return;
    try {
      await deleteTest(api, policyId, t);
      setTests((ts) => ts.filter((x) => x.id !== t.id));
      setTestsError(null);
    } catch (e) {
      setTestsError(`The test “${shortName(name)}” was not removed: ${e instanceof Error ? e.message : String(e)}`);
    }
  };

  const queued = items.some((it) => it.kind === "bot" && it.state === "queued");
  const events = eventsOf(document);
  return (
    <div className="chat" aria-label="Try the policy">
      <div>
        {sessionId && ran !== null && ran !== document && (
          <div className="banner info small" role="status">You changed the policy since this conversation started; restart to try your changes.</div>
        )}
        <div className="row" style={{ marginBottom: "0.5rem" }}>
          <label htmlFor={ids.seed} className="sr-only">Seed</label>
          <span className="small muted">Seed</span>
          <input id={ids.seed} type="number" min={0} value={seed} onChange={(e) => setSeed(Math.max(0, Number(e.target.value) || 0))} style={{ width: 80 }} />
          <button className="primary" onClick={() => void start()} disabled={!runnable} title={runnable ? "Run the current draft, unsaved changes included" : "Fix the JSON mistake first"}>{sessionId ? "Restart" : "Start conversation"}</button>
          <span className="grow" />
          <label htmlFor={ids.pace} className="small muted" style={{ margin: 0 }}>Pace</label>
          <select id={ids.pace} value={pace} onChange={(e) => setPace(Number(e.target.value))} style={{ width: 100 }}>
            {PACES.map(([l, ms]) => <option key={ms} value={ms}>{l}</option>)}
          </select>
        </div>
        {error && (
          <div className="banner error" role="alert">
            {error.text}
            {error.issues.length > 0 && (
              <ul>{error.issues.map((i, k) => <li key={k}>{i.message} <button className="link small" onClick={() => onJump(i.pointer)}>show step</button></li>)}</ul>
            )}
          </div>
        )}
      </div>
      <div className="chat-log" ref={logBox} role="log" aria-live="polite" aria-label="Conversation">
        {items.length === 0 && <p className="muted small" style={{ margin: "auto" }}>{sessionId ? "The bot has nothing to say yet." : "Start a conversation to try the policy."}</p>}
        {items.map((it, i) => {
          if (it.kind === "user") return <div key={i} className="bubble user">{it.text || <em>({it.intent})</em>}{it.text && it.intent && <span className="small"> · {it.intent}</span>}</div>;
          if (it.kind === "sys") {
            return (
              <div key={i} className={`sysline ${it.tone}`}>
                {it.text} {it.pointer !== null && <button className="link small" onClick={() => onJump(it.pointer!)}>show step</button>}
              </div>
            );
          }
          if (it.state === "queued") return null;
          return (
            <div key={i} className={`bubble bot ${it.state === "cut" ? "cut" : ""}`} data-seq={it.seq} aria-label={it.state === "cut" ? `cut off: ${payloadText(it.payload)}` : undefined}>
              {payloadText(it.payload)}
              {it.state === "cut" && <span className="cut-label">cut off</span>}
            </div>
          );
        })}
        {queued && <div className="bubble bot pending" aria-label="The bot is still talking">…</div>}
      </div>
      <form className="chat-input" onSubmit={send} aria-label="Say something to the bot">
        <label htmlFor={ids.text} className="sr-only">Your message</label>
        <input id={ids.text} placeholder={status === "ended" ? "The conversation has ended" : "Type a message…"} value={text} onChange={(e) => setText(e.target.value)} disabled={!sessionId || status === "ended"} />
        <label htmlFor={ids.intent} className="sr-only">Intent</label>
        <select id={ids.intent} value={intent} onChange={(e) => setIntent(e.target.value)} style={{ width: 130 }} disabled={!sessionId}>
          <option value="">(any intent)</option>
          {intents.map((n) => <option key={n} value={n}>{n}</option>)}
        </select>
        <button type="submit" className="primary" disabled={!sessionId || status === "ended"}>Send</button>
      </form>
      {events.length > 0 && <EventBar events={events} disabled={!sessionId || status === "ended"} onSend={(ev) => void deliver({ event: ev })} />}
      <div style={{ marginTop: "0.6rem", minHeight: 0 }}>
        <div className="row small" style={{ marginBottom: "0.4rem" }}>
          <span className="muted">Status: {status || "—"}</span>
          <span className="grow" />
          <button onClick={() => void saveAsTest()} disabled={!sessionId}>Save as test</button>
          <button onClick={() => void run()} disabled={tests.length === 0 || running}>{running ? "Running…" : `Run tests (${tests.length})`}</button>
        </div>
        {testsError && <div className="banner error small" role="alert">{testsError}</div>}
        <TabList label="Session details" tabs={TABS} value={tab} onChange={setTab} idPrefix="chat-tab" controls="chat-panel" style={{ padding: 0, background: "none" }} />
        <div className="chat-details" role="tabpanel" id="chat-panel" aria-labelledby={`chat-tab-${tab}`} tabIndex={0}>
          {tab === "vars" && (
            Object.keys(variables).length === 0 ? <p className="muted small">No variables yet.</p> : (
              <table className="kv" aria-label="Variables">
                <tbody>
                  {Object.entries(variables).map(([k, v]) => (
                    <tr key={k} className={changed.has(k) ? "changed" : ""}><td>{k}</td><td><code>{JSON.stringify(v)}</code></td></tr>
                  ))}
                </tbody>
              </table>
            )
          )}
          {tab === "trace" && (
            <ol className="small" aria-label="Execution trace" style={{ paddingLeft: "1.9rem", margin: 0 }}>
              {items.filter((it) => it.kind !== "sys").map((it, i) => (
                <li key={i}>
                  {it.kind === "user" ? <span className="muted">user: {it.text || it.intent}</span> : (
                    <>
                      {it.state === "cut" ? <s>{payloadText(it.payload)}</s> : payloadText(it.payload)}{" "}
                      {it.pointer !== null && <button className="link" onClick={() => onJump(it.pointer!)}>from {it.pointer}</button>}
                    </>
                  )}
                </li>
              ))}
            </ol>
          )}
          {tab === "why" && <WhyPanel plans={plans} onJump={onJump} />}
          {tab === "tests" && <TestsPanel tests={tests} outcomes={outcomes} onRemove={(name) => void removeTest(name)} />}
        </div>
      </div>
    </div>
  );
}
