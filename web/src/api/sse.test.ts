import { readSse, SseParser } from "./sse";

describe("server-sent events", () => {
  it("splits messages on blank lines, joins data lines and skips comments", () => {
    const p = new SseParser();
    const got = p.push(": stream of jobs\n\nid: 1\ndata: {\"a\":\ndata: 1}\n\nevent: closed\ndata: {}\n\n");
    expect(got).toEqual([
      { event: "message", data: '{"a":\n1}', id: "1" },
      { event: "closed", data: "{}", id: "1" },
    ]);
  });
  it("keeps a message cut across chunks (and a CRLF cut in half) until it is complete", () => {
    const p = new SseParser();
    expect(p.push("data: {\"progress\"")).toEqual([]);
    expect(p.push(": 0.5}\r")).toEqual([]);
    expect(p.push("\n\r\n")).toEqual([{ event: "message", data: '{"progress": 0.5}', id: null }]);
  });
  it("reads a streamed response body to its end", async () => {
    const enc = new TextEncoder();
    const body = new ReadableStream<Uint8Array>({
      start(c) {
        c.enqueue(enc.encode("data: 1\n"));
        c.enqueue(enc.encode("\ndata: 2"));
        c.close();
      },
    });
    const seen: string[] = [];
    await readSse(new Response(body), (m) => seen.push(m.data));
    expect(seen).toEqual(["1", "2"]);
  });
});
