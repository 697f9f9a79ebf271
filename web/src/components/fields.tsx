import { useEffect, useId, useState } from "react";
import type { Json } from "../api/types";
import { exprWords, isLiteral, literalText, toLiteral } from "../dmpl/words";
import { Words } from "./Words";

/** Read what a writer typed as an expression: JSON, or a bare variable name. */
export function parseExpression(text: string): { ok: true; value: Json } | { ok: false; message: string } {
  const t = text.trim();
  if (t === "") return { ok: false, message: "Write a value or expression." };
  try {
    return { ok: true, value: JSON.parse(t) as Json };
  } catch (e) {
    if (/^[A-Za-z_][\w.-]*$/.test(t)) return { ok: true, value: t };
    return { ok: false, message: `Not valid yet: ${e instanceof Error ? e.message : String(e)}` };
  }
}

interface ExprProps {
  label: string;
  value: Json | undefined;
  onChange: (value: Json) => void;
  /** Offer a plain text box while the value is a text literal. */
  text?: boolean;
  hint?: string;
}

/** A field for an expression; words mode for plain text, JSON for everything else. */
export function ExprField({ label, value, onChange, text = false, hint }: ExprProps) {
  const id = useId();
  const literal = value === undefined || isLiteral(value);
  const [asText, setAsText] = useState(text && literal);
  const shown = value === undefined ? "" : JSON.stringify(value);
  const [draft, setDraft] = useState(shown);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    setDraft(shown);
    setError(null);
  }, [shown]);
  useEffect(() => setAsText(text && literal), [text, literal]);

  if (asText) {
    return (
      <div className="field">
        <div className="row">
          <label htmlFor={id} className="grow">{label}</label>
          <button type="button" className="link small" onClick={() => setAsText(false)}>use an expression</button>
        </div>
        <input id={id} value={value === undefined ? "" : literalText(value as string)} onChange={(e) => onChange(toLiteral(e.target.value))} />
        {hint && <div className="hint">{hint}</div>}
      </div>
    );
  }
  return (
    <div className="field">
      <div className="row">
        <label htmlFor={id} className="grow">{label}</label>
        {text && literal && <button type="button" className="link small" onClick={() => setAsText(true)}>plain text</button>}
      </div>
      <input
        id={id}
        className="code"
        value={draft}
        spellCheck={false}
        aria-invalid={error !== null}
        aria-describedby={id + "-words"}
        onChange={(e) => {
          setDraft(e.target.value);
          const r = parseExpression(e.target.value);
          if (r.ok) {
            setError(null);
            onChange(r.value);
          } else setError(r.message);
        }}
      />
      {error ? (
        <div className="bad" role="status">{error}</div>
      ) : (
        <div className="hint" id={id + "-words"}>{value === undefined ? hint : <>Reads: <Words words={exprWords(value)} /></>}</div>
      )}
    </div>
  );
}

export function TextField(props: { label: string; value: string; onChange: (v: string) => void; multiline?: boolean; placeholder?: string }) {
  const id = useId();
  return (
    <div className="field">
      <label htmlFor={id}>{props.label}</label>
      {props.multiline ? (
        <textarea id={id} value={props.value} placeholder={props.placeholder} onChange={(e) => props.onChange(e.target.value)} />
      ) : (
        <input id={id} value={props.value} placeholder={props.placeholder} onChange={(e) => props.onChange(e.target.value)} />
      )}
    </div>
  );
}

export function NumberField(props: { label: string; value: number; min?: number; max?: number; step?: number; onChange: (v: number) => void }) {
  const id = useId();
  return (
    <div className="field">
      <label htmlFor={id}>{props.label}</label>
      <input id={id} type="number" min={props.min} max={props.max} step={props.step} value={props.value} onChange={(e) => {
        const n = Number(e.target.value);
        if (e.target.value !== "" && Number.isFinite(n)) props.onChange(n);
      }} />
    </div>
  );
}
