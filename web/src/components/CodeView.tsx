import { useEffect, useRef } from "react";
import { json } from "@codemirror/lang-json";
import { bracketMatching, foldGutter, indentOnInput, syntaxHighlighting, defaultHighlightStyle } from "@codemirror/language";
import { defaultKeymap, indentWithTab } from "@codemirror/commands";
import { lintGutter, setDiagnostics, type Diagnostic } from "@codemirror/lint";
import { EditorState, StateEffect, StateField, type Extension } from "@codemirror/state";
import { Decoration, EditorView, keymap, lineNumbers, highlightActiveLine, type DecorationSet } from "@codemirror/view";
import { headSpanOf, indexText, pointerAtOffset, spanOf } from "../dmpl/textpos";
import type { LocatedIssue } from "../state/issues";

const TEXT_DEBOUNCE_MS = 150;

const markStatement = StateEffect.define<{ from: number; to: number } | null>();
const statementMark = Decoration.mark({ class: "cm-selected-statement" });
const selectedField = StateField.define<DecorationSet>({
  create: () => Decoration.none,
  update(deco, tr) {
    let next = deco.map(tr.changes);
    for (const e of tr.effects) {
      if (e.is(markStatement)) next = e.value && e.value.to > e.value.from ? Decoration.set([statementMark.range(e.value.from, e.value.to)]) : Decoration.none;
    }
    return next;
  },
  provide: (f) => EditorView.decorations.from(f),
});

interface Props {
  text: string;
  onText: (text: string) => void;
  issues: LocatedIssue[];
  syntaxError: { message: string; offset: number; line: number; column: number } | null;
  selected: string | null;
  onCursor: (pointer: string) => void;
  onApply: (issue: LocatedIssue) => void;
  canApply: (issue: LocatedIssue) => boolean;
}

/** The JSON code view (CodeMirror 6), kept in step with the outline. */
export function CodeView(props: Props) {
  const host = useRef<HTMLDivElement>(null);
  const view = useRef<EditorView | null>(null);
  const emitted = useRef(props.text);
  // A selection the code view caused itself is marked but not scrolled to.
  const selfSelected = useRef(false);
  const latest = useRef(props);
  latest.current = props;

  useEffect(() => {
    let textTimer: ReturnType<typeof setTimeout> | undefined;
    let pending = false;
    let cursorTimer: ReturnType<typeof setTimeout> | undefined;
    const extensions: Extension[] = [
      lineNumbers(),
      foldGutter(),
      highlightActiveLine(),
      bracketMatching(),
      indentOnInput(),
      syntaxHighlighting(defaultHighlightStyle),
      json(),
      lintGutter(),
      selectedField,
      keymap.of([...defaultKeymap, indentWithTab]),
      EditorView.contentAttributes.of({ "aria-label": "Policy as JSON" }),
      EditorView.updateListener.of((u) => {
        if (u.docChanged) {
          clearTimeout(textTimer);
          pending = true;
          textTimer = setTimeout(() => {
            pending = false;
            const text = u.view.state.doc.toString();
            emitted.current = text;
            latest.current.onText(text);
          }, TEXT_DEBOUNCE_MS);
        }
        if (u.selectionSet && !u.docChanged && u.transactions.some((t) => t.isUserEvent("select"))) {
          clearTimeout(cursorTimer);
          cursorTimer = setTimeout(() => {
            const s = u.view.state;
            selfSelected.current = true;
            latest.current.onCursor(pointerAtOffset(s.doc.toString(), s.selection.main.head));
          }, 200);
        }
      }),
    ];
    view.current = new EditorView({ state: EditorState.create({ doc: props.text, extensions }), parent: host.current! });
    return () => {
      clearTimeout(textTimer);
      clearTimeout(cursorTimer);
      // Leaving the code view within the debounce must not lose the last keystrokes.
      if (pending && view.current) latest.current.onText(view.current.state.doc.toString());
      view.current?.destroy();
      view.current = null;
    };
    // The editor is created once; later text arrives through the effect below.
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, []);

  // Text from elsewhere (outline edits, undo) replaces the editor's content.
  useEffect(() => {
    const v = view.current;
    if (!v || props.text === emitted.current) return;
    const current = v.state.doc.toString();
    emitted.current = props.text;
    if (current !== props.text) v.dispatch({ changes: { from: 0, to: current.length, insert: props.text } });
  }, [props.text]);

  // Diagnostics at their statements.
  useEffect(() => {
    const v = view.current;
    if (!v) return;
    const text = v.state.doc.toString();
    const diagnostics: Diagnostic[] = [];
    if (props.syntaxError) {
      const at = Math.min(props.syntaxError.offset, text.length);
      diagnostics.push({ from: at, to: Math.min(at + 1, text.length), severity: "error", message: `Not valid JSON (line ${props.syntaxError.line}, column ${props.syntaxError.column}): ${props.syntaxError.message}` });
    } else if (props.issues.length > 0) {
      const index = indexText(text);
      for (const issue of props.issues) {
        const span = headSpanOf(text, index, issue.pointer);
        if (!span) continue;
        diagnostics.push({
          from: span.from,
          to: span.to,
          severity: issue.severity,
          message: issue.message + (issue.suggestion ? ` — suggestion: ${issue.suggestion}` : ""),
          actions: issue.suggestion && props.canApply(issue) ? [{ name: "Apply suggestion", apply: () => latest.current.onApply(issue) }] : [],
        });
      }
    }
    v.dispatch(setDiagnostics(v.state, diagnostics));
  }, [props.issues, props.syntaxError, props.text, props.canApply]);

  // Show the selected statement.
  useEffect(() => {
    const v = view.current;
    if (!v || props.selected === null) return;
    const text = v.state.doc.toString();
    const span = spanOf(indexText(text), props.selected);
    const scroll = span && !selfSelected.current ? [EditorView.scrollIntoView(span.from, { y: "start", yMargin: 60 })] : [];
    selfSelected.current = false;
    v.dispatch({ effects: [markStatement.of(span), ...scroll] });
  }, [props.selected]);

  return <div className="code-view" ref={host} />;
}
