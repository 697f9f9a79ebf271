import { useId, useState } from "react";
import { isLocked, noteText, withLock } from "../dmpl/locks";
import type { Json, JsonObject } from "../api/types";
import { getAt } from "../dmpl/pointer";
import { EFFECT_LABELS, EFFECTS, effectOf, isObject, newStatement, type Effect } from "../dmpl/statements";
import { isLiteral, literalText, statementWords, toLiteral } from "../dmpl/words";
import type { LocatedIssue } from "../state/issues";
import { ExprField, NumberField, TextField } from "./fields";
import { ReplyFields, isReply } from "./ReplyFields";
import { Words } from "./Words";

const FLAGS = ["if", "await", "once", "id", "note"];

/** The statement with another effect, keeping its conditions, id and note. */
export function changeEffect(stmt: JsonObject, effect: Effect): JsonObject {
  const out: JsonObject = {};
  for (const k of FLAGS) if (k in stmt) out[k] = stmt[k];
  const fresh = newStatement(effect);
  for (const [k, v] of Object.entries(fresh)) if (!FLAGS.includes(k)) out[k] = v;
  return out;
}

function withKey(stmt: JsonObject, key: string, value: Json | undefined): JsonObject {
  const out: JsonObject = { ...stmt };
  if (value === undefined) delete out[key];
  else out[key] = value;
  return out;
}

interface Props {
  doc: Json;
  pointer: string;
  issues: LocatedIssue[];
  components: string[];
  onChange: (stmt: Json, field: string) => void;
  onApply: (issue: LocatedIssue) => void;
  canApply: (issue: LocatedIssue) => boolean;
  onAddAfter: (effect: Effect) => void;
  onAddInside: (effect: Effect) => void;
  onDuplicate: () => void;
  onDelete: () => void;
  canDelete: boolean;
  onMove: (delta: -1 | 1) => void;
}

type Scheme = "greedy" | "depth" | "random" | "mcts";
function schemeKind(s: Json | undefined): Scheme {
  if (isObject(s)) {
    if ("depth" in s) return "depth";
    if ("mcts" in s) return "mcts";
    if (s.random === true) return "random";
  }
  return "greedy";
}

function Condition({ stmt, set }: { stmt: JsonObject; set: (key: string, v: Json | undefined) => void }) {
  const id = useId();
  const cond = stmt.if;
  const says = Array.isArray(cond) && cond[0] === "input" && cond.length === 2 && isLiteral(cond[1]) ? literalText(cond[1] as string) : null;
  const mode = cond === undefined ? "always" : says !== null ? "says" : "expr";
  return (
    <>
      <div className="field">
        <label htmlFor={id}>Only when</label>
        <select id={id} value={mode} onChange={(e) => {
          const m = e.target.value;
          set("if", m === "always" ? undefined : m === "says" ? ["input", "`yes`"] : cond ?? true);
        }}>
          <option value="always">always</option>
          <option value="says">the user says…</option>
          <option value="expr">a condition holds…</option>
        </select>
      </div>
      {mode === "says" && (
        <TextField label="The user says (an intent or the words)" value={says ?? ""} onChange={(v) => set("if", ["input", toLiteral(v)])} />
      )}
      {mode === "expr" && <ExprField label="Condition" value={cond} onChange={(v) => set("if", v)} />}
    </>
  );
}

