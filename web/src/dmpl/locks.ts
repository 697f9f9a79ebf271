/**
 * Locked statements: synthesis that starts from a policy keeps every statement whose note
 * starts with exactly "[locked]" (docs/synthesis.md, "Starting from a policy").
 * The mark lives in the note so that it moves with its statement through every edit.
 */
export const LOCK_MARK = "[locked]";

export function isLocked(note: unknown): boolean {
  return typeof note === "string" && note.startsWith(LOCK_MARK);
}

/** The note as a writer reads it: without the mark. */
export function noteText(note: unknown): string {
  if (typeof note !== "string") return "";
  return isLocked(note) ? note.slice(LOCK_MARK.length).trimStart() : note;
}

/** The stored note for ``text`` with the lock on or off (``undefined``: no note at all). */
export function withLock(text: string, locked: boolean): string | undefined {
  if (!locked) return text === "" ? undefined : text;
  return text === "" ? LOCK_MARK : `${LOCK_MARK} ${text}`;
}
