import { describe, expect, it } from "vitest";
import type { Json } from "../api/types";
import { eventsOf, keepsTrackPointers, setKnownEvents } from "./events";
import { statementWords, wordsToString } from "./words";

const branch: Json = { if: ["&&", ["==", "last_act", "`query`"], ["input", "`query_failure`"]], "@act": "`Sorry.`" };
const learned: Json = {
  dmpl: "1.0",
  intents: { "user.query": ["is it sunny?"] },
  main: { "@do": [
    { note: "What the bot keeps track of, before each rule", "@do": [{ if: ["input", "`query_success`"], "@set": "`last_input`", val: "`query_success`" }] },
    { "@fork": [
      branch,
      { if: ["input", "`user.query`"], "@act": "`Looking.`" },
    ] },
    { note: "What the bot keeps track of, after a rule", if: ["!=", "step", null], "@set": "`step`", val: null },
  ] },
};

describe("backend events", () => {
  it("are the labels a policy tests that no intent gives", () => {
    expect(eventsOf(learned)).toEqual(["query_failure", "query_success"]);
    expect(eventsOf({ dmpl: "1.0", intents: { yes: ["yes"] }, main: { if: ["input", "`yes`"], "@act": "`ok`" } })).toEqual([]);
    expect(eventsOf(null)).toEqual([]);
    // an intent with no examples is an event too (learned policies declare theirs so)
    expect(eventsOf({ dmpl: "1.0", intents: { yes: ["yes"], done: [] },
      main: { "@fork": [{ if: ["input", "`yes`"], "@act": "`ok`" }, { if: ["input", "`done`"], "@act": "`d`" }] } })).toEqual(["done"]);
  });

  it("read as the backend's in the outline's words", () => {
    setKnownEvents(eventsOf(learned));
    expect(wordsToString(statementWords(branch))).toBe("if last_act is “query” and the backend reports query_failure: say “Sorry.”");
    setKnownEvents([]);
    expect(wordsToString(statementWords(branch))).toContain("the user says “query_failure”");
  });

  it("bookkeeping statements are found by their note", () => {
    expect(keepsTrackPointers(learned)).toEqual(["/main/@do/0", "/main/@do/2"]);
    expect(keepsTrackPointers({ dmpl: "1.0", main: { "@act": "`hi`" } })).toEqual([]);
  });
});
