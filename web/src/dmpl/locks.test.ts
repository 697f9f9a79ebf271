import { describe, expect, it } from "vitest";
import { LOCK_MARK, isLocked, noteText, withLock } from "./locks";

describe("locked statements", () => {
  it("reads the mark only at the very start, as synthesis does", () => {
    expect(isLocked("[locked] ask for the flavor")).toBe(true);
    expect(isLocked("[locked]")).toBe(true);
    expect(isLocked("[Locked] ask")).toBe(false);
    expect(isLocked(" [locked] ask")).toBe(false);
    expect(isLocked(undefined)).toBe(false);
  });

  it("shows the note without the mark and keeps the text when toggled", () => {
    const locked = withLock("ask for the flavor", true);
    expect(locked).toBe(`${LOCK_MARK} ask for the flavor`);
    expect(noteText(locked)).toBe("ask for the flavor");
    expect(withLock(noteText(locked), false)).toBe("ask for the flavor");
    expect(withLock("", true)).toBe(LOCK_MARK);
    expect(withLock("", false)).toBeUndefined();
    expect(noteText("plain note")).toBe("plain note");
  });
});
