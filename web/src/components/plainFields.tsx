/**
 * Fields that let a writer type values, conditions and Say text without DMPL's JSON: templates
 * with {placeholders}, a value that is text or a variable (chosen apart, never by backticks),
 * conditions built in words or typed in the readable syntax. JSON stays as the advanced escape.
 */
import { useEffect, useId, useState } from "react";
import type { Json, JsonObject } from "../api/types";
import { parseExpr, printExpr } from "../dmpl/expr";
import { unknownNames } from "../dmpl/names";
import { COMPARISONS, compileCondition, compileValue, readCondition, readValue, type Clause, type Comparison, type Condition, type PlainValue } from "../dmpl/plain";
import { compileTemplate, templateOf } from "../dmpl/template";
import { exprWords, isLiteral, literalText, toLiteral } from "../dmpl/words";
import { ExprField } from "./fields";
import { Words } from "./Words";

const key = (v: Json | undefined) => (v === undefined ? "" : JSON.stringify(v));

/** A message under a field, tied to it for screen readers. */
function FieldMessage({ id, error, hint }: { id: string; error: string | null; hint?: React.ReactNode }) {
  if (error) return <div className="bad" id={id} role="status">{error}</div>;
  return hint ? <div className="hint" id={id}>{hint}</div> : null;
}

/** Names a template uses that the policy never sets, as a warning under the field. */
function UnknownNames({ text, known }: { text: string; known: string[] }) {
  const r = compileTemplate(text);
  if (!r.ok) return null;
  const missing = unknownNames(r.names, known);
  if (missing.length === 0) return null;
  return (
    <div className="warn-text" role="status">
      {missing.map((m) => (
        <div key={m.name}>“{`{${m.name}}`}” is not a variable this policy sets{m.hint ? <>; did you mean <strong>{`{${m.hint}}`}</strong>?</> : "."}</div>
      ))}
    </div>
  );
}

interface TemplateProps {
  label: string;
  value: Json | undefined;
  onChange: (v: Json) => void;
  known: string[];
  hint?: string;
  multiline?: boolean;
}

/** Text with {placeholders}; a value that is no template is shown in the syntax or as JSON. */
export function TemplateField({ label, value, onChange, known, hint }: TemplateProps) {
  const id = useId();
  const shown = value === undefined ? "" : templateOf(value);
  const [text, setText] = useState(shown ?? "");
  const [error, setError] = useState<string | null>(null);
  const [advanced, setAdvanced] = useState(shown === null);
  useEffect(() => {
    const mine = compileTemplate(text);
    if (!(mine.ok && key(mine.value) === key(value))) {
      const t = value === undefined ? "" : templateOf(value);
      if (t !== null) setText(t);
      setAdvanced(t === null);
      setError(null);
    }
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key(value)]);
  if (advanced) {
    return (
      <div>
        <ExprField label={`${label} (advanced: JSON)`} value={value} onChange={onChange} />
        {templateOf(value) !== null && <button type="button" className="link small" onClick={() => setAdvanced(false)}>back to plain text</button>}
      </div>
    );
  }
  return (
    <div className="field">
      <div className="row">
        <label htmlFor={id} className="grow">{label}</label>
        <button type="button" className="link small" onClick={() => setAdvanced(true)}>advanced (JSON)</button>
      </div>
      <input id={id} value={text} aria-invalid={error !== null} aria-describedby={id + "-m"} onChange={(e) => {
        setText(e.target.value);
        const r = compileTemplate(e.target.value);
        if (r.ok) {
          setError(null);
          onChange(r.value);
        } else setError(r.message);
      }} />
      <FieldMessage id={id + "-m"} error={error} hint={hint ?? "Put a variable in braces to say its value: {size}. Write {{ or }} for a brace."} />
      {!error && <UnknownNames text={text} known={known} />}
    </div>
  );
}

type ValueMode = PlainValue["kind"] | "expr" | "json";
const VALUE_MODES: [ValueMode, string][] = [
  ["text", "text"],
  ["variable", "a variable"],
  ["number", "a number"],
  ["yesno", "yes or no"],
  ["words", "the user’s words"],
  ["intent", "the user’s intent"],
  ["nothing", "nothing (not known)"],
  ["expr", "a formula"],
  ["json", "advanced: JSON"],
];

