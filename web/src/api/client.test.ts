import { ApiClient, ApiError } from "./client";

function fakeFetch(status: number, body: unknown, seen: { url?: string; init?: RequestInit } = {}) {
  return async (url: string, init?: RequestInit) => {
    seen.url = url;
    seen.init = init;
    return new Response(JSON.stringify(body), { status });
  };
}

describe("API client", () => {
  it("sends the bearer token and JSON body", async () => {
    const seen: { url?: string; init?: RequestInit } = {};
    const api = new ApiClient({ baseUrl: "http://x/", token: "t0k", fetch: fakeFetch(201, { id: 1, name: "n", version: 1 }, seen) });
    const created = await api.createPolicy("n", { "@act": "`hi`" });
    expect(created.id).toBe(1);
    expect(seen.url).toBe("http://x/api/policies");
    expect((seen.init!.headers as Record<string, string>).Authorization).toBe("Bearer t0k");
    expect(JSON.parse(seen.init!.body as string)).toEqual({ name: "n", document: { "@act": "`hi`" } });
  });
  it("turns a 422 into an error carrying the issues", async () => {
    const api = new ApiClient({ fetch: fakeFetch(422, { errors: [{ pointer: "/main", message: "bad" }] }) });
    const err = await api.createPolicy("n", {}).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.status).toBe(422);
    expect(err.issues).toEqual([{ pointer: "/main", message: "bad" }]);
  });
  it("explains FastAPI's own shape errors by pointer", async () => {
    const api = new ApiClient({ fetch: fakeFetch(422, { detail: [{ loc: ["body", "document"], msg: "Field required" }] }) });
    const err = await api.validate({}).catch((e) => e);
    expect(err.issues[0]).toEqual({ pointer: "/document", message: "Field required" });
  });
  it("accepts lists wrapped in an object", async () => {
    const api = new ApiClient({ fetch: fakeFetch(200, { policies: [{ id: 2, name: "a", version: 3 }] }) });
    expect((await api.listPolicies())[0].version).toBe(3);
  });
});
