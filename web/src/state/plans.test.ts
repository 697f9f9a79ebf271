import type { Json, SessionEvent } from "../api/types";
import { planView, plansOf, signed } from "./plans";

const doc: Json = {
  dmpl: "1.0",
  fluents: { greeted: false, cavities: null },
  utility: [{ if: "greeted", reward: 10 }, { if: ["!=", "cavities", null], reward: 10, note: "knows about cavities" }, { if: ["!=", "diabetic", null], reward: 10 }],
  main: {
    "@do": [
      {
        scheme: { depth: 1 },
        note: "A very long note that explains the whole planning fork in far too many words to be a label.",
        "@fork": [
          { note: "greet", if: ["!", "greeted"], "@do": [{ "@act": "`Hi`" }, { "@set": "`greeted`", val: true }] },
          { if: "greeted", "@act": "`Do you have any cavities?`" },
        ],
      },
    ],
  },
};

const fork = "/main/@do/0";
const entry = {
  type: "plan",
  pointer: fork,
  horizon: 1,
  chosen: 1,
  reason: "Chose branch 2 because it has the highest value.",
  branches: [
    { index: 0, pointer: `${fork}/@fork/0`, value: "-inf", utility: "-inf", passes: null, handler: false, outcome: "error", error: "undefined variable x", acts: [], gains: [] },
    {
      index: 1, pointer: `${fork}/@fork/1`, value: 20, utility: 30, passes: 1, handler: true, outcome: "horizon", error: null, acts: ["Do you have any cavities?"],
      gains: [{ rule: '["!=","cavities",null]', pointer: "/utility/1", delta: 10 }, { rule: '["!=","diabetic",null]', pointer: "/utility/2", delta: 10 }, { rule: "greeted", pointer: null, delta: -2.5 }],
    },
  ],
} as const;

