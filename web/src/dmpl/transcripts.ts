/** Reading transcript files in the browser (the same TSV and JSON forms the server's synthesis reads). */

export interface Turn {
  speaker: "system" | "user" | "event";
  intent: string | null;
  text: string | null;
  topic?: string | null;
}
export interface Transcript {
  id: string;
  turns: Turn[];
  source: string;
}
export interface Problem {
  file: string;
  line: number | null;
  reason: string;
}
export interface Parsed {
  transcripts: Transcript[];
  problems: Problem[];
}

const SPEAKERS = new Set(["system", "user", "event"]);
const stem = (name: string) => name.replace(/^.*\//, "").replace(/\.[^.]+$/, "");

function parseTsv(text: string, file: string): Parsed {
  const lines = text.split(/\r?\n/);
  const problems: Problem[] = [];
  const header = (lines[0] ?? "").split("\t").map((h) => h.trim().toLowerCase());
  const width = header.length;
  const ok = JSON.stringify(header) === JSON.stringify(["agent", "intent", "utterance"]) || JSON.stringify(header) === JSON.stringify(["agent", "intent", "utterance", "topic"]);
  if (!ok) return { transcripts: [], problems: [{ file, line: 1, reason: "the header must be agent<TAB>intent<TAB>utterance[<TAB>topic]" }] };
  const turns: Turn[] = [];
  lines.slice(1).forEach((raw, i) => {
    const line = i + 2;
    if (!raw.trim()) return;
    const cells = raw.split("\t");
    if (cells.length !== width) return problems.push({ file, line, reason: `expected ${width} tab-separated fields, found ${cells.length}` });
    const speaker = cells[0].trim();
    if (!SPEAKERS.has(speaker)) return problems.push({ file, line, reason: `unknown speaker "${speaker}" (expected system, user or event)` });
    const intent = cells[1].trim() || null;
    const utterance = cells[2].trim() ? cells[2] : null;
    if (intent === null && utterance === null) return problems.push({ file, line, reason: "the turn has neither intent nor text" });
    turns.push({ speaker: speaker as Turn["speaker"], intent, text: utterance, ...(width === 4 ? { topic: cells[3].trim() || null } : {}) });
  });
  if (problems.length) return { transcripts: [], problems };
  if (turns.length === 0) return { transcripts: [], problems: [{ file, line: 2, reason: "the transcript has no turns" }] };
  return { transcripts: [{ id: stem(file), turns, source: file }], problems };
}

function fromJson(value: unknown, file: string, fallbackId: string, line: number | null): Parsed {
  const bad = (reason: string): Parsed => ({ transcripts: [], problems: [{ file, line, reason }] });
  if (!value || typeof value !== "object" || Array.isArray(value)) return bad('a transcript must be an object with "turns"');
  const obj = value as { id?: unknown; turns?: unknown };
  if (!Array.isArray(obj.turns) || obj.turns.length === 0) return bad('"turns" must be a non-empty list');
  const turns: Turn[] = [];
  for (const [i, t] of obj.turns.entries()) {
    const turn = t as { speaker?: unknown; intent?: unknown; text?: unknown };
    if (typeof turn !== "object" || turn === null || !SPEAKERS.has(String(turn.speaker))) return bad(`turn ${i + 1}: unknown speaker (expected system, user or event)`);
    const intent = typeof turn.intent === "string" && turn.intent ? turn.intent : null;
    const text = typeof turn.text === "string" && turn.text ? turn.text : null;
    if (intent === null && text === null) return bad(`turn ${i + 1} has neither intent nor text`);
    turns.push({ speaker: turn.speaker as Turn["speaker"], intent, text });
  }
  return { transcripts: [{ id: typeof obj.id === "string" && obj.id ? obj.id : fallbackId, turns, source: file }], problems: [] };
}

/** Parse one file by its extension: .tsv, .json (one transcript or a list) or .jsonl. */
export function parseTranscriptFile(name: string, text: string): Parsed {
  if (/\.tsv$/i.test(name)) return parseTsv(text, name);
  if (/\.jsonl$/i.test(name)) {
    const out: Parsed = { transcripts: [], problems: [] };
    text.split(/\r?\n/).forEach((raw, i) => {
      if (!raw.trim()) return;
      let v: unknown;
      try {
        v = JSON.parse(raw);
      } catch (e) {
        out.problems.push({ file: name, line: i + 1, reason: `not valid JSON: ${e instanceof Error ? e.message : e}` });
        return;
      }
      const r = fromJson(v, name, `${stem(name)}-${i + 1}`, i + 1);
      out.transcripts.push(...r.transcripts);
      out.problems.push(...r.problems);
    });
    return out.problems.length ? { transcripts: [], problems: out.problems } : out;
  }
  if (/\.json$/i.test(name)) {
    let v: unknown;
    try {
      v = JSON.parse(text);
    } catch (e) {
      return { transcripts: [], problems: [{ file: name, line: null, reason: `not valid JSON: ${e instanceof Error ? e.message : e}` }] };
    }
    const items = Array.isArray(v) ? v : [v];
    const all = items.map((it, i) => fromJson(it, name, items.length > 1 ? `${stem(name)}-${i + 1}` : stem(name), null));
    const problems = all.flatMap((r) => r.problems);
    return problems.length ? { transcripts: [], problems } : { transcripts: all.flatMap((r) => r.transcripts), problems };
  }
  return { transcripts: [], problems: [{ file: name, line: null, reason: "unknown file type (use .tsv, .json or .jsonl)" }] };
}
