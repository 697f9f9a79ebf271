/** Live validation against the server: debounced, and stale answers are dropped. */
import { useEffect, useState } from "react";
import type { ApiClient } from "../api/client";
import type { Json, ValidationReport } from "../api/types";

export interface ValidationState {
  report: ValidationReport | null;
  /** The document the report is about. */
  of: Json | undefined;
  checking: boolean;
  failure: string | null;
}

/** Milliseconds to wait after the last edit; bigger documents wait longer so typing stays smooth. */
export function validationDelay(textLength: number): number {
  return textLength > 200_000 ? 900 : 350;
}

export function useValidation(api: ApiClient, doc: Json, textLength: number, enabled: boolean): ValidationState {
  const [state, setState] = useState<ValidationState>({ report: null, of: undefined, checking: false, failure: null });
  useEffect(() => {
    if (!enabled) return;
    const controller = new AbortController();
    setState((s) => ({ ...s, checking: true }));
    const timer = setTimeout(() => {
      api.validate(doc, controller.signal).then(
        (report) => setState({ report, of: doc, checking: false, failure: null }),
        (e: unknown) => {
          if (controller.signal.aborted) return;
          setState((s) => ({ ...s, checking: false, failure: e instanceof Error ? e.message : String(e) }));
        },
      );
    }, validationDelay(textLength));
    return () => {
      clearTimeout(timer);
      controller.abort();
    };
    // textLength only tunes the delay; a new document is what triggers a check.
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [api, doc, enabled]);
  return state;
}
