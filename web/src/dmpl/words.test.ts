import { exprWords, statementWords, wordsToString } from "./words";

const say = (s: unknown) => wordsToString(statementWords(s as never));

describe("plain words", () => {
  it("reads acts, conditions and waits", () => {
    expect(say({ "@act": "`Hello`" })).toBe("say “Hello”");
    expect(say({ if: ["input", "`yes`"], "@act": "`great`" })).toBe("if the user says “yes”: say “great”");
    expect(say({ await: ["input"], "@set": "`flavor`", val: ["get", "`text`", "_input"] })).toBe(
      "wait for the user’s answer, then remember flavor = the user’s words",
    );
  });
  it("reads fork schemes", () => {
    expect(say({ scheme: { depth: 3 }, "@fork": [] })).toBe("choose the best of these (look 3 steps ahead)");
    expect(say({ "@fork": [] })).toBe("do the first of these that applies");
    expect(say({ scheme: { random: true }, "@fork": [] })).toBe("pick one of these at random");
  });
  it("reads logic, comparisons and definitions", () => {
    expect(say({ if: ["&&", "greeted", ["!", "known_flavor"]], "@pop": null, once: true })).toBe(
      "if greeted and not known_flavor: finish here (only once per conversation)",
    );
    expect(say({ "@def": ["", "`double`", "`x`"], val: { "@pop": ["*", 2, "x"] } })).toBe("define double(x)");
    expect(say({ "@set": "`n`", val: ["+", "n", 1] })).toBe("remember n = n + 1");
    expect(say({ "@run": "`Question`", args: ["", 1] })).toBe("run Question with the list (1)");
  });
  it("reads a comparison with nothing as known / not known", () => {
    expect(wordsToString(exprWords(["!=", ["get", "`flavor`", "order"], null]))).toBe("order’s flavor is known");
    expect(wordsToString(exprWords(["==", "cavities", null]))).toBe("cavities is not known yet");
    expect(wordsToString(exprWords(["!=", "cavities", 3]))).toBe("cavities is not 3");
    expect(wordsToString(exprWords([">=", "_confidence", 0.6]))).toBe(
      "how sure the bot is of the user’s intent is at least 0.6",
    );
  });
  it("reads an act with words and an intent", () => {
    expect(say({ "@act": { "`intent`": "`acknowledgement`", "`text`": "`Sure.`" } })).toBe("say “Sure.” (acknowledgement)");
    expect(say({ "@act": { "`text`": "`Hi`" } })).toBe("say “Hi”");
  });
  it("reads a learned act filled from what the user named as its templates", () => {
    const act = {
      "`intent`": ["+", "`statement.cake.ready.`", ["to_str", "flavor"]],
      "`text`": ["+", "`Your `", ["to_str", "flavor"], "` cake is ready!`"],
    };
    expect(say({ "@act": act })).toBe("say “Your {flavor} cake is ready!” (statement.cake.ready.{flavor})");
  });
  it("says when a statement has no effect", () => {
    expect(say({ if: true })).toMatch(/nothing to do/);
  });
});

describe("what the outline says about the whole conversation", () => {
  it("says where it starts over, ends, or only loops", async () => {
    const { endOfConversation } = await import("./flow");
    const loops = endOfConversation({ dmpl: "1.0", main: { "@do": [{ "@act": "`Hi`", once: true }, { await: ["input"], "@act": "`ok`" }] } });
    expect(loops.warn).toBe(true);
    expect(loops.text).toMatch(/starts over from the top, and it never ends/);
    const ends = endOfConversation({ dmpl: "1.0", main: { "@do": [{ "@act": "`Bye`" }, { "@pop": null }] } });
    expect(ends).toEqual({ text: "The conversation ends after the last step.", warn: false });
    const sometimes = endOfConversation({ dmpl: "1.0", main: { "@do": [{ if: ["input", "`bye`"], "@pop": null }, { "@act": "`x`" }] } });
    expect(sometimes.warn).toBe(false);
    expect(sometimes.text).toMatch(/it ends only at a “finish” step/);
  });
  it("reads a step that checks before it waits in that order", () => {
    expect(say({ if: ["input", "`yes`"], await: ["input"], "@act": "`Great`" })).toBe("if the user says “yes” (checked before waiting): wait for the user’s answer, then say “Great”");
  });
});

describe("templates in words", () => {
  it("reads a Say template as written", () => {
    expect(say({ "@act": ["+", "`So that's one `", ["to_str", "size"], "` coffee`"] })).toBe("say “So that's one {size} coffee”");
  });
});