function modeOf(v: Json | undefined): ValueMode {
  if (v === undefined) return "text";
  const p = readValue(v);
  if (p) return p.kind;
  return printExpr(v) !== null ? "expr" : "json";
}

export function defaultValue(m: ValueMode): PlainValue | null {
  switch (m) {
    case "text": return { kind: "text", text: "" };
    case "variable": return { kind: "variable", name: "" };
    case "number": return { kind: "number", n: 0 };
    case "yesno": return { kind: "yesno", yes: true };
    case "words": return { kind: "words" };
    case "intent": return { kind: "intent" };
    case "nothing": return { kind: "nothing" };
    default: return null;
  }
}

interface ValueProps {
  label: string;
  value: Json | undefined;
  onChange: (v: Json) => void;
  known: string[];
}

/** A value: text is text, a variable is chosen by name (shown as a chip), or a formula / JSON. */
export function ValueField({ label, value, onChange, known }: ValueProps) {
  const id = useId();
  const [mode, setMode] = useState<ValueMode>(() => modeOf(value));
  const [draft, setDraft] = useState(() => (value === undefined ? "" : draftOf(mode, value)));
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    if (mode !== "json" && key(compiled(mode, draft)) !== key(value)) {
      const m = modeOf(value);
      setMode(m);
      setDraft(value === undefined ? "" : draftOf(m, value));
      setError(null);
    }
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key(value)]);

  const commit = (m: ValueMode, d: string) => {
    setDraft(d);
    const r = compileDraft(m, d);
    if (r.ok) {
      setError(null);
      onChange(r.value);
    } else setError(r.message);
  };
  if (mode === "json") {
    return (
      <div>
        <ExprField label={`${label} (advanced: JSON)`} value={value} onChange={onChange} />
        <button type="button" className="link small" onClick={() => { setMode("text"); commit("text", ""); }}>back to a plain value</button>
      </div>
    );
  }
  const listId = id + "-names";
  return (
    <div className="field">
      <div className="row">
        <label htmlFor={id} className="grow">{label}</label>
        <label htmlFor={id + "-kind"} className="sr-only">{label}: kind of value</label>
        <select id={id + "-kind"} className="small" value={mode} onChange={(e) => {
          const m = e.target.value as ValueMode;
          setMode(m);
          const d = m === "expr" ? (value !== undefined ? printExpr(value) ?? "" : "") : m === "number" ? "0" : m === "yesno" ? "true" : "";
          if (m !== "json") commit(m, d);
        }}>
          {VALUE_MODES.map(([m, l]) => <option key={m} value={m}>{l}</option>)}
        </select>
      </div>
      {mode === "text" && <input id={id} value={draft} aria-invalid={error !== null} onChange={(e) => commit("text", e.target.value)} />}
      {mode === "variable" && (
        <span className="chip-input">
          <input id={id} className="chip" list={listId} value={draft} placeholder="variable name" aria-invalid={error !== null} onChange={(e) => commit("variable", e.target.value)} />
          <datalist id={listId}>{known.map((n) => <option key={n} value={n} />)}</datalist>
        </span>
      )}
      {mode === "number" && <input id={id} type="number" value={draft} onChange={(e) => commit("number", e.target.value)} />}
      {mode === "yesno" && (
        <select id={id} value={draft} onChange={(e) => commit("yesno", e.target.value)}>
          <option value="true">yes (true)</option>
          <option value="false">no (false)</option>
        </select>
      )}
      {mode === "expr" && <input id={id} className="code" value={draft} spellCheck={false} aria-invalid={error !== null} onChange={(e) => commit("expr", e.target.value)} />}
      {(mode === "words" || mode === "intent" || mode === "nothing") && <input id={id} value={VALUE_MODES.find(([m]) => m === mode)?.[1] ?? ""} readOnly />}
      <FieldMessage id={id + "-m"} error={error} hint={mode === "expr" && value !== undefined ? <>Reads: <Words words={exprWords(value)} /></> : mode === "text" ? "Plain text; {name} puts a variable's value in it." : undefined} />
    </div>
  );
}

function draftOf(mode: ValueMode, v: Json): string {
  const p = readValue(v);
  if (mode === "text" && p?.kind === "text") return p.text;
  if (mode === "variable" && p?.kind === "variable") return p.name;
  if (mode === "number" && typeof v === "number") return String(v);
  if (mode === "yesno") return String(v === true);
  if (mode === "expr") return printExpr(v) ?? "";
  return "";
}