describe("plan explanations", () => {
  it("reads each branch: its name, value, passes, outcome and the rule gains", () => {
    const v = planView(doc, entry as never, 2, "no");
    expect(v.kind).toBe("plan");
    expect(v.forkLabel).toBe("choose the best of these (look 1 step ahead)");
    expect(v.reason).toBe(entry.reason);
    expect(v.turn).toBe(2);
    const [a, b] = v.branches;
    expect(a).toMatchObject({ label: "greet", chosen: false, value: "fails", passes: "—", outcome: "fails", error: "undefined variable x", gains: [] });
    expect(b).toMatchObject({ label: "if greeted: say “Do you have any cavities?”", chosen: true, value: "+20", passes: "1", outcome: "looked as far ahead as allowed", handler: true });
    // The rule's note wins; otherwise its condition in words (from the document, else from the trace).
    expect(b.gains.map((g) => g.text)).toEqual(["+10 knows about cavities", "+10 diabetic is known", "−2.5 greeted"]);
    expect(b.gains[0].pointer).toBe("/utility/1");
  });
  it("shows a replan without branches, and the branch it kept going with", () => {
    const bare = planView(doc, { type: "replan", pointer: fork, chosen: 1, reason: "an earlier branch became eligible" }, 1, "yes");
    expect(bare.branches).toEqual([]);
    expect(bare.reason).toBe("an earlier branch became eligible");
    const kept = planView(doc, {
      type: "replan", pointer: fork, chosen: null, reason: "Kept the current branch.",
      branches: [{ index: 0, pointer: `${fork}/@fork/0`, value: 0, passes: 2, outcome: "idle" }],
      continuing: { index: 1, pointer: `${fork}/@fork/1`, value: 5, passes: 1, outcome: "end" },
    }, 1, null);
    expect(kept.branches.map((b) => [b.label, b.chosen, b.continuing, b.value, b.outcome])).toEqual([
      ["greet", false, false, "0", "then waits for the user"],
      ["if greeted: say “Do you have any cavities?”", true, true, "+5", "ends the conversation"],
    ]);
  });
  it("names the chosen branch and the reason for every kind of choice", () => {
    const utility = planView(doc, entry as never, 2, "no");
    expect(utility.how).toBe("planned · by value (utility)");
    expect(utility.chosenBranch).toEqual({ label: "if greeted: say “Do you have any cavities?”", pointer: `${fork}/@fork/1` });
    const first = planView(doc, { type: "replan", pointer: fork, recorded: 1, chosen: 0, switch: "first_eligible", reason: "server words" }, 1, "hi");
    expect(first.how).toBe("re-planned · first option that applies");
    expect(first.chosenBranch?.label).toBe("greet");
    expect(first.previous?.label).toBe("if greeted: say “Do you have any cavities?”");
    expect(first.reason).toBe("Switched to “greet”: it applies now, and this fork takes the first option that applies; it comes before “if greeted: say “Do you have any cavities?””, which was under way.");
    const handler = planView(doc, { type: "replan", pointer: fork, recorded: 0, chosen: 1, switch: "handler", barge_in: true, reason: "x" }, 3, "help");
    expect(handler.how).toBe("barge-in: re-planned · the option that handles the input");
    expect(handler.bargeIn).toBe(true);
    expect(handler.reason).toMatch(/^The user spoke while the bot was still talking \(barge-in\), so the path under way was reconsidered\. Switched to “if greeted: say “Do you have any cavities\?”” because it handles what the user just said; “greet” was under way\.$/);
    const replanned = planView(doc, { type: "replan", pointer: fork, chosen: 0, recorded: 1, reason: "Chose branch 1 (greet) because it does strictly better than carrying on: …", branches: [] }, 1, null);
    expect(replanned.how).toBe("re-planned · by value (utility)");
    expect([replanned.chosenBranch?.label, replanned.previous?.label, replanned.reason]).toEqual(["greet", "if greeted: say “Do you have any cavities?”", "Chose branch 1 (greet) because it does strictly better than carrying on: …"]);
  });
  it("explains the ordinary forks a turn's acts came through: first that applies, or at random", () => {
    const greedy: Json = {
      dmpl: "1.0",
      main: { "@do": [
        { "@act": "`Small or large?`" },
        { note: "hear the size", await: ["input"], "@fork": [
          { note: "large", if: ["input", "`size.large`"], "@act": "`One large.`" },
          { once: true, "@act": "`Welcome!`" },
          { note: "not understood", "@do": [{ "@act": "`Sorry?`" }, { scheme: { random: true }, "@fork": [{ "@act": "`a`" }, { "@act": "`b`" }] }] },
        ] },
      ] },
    };
    const events = [
      { type: "act", seq: 1, payload: "Sorry?", pointer: "/main/@do/1/@fork/2/@do/0" },
      { type: "act", seq: 2, payload: "b", pointer: "/main/@do/1/@fork/2/@do/1/@fork/1" },
      { type: "act", seq: 3, payload: "Small or large?", pointer: "/main/@do/0" },
    ] as unknown as SessionEvent[];
    const got = plansOf(greedy, events, 2, "purple");
    expect(got.map((p) => [p.kind, p.how, p.forkLabel, p.chosenBranch?.label, p.turn])).toEqual([
      ["choice", "first option that applies", "hear the size", "not understood", 2],
      ["choice", "chose at random", "pick one of these at random", "say “b”", 2],
    ]);
    expect(got[0].reason).toBe("It is the first option here that applies; before it, “large” (only if the user says “size.large”), “say “Welcome!” (only once per conversation)” did not apply.");
    expect(got[1].reason).toBe("Picked at random among the options that applied.");
    // A planning fork is explained by the server's plan entry only.
    expect(plansOf(doc, [{ type: "act", seq: 0, payload: "Hi", pointer: `${fork}/@fork/0/@do/0` }] as unknown as SessionEvent[], 0, null)).toEqual([]);
  });
  it("picks the plan entries out of a turn's events", () => {
    const events = [{ type: "act", seq: 0, payload: "`Hi`" }, entry, { type: "diagnostic", code: "x" }] as unknown as SessionEvent[];
    const got = plansOf(doc, events, 0, null);
    expect(got).toHaveLength(1);
    expect(got[0].branches).toHaveLength(2);
  });
  it("signs numbers the way a writer reads them", () => {
    expect([signed(10), signed(0), signed(-3), signed(1 / 3)]).toEqual(["+10", "0", "−3", "+0.333"]);
  });
});
