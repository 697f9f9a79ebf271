/** Errors of an appendix A text file, placed at their line and column with the line quoted. */
import type { CompileError } from "../api/types";

export interface PlacedError {
  /** "bad.dmpl, line 3, column 8" (or just the file when the server gave no place). */
  where: string;
  message: string;
  /** The line of the file it is on, and the 0-based offset of the column in it. */
  excerpt: string | null;
  caret: number | null;
}

const MAX_EXCERPT = 120;

/** Place each error (1-based line and column) in the file's text. */
export function placeErrors(file: string, text: string, errors: CompileError[]): PlacedError[] {
  const lines = text.split(/\r\n|\r|\n/);
  return errors.map((e) => {
    const line = typeof e.line === "number" && e.line >= 1 ? e.line : null;
    const column = typeof e.column === "number" && e.column >= 1 ? e.column : null;
    const where = [file, line !== null ? `line ${line}` : null, line !== null && column !== null ? `column ${column}` : null]
      .filter(Boolean)
      .join(", ");
    let excerpt = line !== null && line <= lines.length ? lines[line - 1] : null;
    let caret = excerpt !== null && column !== null ? Math.min(column - 1, excerpt.length) : null;
    if (excerpt !== null && excerpt.length > MAX_EXCERPT) {
      // Keep the part around the column in view.
      const from = Math.max(0, Math.min((caret ?? 0) - MAX_EXCERPT / 2, excerpt.length - MAX_EXCERPT));
      excerpt = (from > 0 ? "…" : "") + excerpt.slice(from, from + MAX_EXCERPT);
      if (caret !== null) caret = caret - from + (from > 0 ? 1 : 0);
    }
    return { where, message: e.message, excerpt, caret };
  });
}