function compileDraft(mode: ValueMode, d: string): { ok: true; value: Json } | { ok: false; message: string } {
  switch (mode) {
    case "text": return compileValue({ kind: "text", text: d });
    case "variable": return compileValue({ kind: "variable", name: d.trim() });
    case "number": return d.trim() === "" ? { ok: false, message: "Write a number." } : compileValue({ kind: "number", n: Number(d) });
    case "yesno": return { ok: true, value: d === "true" };
    case "words": return compileValue({ kind: "words" });
    case "intent": return compileValue({ kind: "intent" });
    case "nothing": return { ok: true, value: null };
    case "expr": {
      const r = parseExpr(d);
      return r.ok ? r : { ok: false, message: r.message };
    }
    case "json": return { ok: false, message: "" };
  }
}

function compiled(mode: ValueMode, d: string): Json | undefined {
  const r = compileDraft(mode, d);
  return r.ok ? r.value : undefined;
}

// ---- conditions -------------------------------------------------------------------------------

type CondMode = "always" | "says" | "words" | "typed" | "json";

function condMode(c: Json | undefined): CondMode {
  if (c === undefined) return "always";
  if (Array.isArray(c) && c.length === 2 && c[0] === "input" && isLiteral(c[1])) return "says";
  if (readCondition(c)) return "words";
  return printExpr(c) !== null ? "typed" : "json";
}

interface ConditionProps {
  value: Json | undefined;
  onChange: (v: Json | undefined) => void;
  intents: JsonObject;
  /** Set the document's intents and this condition in one edit. */
  onIntents: (intents: JsonObject, cond: Json) => void;
  known: string[];
}

/** An intent name made of words: "small please" → small_please. */
export function intentName(words: string): string {
  return words.trim().toLowerCase().replace(/[^\p{L}\p{N}]+/gu, "_").replace(/^_+|_+$/g, "") || "intent";
}

/** "Only when": always, the user says (an intent), a condition in words, typed, or JSON. */
export function ConditionField(p: ConditionProps) {
  const id = useId();
  const [mode, setMode] = useState<CondMode>(() => condMode(p.value));
  useEffect(() => {
    const m = condMode(p.value);
    // Typed text that is also a words condition stays where the writer is typing.
    if (!(mode === "typed" && p.value !== undefined) && !(mode === "words" && m !== "json" && p.value !== undefined)) setMode(m);
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key(p.value)]);
  const choose = (m: CondMode) => {
    setMode(m);
    if (m === "always") p.onChange(undefined);
    else if (m === "says") p.onChange(["input", toLiteral(Object.keys(p.intents)[0] ?? "yes")]);
    else if (m === "words" && !readCondition(p.value)) p.onChange(["!=", p.known[0] ?? "answer", null]);
    else if (p.value === undefined) p.onChange(true);
  };
  return (
    <>
      <div className="field">
        <label htmlFor={id}>Only when</label>
        <select id={id} value={mode} onChange={(e) => choose(e.target.value as CondMode)}>
          <option value="always">always</option>
          <option value="says">the user says…</option>
          <option value="words">a condition (in words)…</option>
          <option value="typed">a condition (typed)…</option>
          <option value="json">advanced: JSON…</option>
        </select>
      </div>
      {mode === "says" && <UserSays {...p} />}
      {mode === "words" && <ConditionBuilder {...p} />}
      {mode === "typed" && <TypedCondition value={p.value} onChange={p.onChange} />}
      {mode === "json" && <ExprField label="Condition (advanced: JSON)" value={p.value} onChange={(v) => p.onChange(v)} />}
    </>
  );
}

function TypedCondition({ value, onChange }: { value: Json | undefined; onChange: (v: Json) => void }) {
  const id = useId();
  const [text, setText] = useState(() => printExpr(value) ?? "");
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    const mine = parseExpr(text);
    if (!(mine.ok && key(mine.value) === key(value))) {
      setText(printExpr(value) ?? "");
      setError(null);
    }
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key(value)]);
  return (
    <div className="field">
      <label htmlFor={id}>Condition</label>
      <input id={id} className="code" value={text} spellCheck={false} placeholder='size == "large" and milk != null' aria-invalid={error !== null} aria-describedby={id + "-m"} onChange={(e) => {
        setText(e.target.value);
        const r = parseExpr(e.target.value);
        if (r.ok) {
          setError(null);
          onChange(r.value);
        } else setError(r.message);
      }} />
      <FieldMessage id={id + "-m"} error={error} hint={value !== undefined ? <>Reads: <Words words={exprWords(value)} /></> : undefined} />
    </div>
  );
}