/** A form for the selected statement's fields, in plain words. */
export function Inspector(p: Props) {
  const raw = getAt(p.doc, p.pointer);
  const addId = useId();
  const kindId = useId();
  const schemeId = useId();
  const componentId = useId();
  const [addKind, setAddKind] = useState<Effect>("@act");
  if (raw === undefined) return <p className="muted">Select a step in the outline to edit it.</p>;
  const stmt: JsonObject = isObject(raw) ? raw : {};
  const effect = effectOf(stmt);
  const set = (key: string, v: Json | undefined) => p.onChange(withKey(stmt, key, v), key);
  const awaitInput = Array.isArray(stmt.await) && stmt.await.length === 1 && stmt.await[0] === "input";
  const container = effect === "@do" || effect === "@fork";

  return (
    <section className="inspector" aria-label="Selected step">
      <h2>{effect ? EFFECT_LABELS[effect] : "A step"}</h2>
      <p className="sentence"><Words words={statementWords(stmt)} /></p>
      <div className="toolbar" role="toolbar" aria-label="Step actions">
        <button onClick={() => p.onMove(-1)} aria-label="Move up" title="Move up (Alt+↑)">↑</button>
        <button onClick={() => p.onMove(1)} aria-label="Move down" title="Move down (Alt+↓)">↓</button>
        <button onClick={p.onDuplicate}>Duplicate</button>
        <button className="danger" onClick={p.onDelete} disabled={!p.canDelete}>Delete</button>
      </div>
      <div className="row" style={{ marginBottom: "0.8rem" }}>
        <label htmlFor={addId} className="sr-only">Kind of step to add</label>
        <select id={addId} value={addKind} onChange={(e) => setAddKind(e.target.value as Effect)} className="grow">
          {EFFECTS.map((e) => <option key={e} value={e}>{EFFECT_LABELS[e]}</option>)}
        </select>
        <button onClick={() => p.onAddAfter(addKind)}>Add after</button>
        <button onClick={() => p.onAddInside(addKind)} title={container ? undefined : "Turns this step into a sequence of steps"}>Add inside</button>
      </div>

      {p.issues.length > 0 && (
        <div aria-label="Problems with this step" role="group">
          {p.issues.map((i, k) => (
            <div key={k} className={`issue ${i.severity}`} role={i.severity === "error" ? "alert" : undefined}>
              <strong>{i.severity === "error" ? "Problem" : "Warning"}:</strong> {i.message}
              {i.suggestion && (
                <div className="row" style={{ marginTop: "0.3rem" }}>
                  <span className="grow">Suggestion: <code>{i.suggestion}</code></span>
                  {p.canApply(i) && <button onClick={() => p.onApply(i)}>Apply suggestion</button>}
                </div>
              )}
            </div>
          ))}
        </div>
      )}

      <div className="section-title">What it does</div>
      <div className="field">
        <label htmlFor={kindId}>Kind of step</label>
        <select id={kindId} value={effect ?? ""} onChange={(e) => p.onChange(changeEffect(stmt, e.target.value as Effect), "kind")}>
          {effect === null && <option value="">(none — choose one)</option>}
          {EFFECTS.map((e) => <option key={e} value={e}>{EFFECT_LABELS[e]}</option>)}
        </select>
      </div>
      {effect === "@act" && isReply(stmt["@act"]) && <ReplyFields payload={stmt["@act"]} onChange={(v) => set("@act", v)} />}
      {effect === "@act" && !isReply(stmt["@act"]) && <ExprField label="Say" text value={stmt["@act"]} onChange={(v) => set("@act", v)} hint="The words the bot says, or any JSON payload for the client." />}
      {effect === "@set" && (
        <>
          <ExprField label="Remember as (variable name)" text value={stmt["@set"]} onChange={(v) => set("@set", v)} />
          <ExprField label="Value" value={stmt.val} onChange={(v) => set("val", v)} hint="A value or expression, e.g. true, 3 or [&quot;get&quot;, &quot;`text`&quot;, &quot;_input&quot;]" />
        </>
      )}
      {effect === "@def" && <ExprField label="Name and parameters" value={stmt["@def"]} onChange={(v) => set("@def", v)} hint="The body is the step inside." />}
      {(effect === "@run" || effect === "@use") && (
        <>
          <div className="field">
            <label htmlFor={componentId}>Component</label>
            <select id={componentId} value={isLiteral(stmt[effect]) ? literalText(stmt[effect] as string) : ""} onChange={(e) => set(effect, toLiteral(e.target.value))}>
              {!isLiteral(stmt[effect]) && <option value="">(computed)</option>}
              {isLiteral(stmt[effect]) && !p.components.includes(literalText(stmt[effect] as string)) && (
                <option value={literalText(stmt[effect] as string)}>{literalText(stmt[effect] as string)} (missing)</option>
              )}
              {p.components.map((c) => <option key={c} value={c}>{c}</option>)}
            </select>
          </div>
          {effect === "@run" ? (
            <ExprField label="Arguments (optional)" value={stmt.args} onChange={(v) => set("args", v)} />
          ) : (
            <ExprField label="Import (optional)" value={stmt.import} onChange={(v) => set("import", v)} />
          )}
        </>
      )}
      {effect === "@pop" && <ExprField label="Give back" value={stmt["@pop"]} onChange={(v) => set("@pop", v)} hint="null finishes without a value." />}
      {effect === "@hop" && <NumberField label="How many levels up to repeat" min={1} value={typeof stmt["@hop"] === "number" ? stmt["@hop"] : 1} onChange={(v) => set("@hop", v)} />}
      {effect === "@fork" && (
        <>
          <div className="field">
            <label htmlFor={schemeId}>How to choose</label>
            <select id={schemeId} value={schemeKind(stmt.scheme)} onChange={(e) => {
              const k = e.target.value as Scheme;
              set("scheme", k === "greedy" ? undefined : k === "depth" ? { depth: 3 } : k === "random" ? { random: true } : { mcts: { iterations: 200, depth: 3 } });
            }}>
              <option value="greedy">the first option that applies</option>
              <option value="depth">the best option, looking ahead</option>
              <option value="mcts">the best option, by trying many futures</option>
              <option value="random">an option at random</option>
            </select>
          </div>
          {schemeKind(stmt.scheme) === "depth" && isObject(stmt.scheme) && (
            <NumberField label="Steps to look ahead" min={1} value={Number(stmt.scheme.depth) || 1} onChange={(v) => set("scheme", { depth: v })} />
          )}
        </>
      )}

      <div className="section-title">When</div>
      <Condition stmt={stmt} set={set} />
      <div className="field">
        <label className="check">
          <input type="checkbox" checked={"await" in stmt} onChange={(e) => set("await", e.target.checked ? ["input"] : undefined)} />
          Wait for the user’s answer first
        </label>
      </div>
      {"await" in stmt && !awaitInput && <ExprField label="Wait until" value={stmt.await} onChange={(v) => set("await", v)} />}
      <div className="field">
        <label className="check">
          <input type="checkbox" checked={stmt.once === true} onChange={(e) => set("once", e.target.checked ? true : undefined)} />
          Only once per conversation
        </label>
      </div>

      <div className="section-title">For people</div>
      <TextField label="Note" multiline value={noteText(stmt.note)} placeholder="A comment for writers; the bot ignores it."
        onChange={(v) => set("note", withLock(v, isLocked(stmt.note)))} />
      <div className="field">
        <label className="check">
          <input type="checkbox" checked={isLocked(stmt.note)} onChange={(e) => set("note", withLock(noteText(stmt.note), e.target.checked))} />
          Keep this step when a policy is learned from this one (locked)
        </label>
      </div>
      <TextField label="Name of this step (id, optional)" value={typeof stmt.id === "string" ? stmt.id : ""} onChange={(v) => set("id", v === "" ? undefined : v)} />
    </section>
  );
}
