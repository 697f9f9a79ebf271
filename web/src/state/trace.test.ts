import type { Json } from "../api/types";
import { notUnderstood, percent, stepName, understoodWords, type Understood } from "./trace";

const reading = (over: Partial<Understood>): Understood => ({
  intent: "size.large", confidence: 0.834, best: "size.large", runner_up: { intent: "size.small", confidence: 0.412 }, exact: false, threshold: 0.3, ...over,
});

describe("the trace in words", () => {
  it("says the intent, how sure, and the runner-up", () => {
    expect(understoodWords(reading({}))).toBe("understood as size.large (83% sure) · runner-up size.small (41%)");
    expect(understoodWords(reading({ intent: "size.small", best: "size.small", confidence: 1, exact: true, runner_up: { intent: "size.large", confidence: 0.1 } })))
      .toBe("understood as size.small (an example word for word, 100% sure) · runner-up size.large (10%)");
    expect(understoodWords(reading({ runner_up: null }))).toBe("understood as size.large (83% sure)");
  });
  it("says what was closest when nothing was sure enough, and when there is nothing to match", () => {
    const low = reading({ intent: null, confidence: 0.22 });
    expect(understoodWords(low)).toBe("not understood: closest is size.large at 22%, below the 30% needed · runner-up size.small (41%)");
    expect(notUnderstood(low)).toBe(true);
    expect(notUnderstood(reading({}))).toBe(false);
    expect(understoodWords(reading({ intent: null, best: null, confidence: 0, runner_up: null }))).toBe("no intent: the policy has no examples, so only its exact words can match");
  });
  it("names an intent the writer picked, and says nothing without a reading", () => {
    expect(understoodWords(null, "size.large")).toBe("intent size.large, chosen in the chat (the NLU was not asked)");
    expect(understoodWords(null)).toBe("");
    expect(percent(1.2)).toBe("100%");
  });

  const doc: Json = {
    dmpl: "1.0",
    main: { "@do": [
      { "@act": "`Hi`" },
      { "@fork": [
        { note: "ask about cavities", "@do": [{ "@act": "`Any cavities?`" }, { await: ["input"], "@fork": [{ "@act": "`ok`" }] }] },
        { note: "greet", "@act": "`Hello`" },
      ] },
    ] },
  };
  it("names the step an act came from by its note, an enclosing note, else its words", () => {
    expect(stepName(doc, "/main/@do/1/@fork/1")).toEqual({ label: "greet", pointer: "/main/@do/1/@fork/1" });
    expect(stepName(doc, "/main/@do/1/@fork/0/@do/0")).toEqual({ label: "in “ask about cavities”", pointer: "/main/@do/1/@fork/0/@do/0" });
    expect(stepName(doc, "/main/@do/1/@fork/0/@do/1/@fork/0").label).toBe("in “ask about cavities”");
    expect(stepName(doc, "/main/@do/0")).toEqual({ label: "say “Hi”", pointer: "/main/@do/0" });
  });
});
