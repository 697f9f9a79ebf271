import { useState, type FormEvent } from "react";
import type { Json, JsonObject } from "../api/types";
import { isObject } from "../dmpl/statements";
import type { LocatedIssue } from "../state/issues";
import { EventsList } from "./EventsList";
import { ExprField, NumberField } from "./fields";

interface Props {
  doc: JsonObject;
  issues: LocatedIssue[];
  onChange: (doc: Json, field: string) => void;
}

function IssuesAt({ issues, prefix }: { issues: LocatedIssue[]; prefix: string }) {
  const mine = issues.filter((i) => i.pointer === prefix || i.pointer.startsWith(prefix + "/"));
  return (
    <>
      {mine.map((i, k) => (
        <div key={k} className={`issue ${i.severity}`}>{i.message}{i.suggestion ? ` — suggestion: ${i.suggestion}` : ""}</div>
      ))}
    </>
  );
}

function AddName({ label, onAdd, placeholder }: { label: string; onAdd: (name: string) => void; placeholder: string }) {
  const [name, setName] = useState("");
  const submit = (e: FormEvent) => {
    e.preventDefault();
    if (name.trim()) {
      onAdd(name.trim());
      setName("");
    }
  };
  return (
    <form className="row" onSubmit={submit} style={{ marginTop: "0.5rem" }}>
      <input aria-label={label} placeholder={placeholder} value={name} onChange={(e) => setName(e.target.value)} style={{ maxWidth: 260 }} />
      <button type="submit">{label}</button>
    </form>
  );
}

/** The default classifier's threshold when a document sets none (`dmpl_core.nlu`). */
const DEFAULT_THRESHOLD = 0.3;

/** Fluents (starting values), utility rules, intents with examples (and how sure the
 * classifier must be), and components. */
export function DataPanels({ doc, issues, onChange }: Props) {
  const fluents = isObject(doc.fluents) ? doc.fluents : {};
  const utility = Array.isArray(doc.utility) ? doc.utility : [];
  const intents = isObject(doc.intents) ? doc.intents : {};
  const components = isObject(doc.components) ? doc.components : {};
  const nlu = isObject(doc.nlu) ? doc.nlu : {};
  const put = (key: string, value: Json | undefined, field: string) => {
    const next: JsonObject = { ...doc };
    if (value === undefined) delete next[key];
    else next[key] = value;
    onChange(next, field);
  };

  return (
    <div className="page" style={{ maxWidth: 900, padding: "1rem 1.4rem" }}>
      <section aria-labelledby="fluents-title" style={{ marginBottom: "1.6rem" }}>
        <h2 id="fluents-title">Fluents</h2>
        <p className="muted small">What the bot knows when a conversation starts (taken as written).</p>
        <IssuesAt issues={issues} prefix="/fluents" />
        {Object.entries(fluents).map(([name, value]) => (
          <div key={name} className="row" style={{ alignItems: "flex-start" }}>
            <div className="grow"><ExprField label={name} value={value} onChange={(v) => put("fluents", { ...fluents, [name]: v }, `fluent:${name}`)} /></div>
            <button className="danger" style={{ marginTop: "1.4rem" }} aria-label={`Remove fluent ${name}`} onClick={() => {
              const next = { ...fluents };
              delete next[name];
              put("fluents", Object.keys(next).length ? next : undefined, "fluents");
            }}>Remove</button>
          </div>
        ))}
        <AddName label="Add fluent" placeholder="name, e.g. greeted" onAdd={(n) => put("fluents", { ...fluents, [n]: false }, "fluents")} />
      </section>

      <section aria-labelledby="utility-title" style={{ marginBottom: "1.6rem" }}>
        <h2 id="utility-title">Utility rules</h2>
        <p className="muted small">What counts as progress: planning forks choose the option that earns the most.</p>
        <IssuesAt issues={issues} prefix="/utility" />
        {utility.map((rule, i) => {
          const r = isObject(rule) ? rule : {};
          const setRule = (next: JsonObject) => put("utility", utility.map((x, k) => (k === i ? next : x)), `utility:${i}`);
          return (
            <div key={i} className="card" style={{ marginBottom: "0.5rem", padding: "0.6rem 0.8rem" }}>
              {"fluent" in r ? (
                <ExprField label={`Rule ${i + 1}: points along a fluent (JSON)`} value={r} onChange={(v) => isObject(v) && setRule(v)} />
              ) : (
                <div className="row" style={{ alignItems: "flex-start" }}>
                  <div className="grow"><ExprField label={`Rule ${i + 1}: when`} value={r.if ?? true} onChange={(v) => setRule({ ...r, if: v })} /></div>
                  <div style={{ width: 120 }}><NumberField label="reward" value={typeof r.reward === "number" ? r.reward : 0} onChange={(v) => setRule({ ...r, reward: v })} /></div>
                </div>
              )}
              <button className="danger" onClick={() => put("utility", utility.filter((_, k) => k !== i), "utility")} aria-label={`Remove rule ${i + 1}`}>Remove rule</button>
            </div>
          );
        })}
        <button onClick={() => put("utility", [...utility, { if: "greeted", reward: 10 }], "utility")}>Add a rule</button>
      </section>

      <section aria-labelledby="intents-title" style={{ marginBottom: "1.6rem" }}>
        <h2 id="intents-title">Intents</h2>
        <p className="muted small">What users mean, with example utterances (one per line) that teach the bot to recognise it.</p>
        <IssuesAt issues={issues} prefix="/intents" />
        {Object.entries(intents).map(([label, examples]) => {
          const lines = Array.isArray(examples) ? examples.map(String).join("\n") : "";
          return (
            <div key={label} className="field">
              <div className="row">
                <label htmlFor={`intent-${label}`} className="grow"><strong>{label}</strong></label>
                <button className="link small" onClick={() => {
                  const next = { ...intents };
                  delete next[label];
                  put("intents", next, "intents");
                }}>remove</button>
              </div>
              <textarea id={`intent-${label}`} value={lines} onChange={(e) => put("intents", { ...intents, [label]: e.target.value.split("\n") }, `intent:${label}`)} />
            </div>
          );
        })}
        <AddName label="Add intent" placeholder="label, e.g. answer.yes" onAdd={(n) => put("intents", { ...intents, [n]: [] }, "intents")} />
        <div style={{ maxWidth: 420, marginTop: "0.8rem" }}>
          <NumberField
            label="How sure the bot must be before it takes words as an intent (0 to 1)"
            value={typeof nlu.threshold === "number" ? nlu.threshold : DEFAULT_THRESHOLD}
            min={0} max={1} step={0.05}
            onChange={(v) => put("nlu", { ...nlu, threshold: v }, "nlu")}
          />
          <p className="muted small">Lower: more guesses, some wrong. Higher: more “I didn’t get that”. {DEFAULT_THRESHOLD} when not set.</p>
          <IssuesAt issues={issues} prefix="/nlu" />
        </div>
      </section>

      <EventsList doc={doc} />
      <section aria-labelledby="components-title">
        <h2 id="components-title">Components</h2>
        <p className="muted small">Reusable parts, run with “Run a component”. Edit them in the outline.</p>
        <ul>{Object.keys(components).map((c) => <li key={c}>{c}</li>)}</ul>
        <AddName label="Add component" placeholder="name, e.g. AskFlavor" onAdd={(n) => put("components", { ...components, [n]: { "@act": "`…`" } }, "components")} />
      </section>
    </div>
  );
}
