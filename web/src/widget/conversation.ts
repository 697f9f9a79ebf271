/**
 * The widget's conversation, kept from the session's log (the stream, a catch-up page, or a
 * turn's answer), with no DOM: lines already shown, acts waiting to be shown at a reading
 * pace, and the bookkeeping that makes every source safe to replay.
 *
 * - Log entries are applied once, by log id (a reconnected stream may send some again).
 * - Acts are known by their `seq`, so an act that came in a turn's answer is not shown again
 *   when the stream delivers it.
 * - A `cancelled` entry (a visitor's message barged in) drops the acts it names from the
 *   queue: they were never said.
 * - The visitor's own line is shown at once; the log's `input` entry for it confirms it.
 */

export type Line =
  | { kind: "user"; text: string }
  | { kind: "bot"; seq: number; text: string }
  | { kind: "note"; text: string; tone: "info" | "error" };

export interface LogEntry {
  id?: number;
  type: string;
  seq?: number;
  seqs?: number[];
  payload?: unknown;
  text?: string | null;
  intent?: string | null;
  delivery?: string;
  code?: string;
  [key: string]: unknown;
}

/** What a visitor reads for an act's payload: a string, or an object's `text`. */
export function payloadText(payload: unknown): string {
  if (typeof payload === "string") return payload;
  if (payload && typeof payload === "object" && !Array.isArray(payload)) {
    const p = payload as Record<string, unknown>;
    if (typeof p.text === "string") return p.text;
  }
  return JSON.stringify(payload);
}

export class Conversation {
  readonly lines: Line[] = [];
  /** Acts not shown yet, in order. */
  readonly queue: { seq: number; text: string }[] = [];
  /** The highest log id applied: a stream reopens after it. */
  lastId = 0;
  ended = false;
  private readonly seqs = new Set<number>();
  private unconfirmed = 0;
  private endTold = false;

  /** A log entry (from the stream or `/events`); returns whether anything changed. */
  apply(entry: LogEntry): boolean {
    if (typeof entry.id === "number") {
      if (entry.id <= this.lastId) return false;
      this.lastId = entry.id;
    }
    switch (entry.type) {
      case "act":
        return this.act(entry);
      case "cancelled":
        return this.cancel(entry.seqs ?? []);
      case "input":
        if (this.unconfirmed > 0) {
          this.unconfirmed -= 1;
          return false;
        }
        this.lines.push({ kind: "user", text: entry.text ?? entry.intent ?? "" });
        return true;
      case "end":
        this.ended = true;
        this.settle();
        return true;
      case "error":
        this.lines.push({ kind: "note", tone: "error", text: "Sorry, something went wrong on our side." });
        return true;
      default:
        return false;
    }
  }

  /** A turn's answer (`POST …/input`): its cancellations first, then its acts. */
  applyTurn(events: LogEntry[]): void {
    for (const e of events) if (e.type === "cancelled") this.cancel(e.seqs ?? []);
    for (const e of events) if (e.type === "act") this.act({ ...e, id: undefined });
    if (events.some((e) => e.type === "end") && !this.ended) {
      this.apply({ type: "end" });
    }
  }

  /** The visitor's message, shown before the server has it. */
  say(text: string): void {
    this.unconfirmed += 1;
    this.lines.push({ kind: "user", text });
  }

  /** Show the next queued act; returns its seq (to acknowledge), or null. */
  reveal(): number | null {
    const next = this.queue.shift();
    if (!next) return null;
    this.lines.push({ kind: "bot", seq: next.seq, text: next.text });
    this.settle();
    return next.seq;
  }

  /** The ending is told after the last line it follows. */
  private settle(): void {
    if (this.ended && !this.endTold && this.queue.length === 0) {
      this.endTold = true;
      this.lines.push({ kind: "note", tone: "info", text: "The conversation has ended." });
    }
  }

  private act(entry: LogEntry): boolean {
    const seq = entry.seq;
    if (typeof seq !== "number" || this.seqs.has(seq)) return false;
    this.seqs.add(seq);
    const text = payloadText(entry.payload);
    if (entry.delivery === "cancelled") return false;
    if (entry.delivery === "acknowledged" || entry.delivery === "delivered") {
      this.lines.push({ kind: "bot", seq, text });
    } else {
      this.queue.push({ seq, text });
    }
    return true;
  }

  private cancel(seqs: number[]): boolean {
    const cut = new Set(seqs);
    const before = this.queue.length;
    for (let i = this.queue.length - 1; i >= 0; i--) if (cut.has(this.queue[i].seq)) this.queue.splice(i, 1);
    return this.queue.length !== before;
  }
}
