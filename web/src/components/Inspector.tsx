import { useId, useState } from "react";
import { isLocked, noteText, withLock } from "../dmpl/locks";
import type { Json, JsonObject } from "../api/types";
import { getAt, setAt as setAtPointer } from "../dmpl/pointer";
import { EFFECT_LABELS, EFFECTS, effectOf, isObject } from "../dmpl/statements";
import { isLiteral, literalText, statementWords, toLiteral } from "../dmpl/words";
import type { LocatedIssue } from "../state/issues";
import { askPointerFor, readAsk, readHandler } from "../dmpl/ask";
import type { Kind } from "../dmpl/edits";
import { suggestionLabel } from "../dmpl/suggest";
import { AskForm } from "./AskForm";
import { ExprField, NumberField, TextField } from "./fields";
import { ConditionField, TemplateField, ValueField } from "./plainFields";
import { ReplyFields, isReply } from "./ReplyFields";
import { Words } from "./Words";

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
  /** An edit beyond the statement (intents, the root fork); `select` is the step's pointer after it. */
  onEditDoc: (doc: Json, select: string, field?: string) => void;
  onKind: (kind: Kind) => void;
  onProblem: (message: string) => void;
  onSelect: (pointer: string) => void;
  /** Variable names the policy sets. */
  known: string[];
  onApply: (issue: LocatedIssue) => void;
  canApply: (issue: LocatedIssue) => boolean;
  onAddAfter: (kind: Kind) => void;
  onAddInside: (kind: Kind) => void;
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

/** The step with the other order: wait for the answer first, then check the condition. */
export function waitThenCheck(stmt: JsonObject): JsonObject {
  const outer: JsonObject = {};
  for (const k of ["id", "note", "once"]) if (k in stmt) outer[k] = stmt[k];
  const inner: JsonObject = {};
  for (const [k, v] of Object.entries(stmt)) if (!["id", "note", "once", "await"].includes(k)) inner[k] = v;
  return { await: stmt.await ?? ["input"], ...outer, "@do": [inner] };
}

const KIND_LABELS: [Kind, string][] = [["ask", "Ask for a value"], ...EFFECTS.map((e): [Kind, string] => [e, EFFECT_LABELS[e]])];

