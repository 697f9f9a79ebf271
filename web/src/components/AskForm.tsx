/** The form of an "Ask for" block: question, variable, answers, re-prompt, confirmation, changes. */
import { useEffect, useId, useState } from "react";
import type { Json, JsonObject } from "../api/types";
import { applyAsk, askErrors, compileAsk, intentFor, YES_NO, type AnswerKind, type Ask, type AskErrors } from "../dmpl/ask";
import { compileTemplate } from "../dmpl/template";
import { isObject } from "../dmpl/statements";
import { unknownNames } from "../dmpl/names";

interface Props {
  doc: Json;
  pointer: string;
  ask: Ask;
  known: string[];
  onEdit: (doc: Json, pointer: string) => void;
  onProblem: (message: string) => void;
}

const split = (s: string) => s.split(",").map((x) => x.trim()).filter((x) => x !== "");

function Text(props: { label: string; value: string; onChange: (v: string) => void; error?: string; hint?: string; known?: string[]; placeholder?: string }) {
  const id = useId();
  const r = props.known ? compileTemplate(props.value) : null;
  const missing = r && r.ok && props.known ? unknownNames(r.names, props.known) : [];
  return (
    <div className="field">
      <label htmlFor={id}>{props.label}</label>
      <input id={id} value={props.value} placeholder={props.placeholder} aria-invalid={props.error !== undefined} aria-describedby={id + "-m"} onChange={(e) => props.onChange(e.target.value)} />
      {props.error ? <div className="bad" id={id + "-m"} role="status">{props.error}</div> : props.hint ? <div className="hint" id={id + "-m"}>{props.hint}</div> : null}
      {!props.error && missing.map((m) => (
        <div key={m.name} className="warn-text" role="status">“{`{${m.name}}`}” is not a variable this policy sets{m.hint ? `; did you mean {${m.hint}}?` : "."}</div>
      ))}
    </div>
  );
}

