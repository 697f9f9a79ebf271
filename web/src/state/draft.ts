/** The editor's draft: one document shown by two views, with undo/redo and the code view's text. */
import type { Json } from "../api/types";
import { initHistory, push, redo, undo, type History } from "./history";
import { jsonSyntaxError } from "../dmpl/textpos";

export interface Draft {
  history: History<Json>;
  /**
   * The code view's text as typed; null means "the present document, pretty-printed", made only
   * when the code view asks (printing a 1 MB policy on every outline keystroke would stall typing).
   */
  text: string | null;
  syntaxError: { message: string; line: number; column: number; offset: number } | null;
  /** The last saved document, to tell whether there are unsaved changes. */
  saved: Json;
  /** The field last typed in, so that a run of keystrokes undoes as one step. */
  lastField: string | null;
  lastAt: number;
}

export type DraftAction =
  | { type: "edit"; doc: Json; field?: string; at?: number }
  | { type: "text"; text: string; at?: number }
  | { type: "undo" }
  | { type: "redo" }
  | { type: "saved"; doc: Json }
  | { type: "load"; doc: Json };

const MERGE_MS = 1200;

export function stringify(doc: Json): string {
  return JSON.stringify(doc, null, 2);
}

export function initDraft(doc: Json): Draft {
  return { history: initHistory(doc), text: null, syntaxError: null, saved: doc, lastField: null, lastAt: 0 };
}

function merges(d: Draft, field: string | undefined, at: number): boolean {
  return field !== undefined && field === d.lastField && at - d.lastAt < MERGE_MS;
}

export function draftReducer(d: Draft, a: DraftAction): Draft {
  switch (a.type) {
    case "edit": {
      const at = a.at ?? Date.now();
      const history = push(d.history, a.doc, merges(d, a.field, at));
      return { ...d, history, text: null, syntaxError: null, lastField: a.field ?? null, lastAt: at };
    }
    case "text": {
      const at = a.at ?? Date.now();
      // The native parser is fast; the scanner that says where the mistake is runs only on failure.
      let doc: Json;
      try {
        doc = JSON.parse(a.text) as Json;
      } catch {
        const error = jsonSyntaxError(a.text) ?? { message: "not valid JSON", line: 1, column: 1, offset: 0 };
        return { ...d, text: a.text, syntaxError: error, lastField: "#code", lastAt: at };
      }
      const history = push(d.history, doc, merges(d, "#code", at));
      return { ...d, history, text: a.text, syntaxError: null, lastField: "#code", lastAt: at };
    }
    case "undo":
    case "redo": {
      const history = a.type === "undo" ? undo(d.history) : redo(d.history);
      if (history === d.history && !d.syntaxError) return d;
      return { ...d, history, text: null, syntaxError: null, lastField: null };
    }
    case "saved":
      return { ...d, saved: a.doc };
    case "load":
      return initDraft(a.doc);
  }
}

/** The code view's text. */
export function draftText(d: Draft): string {
  return d.text ?? stringify(d.history.present);
}

export function isDirty(d: Draft): boolean {
  return d.history.present !== d.saved || d.syntaxError !== null;
}