/** A form for the selected statement's fields, in plain words. */
export function Inspector(p: Props) {
  const raw = getAt(p.doc, p.pointer);
  const addId = useId();
  const kindId = useId();
  const schemeId = useId();
  const componentId = useId();
  const [addKind, setAddKind] = useState<Kind>("@act");
  if (raw === undefined) return <p className="muted">Select a step in the outline to edit it.</p>;
  const stmt: JsonObject = isObject(raw) ? raw : {};
  const effect = effectOf(stmt);
  const set = (key: string, v: Json | undefined) => p.onChange(withKey(stmt, key, v), key);
  const awaitInput = Array.isArray(stmt.await) && stmt.await.length === 1 && stmt.await[0] === "input";
  const container = effect === "@do" || effect === "@fork";
  const intents: JsonObject = isObject(p.doc) && isObject((p.doc as JsonObject).intents) ? ((p.doc as JsonObject).intents as JsonObject) : {};
  const ask = readAsk(stmt, intents, p.doc);

  return (
    <section className="inspector" aria-label="Selected step">
      <h2>{ask ? "Ask for a value" : effect ? EFFECT_LABELS[effect] : "A step"}</h2>
      <p className="sentence"><Words words={statementWords(stmt)} /></p>
      <div className="toolbar" role="toolbar" aria-label="Step actions">
        <button onClick={() => p.onMove(-1)} aria-label="Move up" title="Move up (Alt+↑)">↑</button>
        <button onClick={() => p.onMove(1)} aria-label="Move down" title="Move down (Alt+↓)">↓</button>
        <button onClick={p.onDuplicate}>Duplicate</button>
        <button className="danger" onClick={p.onDelete} disabled={!p.canDelete}>Delete</button>
      </div>
      <div className="row" style={{ marginBottom: "0.8rem" }}>
        <label htmlFor={addId} className="sr-only">Kind of step to add</label>
        <select id={addId} value={addKind} onChange={(e) => setAddKind(e.target.value as Kind)} className="grow">
          {KIND_LABELS.map(([k, l]) => <option key={k} value={k}>{l}</option>)}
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
                  <span className="grow">{suggestionLabel(i) ? null : <>Suggestion: <code>{i.suggestion}</code></>}</span>
                  {p.canApply(i) && <button onClick={() => p.onApply(i)}>{suggestionLabel(i) ?? "Apply suggestion"}</button>}
                </div>
              )}
            </div>
          ))}
        </div>
      )}

      <div className="section-title">What it does</div>
      <div className="field">
        <label htmlFor={kindId}>Kind of step</label>
        <select id={kindId} value={ask ? "ask" : effect ?? ""} onChange={(e) => p.onKind(e.target.value as Kind)}>
          {effect === null && <option value="">(none — choose one)</option>}
          {KIND_LABELS.map(([k, l]) => <option key={k} value={k}>{l}</option>)}
        </select>
      </div>
      {readHandler(stmt) && (() => {
        const h = readHandler(stmt)!;
        const at = askPointerFor(p.doc, h.variable);
        return (
          <div className="notice" role="note">
            This branch is part of the question that fills <strong>{h.variable}</strong> (“The user may change this at any time”): change it there.
            {at && <button type="button" className="small" onClick={() => p.onSelect(at)}>Show the question</button>}
          </div>
        );
      })()}
      {ask && <AskForm doc={p.doc} pointer={p.pointer} ask={ask} known={p.known} onEdit={(d, ptr) => p.onEditDoc(d, ptr, "ask")} onProblem={p.onProblem} />}
      {effect === "@act" && isReply(stmt["@act"]) && <ReplyFields payload={stmt["@act"]} onChange={(v) => set("@act", v)} known={p.known} />}
      {effect === "@act" && !isReply(stmt["@act"]) && <TemplateField label="Say" value={stmt["@act"]} onChange={(v) => set("@act", v)} known={p.known} />}
      {effect === "@set" && (
        <>
          {isLiteral(stmt["@set"]) || stmt["@set"] === undefined ? (
            <TextField label="Remember as (variable name)" value={isLiteral(stmt["@set"]) ? literalText(stmt["@set"] as string) : ""} onChange={(v) => set("@set", toLiteral(v.trim()))} />
          ) : (
            <ExprField label="Remember as (advanced: names)" value={stmt["@set"]} onChange={(v) => set("@set", v)} />
          )}
          <ValueField label="Value" value={stmt.val} onChange={(v) => set("val", v)} known={p.known} />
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
      {effect === "@fork" && !ask && (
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

      {!ask && (
        <>
          <div className="section-title">When</div>
          <ConditionField value={stmt.if} onChange={(v) => set("if", v)} intents={intents} known={p.known}
            onIntents={(next, cond) => {
              const withIntents = isObject(p.doc) ? { ...(p.doc as JsonObject), intents: next } : p.doc;
              p.onEditDoc(setAtPointer(withIntents, p.pointer, { ...stmt, if: cond }), p.pointer, "intents");
            }} />
          <div className="field">
            <label className="check">
              <input type="checkbox" checked={"await" in stmt} onChange={(e) => set("await", e.target.checked ? ["input"] : undefined)} />
              Wait for the user’s answer first
            </label>
          </div>
          {"await" in stmt && !awaitInput && <ExprField label="Wait until" value={stmt.await} onChange={(v) => set("await", v)} />}
          {"await" in stmt && "if" in stmt && (
            <div className="notice" role="note">
              “Only when” is checked <strong>before</strong> waiting: it is about what was known before the answer, not the answer.
              <button type="button" className="small" onClick={() => p.onChange(waitThenCheck(stmt), "order")}>Wait first, then check</button>
            </div>
          )}
        </>
      )}
      <div className="field">
        <label className="check">
          <input type="checkbox" checked={stmt.once === true} onChange={(e) => set("once", e.target.checked ? true : undefined)} />
          Only once per conversation
        </label>
        <div className="hint">Once it has run, this step is skipped for the rest of the conversation, also when the conversation starts over from the top.</div>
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