/** Edits the block in a local draft and writes it to the document whenever it compiles. */
export function AskForm({ doc, pointer, ask, known, onEdit, onProblem }: Props) {
  const [draft, setDraft] = useState<Ask>(ask);
  const [errors, setErrors] = useState<AskErrors>({});
  // Bumped when the document changes the block from outside, so uncontrolled inputs re-read it.
  const [generation, setGeneration] = useState(0);
  const answerId = useId();
  const giveUpId = useId();
  const stmtKey = JSON.stringify(compileAsk(ask)) + String(ask.anytime) + JSON.stringify(ask.values);
  // Undo, redo or the code view changed the block: show what the document now says.
  useEffect(() => {
    if (JSON.stringify(compileAsk(draft)) + String(draft.anytime) + JSON.stringify(draft.values) !== stmtKey) {
      setDraft(ask);
      setGeneration((g) => g + 1);
    }
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [stmtKey]);
  const vars = known.includes(draft.variable) ? known : [...known, draft.variable];

  const update = (next: Ask) => {
    setDraft(next);
    const e = askErrors(next);
    setErrors(e);
    if (Object.keys(e).length > 0) return;
    const r = applyAsk(doc, pointer, ask, next);
    if (r.ok) onEdit(r.doc, r.pointer);
    else onProblem(r.message);
  };
  const set = <K extends keyof Ask>(k: K, v: Ask[K]) => update({ ...draft, [k]: v });
  const intents = isObject(doc) && isObject((doc as JsonObject).intents) ? ((doc as JsonObject).intents as JsonObject) : {};

  const setAnswer = (kind: AnswerKind | "yesno") => {
    if (kind === "yesno") {
      // Reuse the document's yes and no intents (and their examples) when it has them.
      const values = YES_NO.map((v) => {
        const ex = Array.isArray(intents[v.intent]) ? (intents[v.intent] as Json[]).filter((x): x is string => typeof x === "string" && x.toLowerCase() !== v.value) : null;
        return { ...v, synonyms: ex && ex.length > 0 ? ex : v.synonyms };
      });
      update({ ...draft, answer: "values", values });
    } else update({ ...draft, answer: kind, values: kind === "values" && draft.values.length === 0 ? [] : draft.values, anytime: kind === "values" && draft.anytime });
  };
  const isYesNo = draft.answer === "values" && draft.values.length === 2 && draft.values[0].intent === "yes" && draft.values[1].intent === "no";

  return (
    <div className="ask-form" role="group" aria-label="Ask for a value">
      <Text label="Question" value={draft.question} onChange={(v) => set("question", v)} error={errors.question} known={vars} hint="What the bot asks; {name} puts in a variable's value." />
      <Text label="Remember the answer as (variable)" value={draft.variable} onChange={(v) => {
        // Values keep their intents; new values get intents named after the new variable.
        update({ ...draft, variable: v.trim() });
      }} error={errors.variable} />
      <div className="field">
        <label htmlFor={answerId}>What counts as an answer</label>
        <select id={answerId} value={isYesNo ? "yesno" : draft.answer} onChange={(e) => setAnswer(e.target.value as AnswerKind | "yesno")}>
          <option value="values">one of these values</option>
          <option value="yesno">yes or no</option>
          <option value="text">any words (free text)</option>
          <option value="intent">any of the policy's intents</option>
        </select>
        {draft.answer === "intent" && <div className="hint">The answer is the name of the intent the NLU recognises.</div>}
      </div>
      {draft.answer === "values" && (
        <div className="field" role="group" aria-label="Answers that count">
          {draft.values.map((v, i) => (
            <div key={`${generation}-${i}`} className="value-row">
              <input aria-label={`Answer ${i + 1}`} value={v.value} placeholder="value, e.g. small" onChange={(e) => {
                const value = e.target.value;
                // A value typed for the first time gets its own intent, named after it.
                const intent = v.intent === "" || v.intent === intentFor(draft.variable, v.value) ? intentFor(draft.variable, value) : v.intent;
                set("values", draft.values.map((x, k) => (k === i ? { ...x, value, intent } : x)));
              }} />
              <input aria-label={`Answer ${i + 1}: also understood as`} defaultValue={v.synonyms.join(", ")} placeholder="other ways to say it, separated by commas" onChange={(e) => set("values", draft.values.map((x, k) => (k === i ? { ...x, synonyms: split(e.target.value) } : x)))} />
              <button type="button" className="link small" aria-label={`Remove answer ${i + 1}`} onClick={() => set("values", draft.values.filter((_, k) => k !== i))}>remove</button>
            </div>
          ))}
          <button type="button" className="small" onClick={() => {
            setDraft({ ...draft, values: [...draft.values, { value: "", intent: "", synonyms: [] }] });
          }}>+ Add an answer</button>
          {errors.values && <div className="bad" role="status">{errors.values}</div>}
          <div className="hint">Each answer is an intent of the policy (its examples: the value and the other ways to say it), so the NLU understands “a large one please” too.</div>
        </div>
      )}
      {draft.answer !== "text" && (
        <>
          <Text label="When the answer is not understood, say" value={draft.reprompt} onChange={(v) => set("reprompt", v)} error={errors.reprompt} known={vars} />
          <div className="field">
            <label htmlFor={giveUpId}>Give up after this many answers not understood (0: keep asking)</label>
            <input id={giveUpId} type="number" min={0} value={draft.tries} onChange={(e) => set("tries", Math.max(0, Math.floor(Number(e.target.value) || 0)))} />
            {errors.tries && <div className="bad" role="status">{errors.tries}</div>}
          </div>
          {draft.tries > 0 && (
            <>
              <div className="field">
                <label htmlFor={giveUpId + "-then"}>Then</label>
                <select id={giveUpId + "-then"} value={draft.giveUp} onChange={(e) => set("giveUp", e.target.value as Ask["giveUp"])}>
                  <option value="finish">finish the conversation</option>
                  <option value="value">use a value and go on</option>
                </select>
              </div>
              {draft.giveUp === "value" && <Text label="The value to use" value={draft.giveUpValue} onChange={(v) => set("giveUpValue", v)} />}
              <Text label="And say" value={draft.giveUpSay} onChange={(v) => set("giveUpSay", v)} error={errors.giveUpSay} known={vars} />
            </>
          )}
        </>
      )}
      <Text label="After an answer is understood, say (optional)" value={draft.confirm} onChange={(v) => set("confirm", v)} error={errors.confirm} known={vars} placeholder="{size}, got it." />
      <div className="field">
        <label className="check">
          <input type="checkbox" checked={draft.anytime} disabled={draft.answer !== "values"} onChange={(e) => set("anytime", e.target.checked)} />
          The user may change this at any time
        </label>
        <div className="hint">
          {draft.answer !== "values"
            ? "Only for answers from a list of values."
            : "Later, even during another question, “actually large” changes the answer; then the conversation starts over from the top, skipping questions already answered and steps marked “only once”."}
        </div>
      </div>
    </div>
  );
}
