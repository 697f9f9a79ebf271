import { Conversation, payloadText } from "./conversation";

const act = (id: number, seq: number, payload: unknown, delivery?: string) => ({ id, type: "act", seq, payload, delivery });

describe("the widget's conversation", () => {
  test("live acts wait their turn and are shown one at a time", () => {
    const c = new Conversation();
    c.apply({ id: 1, type: "start" });
    c.apply(act(2, 1, "Hi!"));
    c.apply(act(3, 2, { text: "What would you like?" }));
    expect(c.lines).toEqual([]);
    expect(c.reveal()).toBe(1);
    expect(c.reveal()).toBe(2);
    expect(c.reveal()).toBeNull();
    expect(c.lines.map((l) => l.kind === "bot" && l.text)).toEqual(["Hi!", "What would you like?"]);
    expect(c.lastId).toBe(3);
  });

  test("a log replayed after a reconnect or a turn's answer changes nothing", () => {
    const c = new Conversation();
    c.apply(act(2, 1, "Hi!"));
    expect(c.apply(act(2, 1, "Hi!"))).toBe(false);
    c.applyTurn([{ type: "act", seq: 1, payload: "Hi!" }, { type: "act", seq: 2, payload: "Next" }]);
    expect(c.queue.map((q) => q.seq)).toEqual([1, 2]);
    // The stream delivers seq 2 later, with its log id: known already, not queued twice.
    expect(c.apply(act(5, 2, "Next"))).toBe(false);
    expect(c.lastId).toBe(5);
  });

  test("a cancellation drops the acts that were never shown", () => {
    const c = new Conversation();
    c.apply(act(2, 1, "Hi!"));
    c.apply(act(3, 2, "What would you like?"));
    c.reveal();
    c.say("a cake");
    c.applyTurn([{ type: "cancelled", seqs: [2] }, { type: "act", seq: 3, payload: "Sure." }]);
    expect(c.queue.map((q) => q.text)).toEqual(["Sure."]);
    // The log's input entry confirms the line already shown.
    expect(c.apply({ id: 4, type: "input", text: "a cake" })).toBe(false);
    c.reveal();
    expect(c.lines.map((l) => l.text)).toEqual(["Hi!", "a cake", "Sure."]);
  });

  test("a page rebuilt from the log shows what was said and queues what was pending", () => {
    const c = new Conversation();
    for (const e of [
      act(2, 1, "Hi!", "acknowledged"),
      act(3, 2, "Anything?", "cancelled"),
      { id: 4, type: "input", text: "a cake" },
      act(5, 3, "Sure.", "acknowledged"),
      act(6, 4, "Cavities?", "pending"),
    ]) c.apply(e);
    expect(c.lines.map((l) => `${l.kind}:${l.text}`)).toEqual(["bot:Hi!", "user:a cake", "bot:Sure."]);
    expect(c.queue.map((q) => q.text)).toEqual(["Cavities?"]);
  });

  test("the ending is told after the last line", () => {
    const c = new Conversation();
    c.apply(act(2, 1, "Goodbye!"));
    c.apply({ id: 3, type: "end", result: null });
    expect(c.ended).toBe(true);
    expect(c.lines).toEqual([]);
    c.reveal();
    expect(c.lines.map((l) => l.text)).toEqual(["Goodbye!", "The conversation has ended."]);
  });

  test("payloads read as text", () => {
    expect(payloadText("hi")).toBe("hi");
    expect(payloadText({ text: "hello", extra: 1 })).toBe("hello");
    expect(payloadText({ intent: "x" })).toBe('{"intent":"x"}');
  });
});