/** "The user says": an intent; words that are none offer to become one (or to join one). */
function UserSays(p: ConditionProps) {
  const id = useId();
  const cur = Array.isArray(p.value) && isLiteral(p.value[1]) ? literalText(p.value[1] as string) : "";
  const [words, setWords] = useState(cur);
  const names = Object.keys(p.intents);
  const [join, setJoin] = useState(names[0] ?? "");
  useEffect(() => setWords(cur), [cur]);
  const isIntent = names.includes(words.trim());
  const examples = (i: string): string[] => (Array.isArray(p.intents[i]) ? (p.intents[i] as Json[]).filter((x): x is string => typeof x === "string") : []);
  const matched = names.find((i) => examples(i).some((x) => x.trim().toLowerCase() === words.trim().toLowerCase()));
  return (
    <div className="field says">
      <label htmlFor={id}>The user says (an intent, or new words)</label>
      <input id={id} list={id + "-intents"} value={words} onChange={(e) => {
        setWords(e.target.value);
        if (e.target.value.trim() !== "") p.onChange(["input", toLiteral(e.target.value.trim())]);
      }} />
      <datalist id={id + "-intents"}>{names.map((n) => <option key={n} value={n} />)}</datalist>
      {isIntent && <div className="hint">The intent “{words.trim()}”: {examples(words.trim()).map((x) => `“${x}”`).join(", ") || "no examples yet"}.</div>}
      {!isIntent && words.trim() !== "" && (
        <div className="offer" role="group" aria-label="These words are not an intent">
          <div>{matched ? <>“{words.trim()}” is an example of the intent “{matched}”.</> : <>“{words.trim()}” is not an intent yet: only these exact words would match.</>}</div>
          <div className="row wrap">
            {matched && <button type="button" onClick={() => p.onChange(["input", toLiteral(matched)])}>Use the intent “{matched}”</button>}
            {!matched && (
              <button type="button" onClick={() => {
                const name = intentName(words);
                p.onIntents({ ...p.intents, [name]: [...examples(name), words.trim()] }, ["input", toLiteral(name)]);
              }}>Make “{words.trim()}” an intent</button>
            )}
            {!matched && names.length > 0 && (
              <>
                <label htmlFor={id + "-join"} className="sr-only">Intent to add the words to</label>
                <select id={id + "-join"} value={join} onChange={(e) => setJoin(e.target.value)}>
                  {names.map((n) => <option key={n} value={n}>{n}</option>)}
                </select>
                <button type="button" onClick={() => p.onIntents({ ...p.intents, [join]: [...examples(join), words.trim()] }, ["input", toLiteral(join)])}>Add to this intent</button>
              </>
            )}
            <button type="button" className="link small" onClick={() => p.onChange(["&&", ["input"], ["==", ["get", "`text`", "_input"], toLiteral(words.trim())]])}>match only these exact words</button>
          </div>
        </div>
      )}
    </div>
  );
}

type ClauseKind = Clause["kind"] | "unknown";
const CLAUSE_KINDS: [ClauseKind, string][] = [
  ["says", "the user says"],
  ["compare", "a variable is…"],
  ["known", "a variable is known"],
  ["unknown", "a variable is not known yet"],
  ["answered", "the user said anything"],
  ["exact", "the user's exact words are"],
];

function clauseKind(c: Clause): ClauseKind {
  return c.kind === "known" && !c.known ? "unknown" : c.kind;
}

function freshClause(k: ClauseKind, known: string[], intents: string[]): Clause {
  const name = known[0] ?? "";
  switch (k) {
    case "says": return { not: false, kind: "says", intent: intents[0] ?? "yes" };
    case "compare": return { not: false, kind: "compare", name, op: "==", value: { kind: "text", text: "" } };
    case "known": return { not: false, kind: "known", name, known: true };
    case "unknown": return { not: false, kind: "known", name, known: false };
    case "answered": return { not: false, kind: "answered" };
    case "exact": return { not: false, kind: "exact", words: "" };
  }
}

