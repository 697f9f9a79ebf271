import { initHistory, push, redo, undo } from "./history";

describe("undo history", () => {
  it("undoes and redoes in order, and a new edit drops the redo branch", () => {
    let h = initHistory("a");
    h = push(h, "b");
    h = push(h, "c");
    h = undo(h);
    expect(h.present).toBe("b");
    h = undo(h);
    expect(h.present).toBe("a");
    expect(undo(h)).toBe(h);
    h = redo(h);
    expect(h.present).toBe("b");
    h = push(h, "d");
    expect(h.future).toEqual([]);
    expect(redo(h)).toBe(h);
    expect(h.past).toEqual(["a", "b"]);
  });
  it("merges consecutive typing into one step", () => {
    let h = push(initHistory("a"), "ab");
    h = push(h, "abc", true);
    expect(undo(h).present).toBe("a");
  });
});
