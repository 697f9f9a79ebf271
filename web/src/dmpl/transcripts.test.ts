import { parseTranscriptFile } from "./transcripts";

const TSV = "agent\tintent\tutterance\nsystem\tgreeting.hello\tHi there!\nuser\tstatement.cake\tI'd like a cake\n";

describe("transcript files", () => {
  it("reads the TSV form into turns", () => {
    const r = parseTranscriptFile("cake-01.tsv", TSV);
    expect(r.problems).toEqual([]);
    expect(r.transcripts[0].id).toBe("cake-01");
    expect(r.transcripts[0].turns).toEqual([
      { speaker: "system", intent: "greeting.hello", text: "Hi there!" },
      { speaker: "user", intent: "statement.cake", text: "I'd like a cake" },
    ]);
  });
  it("names the file and line of each problem and keeps nothing from a bad file", () => {
    const r = parseTranscriptFile("bad.tsv", "agent\tintent\tutterance\nbot\tx\ty\nuser\tonly-two\n");
    expect(r.transcripts).toEqual([]);
    expect(r.problems).toEqual([
      { file: "bad.tsv", line: 2, reason: 'unknown speaker "bot" (expected system, user or event)' },
      { file: "bad.tsv", line: 3, reason: "expected 3 tab-separated fields, found 2" },
    ]);
  });
  it("rejects a wrong header and unknown file types", () => {
    expect(parseTranscriptFile("x.tsv", "a\tb\n").problems[0].line).toBe(1);
    expect(parseTranscriptFile("x.csv", "").problems[0].reason).toMatch(/unknown file type/);
  });
  it("reads JSON and JSON Lines, with the line of a broken record", () => {
    const one = parseTranscriptFile("t.json", JSON.stringify({ id: "a", turns: [{ speaker: "user", text: "hi" }] }));
    expect(one.transcripts[0].turns[0]).toEqual({ speaker: "user", intent: null, text: "hi" });
    const lines = parseTranscriptFile("t.jsonl", '{"turns":[{"speaker":"user","intent":"x"}]}\n{oops\n');
    expect(lines.problems[0].line).toBe(2);
  });
});