/** A condition built from clauses joined by “and” or “or”, each optionally negated. */
function ConditionBuilder(p: ConditionProps) {
  const id = useId();
  const read = readCondition(p.value);
  const [cond, setCond] = useState<Condition>(read ?? { join: "&&", clauses: [freshClause("known", p.known, Object.keys(p.intents))] });
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    const mine = compileCondition(cond);
    if (!(mine.ok && key(mine.value) === key(p.value))) {
      const r = readCondition(p.value);
      if (r) setCond(r);
      setError(null);
    }
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key(p.value)]);
  const update = (c: Condition) => {
    setCond(c);
    const r = compileCondition(c);
    if (r.ok) {
      setError(null);
      p.onChange(r.value);
    } else setError(r.message);
  };
  const setClause = (i: number, c: Clause) => update({ ...cond, clauses: cond.clauses.map((x, k) => (k === i ? c : x)) });
  const intents = Object.keys(p.intents);
  return (
    <div className="field builder" role="group" aria-label="Condition in words">
      {cond.clauses.map((c, i) => (
        <div key={i} className="clause">
          {i > 0 && (
            <select aria-label="Join the conditions" value={cond.join} onChange={(e) => update({ ...cond, join: e.target.value as "&&" | "||" })}>
              <option value="&&">and</option>
              <option value="||">or</option>
            </select>
          )}
          <div className="row wrap">
            <label className="check small"><input type="checkbox" checked={c.not} onChange={(e) => setClause(i, { ...c, not: e.target.checked })} />not</label>
            <select aria-label={`Condition ${i + 1}: kind`} value={clauseKind(c)} onChange={(e) => setClause(i, freshClause(e.target.value as ClauseKind, p.known, intents))}>
              {CLAUSE_KINDS.map(([k, l]) => <option key={k} value={k}>{l}</option>)}
            </select>
            {c.kind === "says" && (
              <select aria-label={`Condition ${i + 1}: intent`} value={c.intent} onChange={(e) => setClause(i, { ...c, intent: e.target.value })}>
                {!intents.includes(c.intent) && <option value={c.intent}>{c.intent} (not an intent)</option>}
                {intents.map((n) => <option key={n} value={n}>{n}</option>)}
              </select>
            )}
            {(c.kind === "compare" || c.kind === "known") && (
              <>
                <input aria-label={`Condition ${i + 1}: variable`} className="chip" list={id + "-names"} value={c.name} placeholder="variable" onChange={(e) => setClause(i, { ...c, name: e.target.value.trim() })} />
                <datalist id={id + "-names"}>{p.known.map((n) => <option key={n} value={n} />)}</datalist>
              </>
            )}
            {c.kind === "compare" && (
              <select aria-label={`Condition ${i + 1}: comparison`} value={c.op} onChange={(e) => setClause(i, { ...c, op: e.target.value as Comparison })}>
                {COMPARISONS.map(([o, l]) => <option key={o} value={o}>{l}</option>)}
              </select>
            )}
            {c.kind === "exact" && <input aria-label={`Condition ${i + 1}: exact words`} value={c.words} onChange={(e) => setClause(i, { ...c, words: e.target.value })} />}
            {cond.clauses.length > 1 && <button type="button" className="link small" onClick={() => update({ ...cond, clauses: cond.clauses.filter((_, k) => k !== i) })}>remove</button>}
          </div>
          {c.kind === "compare" && (
            <ValueField label={`Condition ${i + 1}: value`} value={compileValue(c.value).ok ? (compileValue(c.value) as { value: Json }).value : undefined} known={p.known}
              onChange={(v) => {
                const pv = readValue(v);
                if (pv) setClause(i, { ...c, value: pv });
              }} />
          )}
        </div>
      ))}
      <button type="button" className="small" onClick={() => update({ ...cond, clauses: [...cond.clauses, freshClause("known", p.known, intents)] })}>+ another condition</button>
      <FieldMessage id={id + "-m"} error={error} hint={p.value !== undefined ? <>Reads: <Words words={exprWords(p.value)} /></> : undefined} />
    </div>
  );
}
