import { useEffect, useRef, useState } from "react";
import { defaultKeymap, indentWithTab } from "@codemirror/commands";
import { bracketMatching, indentOnInput } from "@codemirror/language";
import { lintGutter, setDiagnostics, type Diagnostic } from "@codemirror/lint";
import { EditorState } from "@codemirror/state";
import { EditorView, highlightActiveLine, keymap, lineNumbers } from "@codemirror/view";
import { ApiError, type TextSyntax } from "../api/client";
import { useApi } from "../api/context";
import type { CompileError, Json } from "../api/types";
import { isObject } from "../dmpl/statements";

const COMPILE_DEBOUNCE_MS = 300;
const NAMES: Record<TextSyntax, string> = { dms: "DMS", "appendix-a": "appendix A" };
// What a policy's text leaves to the studio: DMS has no place for these, so they are kept as they are.
const KEPT_KEYS = ["name", "description"];

type Status =
  | { kind: "loading" }
  | { kind: "ok" }
  | { kind: "unfit"; message: string; pointer: string }
  | { kind: "error"; message: string; line: number; column: number };

interface Props {
  doc: Json;
  syntax: TextSyntax;
  /** A document compiled from the text as typed. */
  onDocument: (doc: Json) => void;
}

function withoutKept(doc: Json, syntax: TextSyntax): Json {
  if (syntax !== "dms" || !isObject(doc)) return doc;
  const out: Record<string, Json> = {};
  for (const [k, v] of Object.entries(doc)) if (!KEPT_KEYS.includes(k)) out[k] = v;
  return out;
}

function withKept(compiled: Json, from: Json, syntax: TextSyntax): Json {
  if (syntax !== "dms" || !isObject(compiled) || !isObject(from)) return compiled;
  const kept: Record<string, Json> = {};
  for (const k of KEPT_KEYS) if (k in from) kept[k] = from[k];
  return { ...compiled, ...kept };
}

function offsetOf(text: string, line: number, column: number): number {
  const lines = text.split("\n");
  let at = 0;
  for (let i = 0; i < Math.min(line - 1, lines.length); i++) at += lines[i].length + 1;
  return Math.min(at + Math.max(column - 1, 0), text.length);
}

/**
 * The policy as a script (DMS, or appendix A where it fits), editable: typing compiles it on
 * the server and the document follows; outline edits and undo re-format it here.
 */
export function ScriptView({ doc, syntax, onDocument }: Props) {
  const api = useApi();
  const host = useRef<HTMLDivElement>(null);
  const view = useRef<EditorView | null>(null);
  // The document this view compiled last: when it comes back as `doc`, the text stays as typed.
  const compiled = useRef<string | null>(null);
  const latest = useRef({ doc, syntax, onDocument });
  latest.current = { doc, syntax, onDocument };
  const [status, setStatus] = useState<Status>({ kind: "loading" });
  const ticket = useRef(0);

  useEffect(() => {
    let timer: ReturnType<typeof setTimeout> | undefined;
    const compile = async (text: string) => {
      const mine = ++ticket.current;
      const { syntax: s, doc: current } = latest.current;
      try {
        const r = await api.compileText(text, s === "dms" ? "policy.dms" : "policy.dmpl", s);
        if (mine !== ticket.current) return;
        const next = withKept(r.document, current, s);
        compiled.current = JSON.stringify(next);
        setStatus({ kind: "ok" });
        latest.current.onDocument(next);
      } catch (e) {
        if (mine !== ticket.current) return;
        const first: CompileError | undefined = e instanceof ApiError ? e.issues[0] : undefined;
        const line = typeof first?.line === "number" ? first.line : 1;
        const column = typeof first?.column === "number" ? first.column : 1;
        setStatus({ kind: "error", message: first?.message ?? (e instanceof Error ? e.message : String(e)), line, column });
      }
    };
    view.current = new EditorView({
      state: EditorState.create({
        doc: "",
        extensions: [
          lineNumbers(),
          highlightActiveLine(),
          bracketMatching(),
          indentOnInput(),
          lintGutter(),
          keymap.of([...defaultKeymap, indentWithTab]),
          EditorView.contentAttributes.of({ "aria-label": `Policy as ${NAMES[syntax]}` }),
          EditorView.updateListener.of((u) => {
            if (!u.docChanged || !u.transactions.some((t) => t.isUserEvent("input") || t.isUserEvent("delete") || t.isUserEvent("paste") || t.isUserEvent("move"))) return;
            clearTimeout(timer);
            const text = u.view.state.doc.toString();
            timer = setTimeout(() => void compile(text), COMPILE_DEBOUNCE_MS);
          }),
        ],
      }),
      parent: host.current!,
    });
    return () => {
      clearTimeout(timer);
      view.current?.destroy();
      view.current = null;
    };
  }, [api, syntax]);

  // A document from elsewhere (the outline, undo, opening the view) is formatted again.
  useEffect(() => {
    const key = JSON.stringify(doc);
    if (key === compiled.current) return;
    const mine = ++ticket.current;
    setStatus({ kind: "loading" });
    api.formatDocument(withoutKept(doc, syntax), syntax).then(
      (r) => {
        if (mine !== ticket.current || !view.current) return;
        const v = view.current;
        v.dispatch({ changes: { from: 0, to: v.state.doc.length, insert: r.text } });
        compiled.current = key;
        setStatus({ kind: "ok" });
      },
      (e: unknown) => {
        if (mine !== ticket.current) return;
        const first = e instanceof ApiError ? e.issues[0] : undefined;
        setStatus({ kind: "unfit", message: first?.message ?? (e instanceof Error ? e.message : String(e)), pointer: first?.pointer ?? "" });
      },
    );
  }, [api, doc, syntax]);

  // A compile error is marked where it is.
  useEffect(() => {
    const v = view.current;
    if (!v) return;
    const diagnostics: Diagnostic[] = [];
    if (status.kind === "error") {
      const text = v.state.doc.toString();
      const at = offsetOf(text, status.line, status.column);
      diagnostics.push({ from: at, to: Math.min(at + 1, text.length), severity: "error", message: status.message });
    }
    v.dispatch(setDiagnostics(v.state, diagnostics));
  }, [status]);

  return (
    <div className="script-view">
      {status.kind === "unfit" && (
        <div className="banner error" role="alert" style={{ margin: "0.6rem" }}>
          This policy does not fit {NAMES[syntax]}: {status.message}{status.pointer ? ` (at ${status.pointer})` : ""}. Edit it as JSON instead.
        </div>
      )}
      {status.kind === "error" && (
        <div className="banner error" role="status" style={{ margin: "0.6rem" }}>
          Line {status.line}, column {status.column}: {status.message}. The policy keeps its last good version until this is fixed.
        </div>
      )}
      <div className="code-view" ref={host} hidden={status.kind === "unfit"} />
    </div>
  );
}
