import { draftReducer, draftText, initDraft, isDirty } from "./draft";

const doc = { main: { "@act": "`a`" } };

describe("draft", () => {
  it("keeps the code view's text as typed and the outline's document in step", () => {
    let d = initDraft(doc);
    expect(draftText(d)).toBe(JSON.stringify(doc, null, 2));
    d = draftReducer(d, { type: "text", text: '{"main":{"@act":"`b`"}}', at: 0 });
    expect(d.history.present).toEqual({ main: { "@act": "`b`" } });
    expect(draftText(d)).toBe('{"main":{"@act":"`b`"}}');
    expect(isDirty(d)).toBe(true);
  });
  it("keeps the last good document while the text does not parse", () => {
    let d = draftReducer(initDraft(doc), { type: "text", text: '{"main": ', at: 0 });
    expect(d.syntaxError).not.toBeNull();
    expect(d.history.present).toBe(doc);
    d = draftReducer(d, { type: "undo" });
    expect(d.syntaxError).toBeNull();
    expect(draftText(d)).toBe(JSON.stringify(doc, null, 2));
  });
  it("undoes a run of typing in one field as one step, but not typing in two fields", () => {
    let d = initDraft(doc);
    d = draftReducer(d, { type: "edit", doc: { v: 1 }, field: "f", at: 1000 });
    d = draftReducer(d, { type: "edit", doc: { v: 2 }, field: "f", at: 1500 });
    d = draftReducer(d, { type: "edit", doc: { v: 3 }, field: "g", at: 1600 });
    d = draftReducer(d, { type: "undo" });
    expect(d.history.present).toEqual({ v: 2 });
    d = draftReducer(d, { type: "undo" });
    expect(d.history.present).toBe(doc);
  });
  it("is clean again once saved", () => {
    let d = draftReducer(initDraft(doc), { type: "edit", doc: { v: 1 } });
    d = draftReducer(d, { type: "saved", doc: d.history.present });
    expect(isDirty(d)).toBe(false);
  });
});
