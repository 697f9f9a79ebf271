import { ApiClient } from "../api/client";
import { costPoints, followJob, isFinished } from "./synthesis";

type Reply = { status: number; body: string; type?: string };

/** A fake server that answers each request path with the next of its replies. */
function fakeServer(replies: Record<string, Reply[]>, seen: string[]) {
  return async (url: string) => {
    seen.push(url);
    const r = replies[url]?.shift();
    if (!r) return new Response("{}", { status: 500 });
    return new Response(r.body, { status: r.status, headers: { "Content-Type": r.type ?? "application/json" } });
  };
}

const sse = (...jobs: object[]) => jobs.map((j) => `data: ${JSON.stringify(j)}\n\n`).join("");

describe("following a synthesis job", () => {
  it("takes the states from the stream and stops at the last one", async () => {
    const seen: string[] = [];
    const api = new ApiClient({
      fetch: fakeServer({ "/api/synthesis/7/stream": [{ status: 200, type: "text/event-stream", body: sse({ id: 7, status: "running", progress: 0.4, best_costs: [9] }, { id: 7, status: "done", progress: 1, best_costs: [9, 4], result: { policy_id: 3, scores: [] } }) }] }, seen),
    });
    const states: string[] = [];
    const final = await followJob(api, 7, (j) => states.push(`${j.status} ${j.progress}`), undefined, 1);
    expect(states).toEqual(["running 0.4", "done 1"]);
    expect(final.result?.policy_id).toBe(3);
    expect(seen).toEqual(["/api/synthesis/7/stream"]);
  });
  it("polls when the stream ends before the job does", async () => {
    const seen: string[] = [];
    const api = new ApiClient({
      fetch: fakeServer({
        "/api/synthesis/7/stream": [{ status: 200, type: "text/event-stream", body: sse({ id: 7, status: "running", progress: 0.2 }) }],
        "/api/synthesis/7": [
          { status: 200, body: JSON.stringify({ id: 7, status: "running", progress: 0.6 }) },
          { status: 200, body: JSON.stringify({ id: 7, status: "failed", progress: 0.6, message: "no transcripts" }) },
        ],
      }, seen),
    });
    const states: string[] = [];
    const final = await followJob(api, 7, (j) => states.push(j.status + " " + j.progress), undefined, 1);
    expect(states).toEqual(["running 0.2", "running 0.6", "failed 0.6"]);
    expect(final.message).toBe("no transcripts");
  });
  it("polls from the start when there is no stream", async () => {
    const seen: string[] = [];
    const api = new ApiClient({
      fetch: fakeServer({
        "/api/synthesis/7/stream": [{ status: 404, body: JSON.stringify({ detail: "Not Found" }) }],
        "/api/synthesis/7": [{ status: 200, body: JSON.stringify({ id: 7, status: "cancelled", progress: 0.1 }) }],
      }, seen),
    });
    expect((await followJob(api, 7, () => undefined, undefined, 1)).status).toBe("cancelled");
  });
  it("knows the finished states", () => {
    expect(["queued", "running", "done", "failed", "cancelled", "interrupted"].map(isFinished)).toEqual([false, false, true, true, true, true]);
  });
  it("plots the best cost falling from top to bottom", () => {
    const pts = costPoints([10, 6, 6, 2], 100, 50, 5);
    expect(pts[0]).toEqual([5, 5]);
    expect(pts[3]).toEqual([95, 45]);
    expect(pts[1][1]).toBe(pts[2][1]);
    expect(costPoints([], 100, 50)).toEqual([]);
    expect(costPoints([3], 100, 50, 5)).toEqual([[5, 25]]);
  });
});
