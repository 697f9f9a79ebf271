import type { TestTranscript } from "./chat";
import { acceptedTest, firstDifference, outputDiff, type NewRun } from "./testDiff";

const test: TestTranscript = {
  name: "large coffee",
  seed: 3,
  start: ["Hi! Which size?"],
  steps: [
    { input: { text: "large" }, acts: ["Milk?"] },
    { input: { text: "no" }, acts: ["One large coffee, no milk.", "Bye."] },
  ],
};

describe("accepting a test's new output", () => {
  const run: NewRun = {
    start: ["Hi! Which size?"],
    steps: [
      { input: { text: "large" }, acts: ["Milk?"] },
      { input: { text: "no" }, acts: ["So that's one large coffee, no milk.", "Bye."] },
    ],
    stoppedEarly: null,
  };
  it("shows every turn, expected beside now, the changed ones marked", () => {
    expect(outputDiff(test, run)).toEqual([
      { where: "At the start", expected: ["Hi! Which size?"], actual: ["Hi! Which size?"], changed: false },
      { where: "After input 1 (“large”)", expected: ["Milk?"], actual: ["Milk?"], changed: false },
      { where: "After input 2 (“no”)", expected: ["One large coffee, no milk.", "Bye."], actual: ["So that's one large coffee, no milk.", "Bye."], changed: true },
    ]);
  });
  it("keeps name, seed and inputs, with the new acts", () => {
    const t = acceptedTest(test, run);
    expect(t).toEqual({ name: "large coffee", seed: 3, start: run.start, steps: run.steps.map(({ input, acts }) => ({ input, acts })) });
    expect(t.steps[1].acts).not.toBe(run.steps[1].acts); // a copy, not the run's own list
  });
  it("says which turns did not run when the new conversation stopped early, and drops them", () => {
    const short: NewRun = { start: test.start, steps: [{ input: { text: "large" }, acts: ["Bye."] }], stoppedEarly: "the session has ended" };
    const rows = outputDiff(test, short);
    expect(rows[2]).toEqual({ where: "After input 2 (“no”)", expected: ["One large coffee, no milk.", "Bye."], actual: ["(not run: the session has ended)"], changed: true });
    expect(acceptedTest(test, short).steps).toHaveLength(1);
  });
  it("finds the first act that differs", () => {
    expect(firstDifference(["a", "b"], ["a", "c"])).toBe(1);
    expect(firstDifference(["a"], ["a", "extra"])).toBe(1);
    expect(firstDifference(["a", "b"], ["a"])).toBe(1);
    expect(firstDifference([{ text: "x" }], [{ text: "x" }])).toBe(-1);
  });
});
