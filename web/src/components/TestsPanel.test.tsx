import { cleanup, fireEvent, render, screen, waitFor } from "@testing-library/react";
import { ApiClient } from "../api/client";
import { ApiContext } from "../api/context";
import type { TranscriptJson } from "../api/types";
import type { TestTranscript } from "../state/chat";
import { transcriptsFileName } from "../state/testTranscripts";
import { parseTranscriptFile } from "../dmpl/transcripts";
import { TestsPanel } from "./TestsPanel";

const TEST: TestTranscript = { name: "Says yes", seed: 0, start: ["Ready?"], steps: [{ input: { text: "yes" }, acts: ["Great."] }] };
const TRANSCRIPTS: TranscriptJson[] = [{
  id: "says-yes",
  meta: { source: "studio test", policy_id: 7, policy: "Ready: check?", test_id: 1, test: "Says yes", seed: 0 },
  turns: [
    { speaker: "system", intent: "Ready?", text: "Ready?" },
    { speaker: "user", intent: null, text: "yes" },
    { speaker: "system", intent: "Great.", text: "Great." },
  ],
}];

/** A server with policy 7 ("Ready: check?") whose tests endpoint answers `transcripts` (or `status`). */
function serve(transcripts: TranscriptJson[], status = 200) {
  const urls: string[] = [];
  const api = new ApiClient({
    token: "t0k",
    fetch: async (url: string) => {
      urls.push(url);
      if (url === "/api/policies/7") return new Response(JSON.stringify({ id: 7, name: "Ready: check?", version: 1, document: {} }));
      if (url === "/api/policies/7/tests/transcripts") {
        return status === 200 ? new Response(JSON.stringify(transcripts)) : new Response(JSON.stringify({ errors: [{ pointer: "", message: "no policy with id 7" }] }), { status });
      }
      return new Response("{}", { status: 404 });
    },
  });
  return { api, urls };
}

/** What the page downloads: the anchor's file name and the blob's text. */
function catchDownloads() {
  const files: { name: string; blob: Blob }[] = [];
  const blobs = new Map<string, Blob>();
  URL.createObjectURL = vi.fn((b: Blob) => {
    const url = `blob:${blobs.size}`;
    blobs.set(url, b);
    return url;
  });
  URL.revokeObjectURL = vi.fn();
  vi.spyOn(HTMLAnchorElement.prototype, "click").mockImplementation(function (this: HTMLAnchorElement) {
    files.push({ name: this.download, blob: blobs.get(this.getAttribute("href") ?? "")! });
  });
  return files;
}

function show(api: ApiClient, tests: TestTranscript[]) {
  window.location.hash = "#/policies/7";
  render(
    <ApiContext.Provider value={api}>
      <TestsPanel tests={tests} outcomes={null} onRemove={() => undefined} />
    </ApiContext.Provider>,
  );
  return screen.getByRole("button", { name: "Download as transcripts" });
}

afterEach(() => vi.restoreAllMocks());

describe("downloading a policy's tests as transcripts", () => {
  it("names the file after the policy, with what file systems refuse replaced", () => {
    expect(transcriptsFileName("Cake vendor")).toBe("Cake vendor-tests.json");
    expect(transcriptsFileName('a/b\\c:d*e?f"g<h>i|j\u0007')).toBe("a_b_c_d_e_f_g_h_i_j_-tests.json");
    expect(transcriptsFileName("  ")).toBe("policy-tests.json");
  });

  it("downloads the server's transcripts as <policy name>-tests.json, a file the studio's reader takes", async () => {
    const files = catchDownloads();
    const { api, urls } = serve(TRANSCRIPTS);
    const button = show(api, [TEST]);
    expect(button).toHaveAccessibleDescription(/dmpl evaluate/);
    fireEvent.click(button);
    await waitFor(() => expect(files).toHaveLength(1));
    expect(urls.sort()).toEqual(["/api/policies/7", "/api/policies/7/tests/transcripts"]);
    expect(files[0].name).toBe("Ready_ check_-tests.json");
    expect(files[0].blob.type).toBe("application/json");
    const text = await files[0].blob.text();
    expect(JSON.parse(text)).toEqual(TRANSCRIPTS);
    const read = parseTranscriptFile(files[0].name, text);
    expect(read.problems).toEqual([]);
    expect(read.transcripts.map((t) => [t.id, t.turns.length])).toEqual([["says-yes", 3]]);
    await waitFor(() => expect(button).toBeEnabled());
    expect(screen.queryByRole("alert")).toBeNull();
  });

  it("is disabled while the policy has no tests", () => {
    catchDownloads();
    expect(show(serve(TRANSCRIPTS).api, [])).toBeDisabled();
  });

  it("says so, and downloads nothing, when the server has no test with a turn or refuses", async () => {
    const files = catchDownloads();
    fireEvent.click(show(serve([]).api, [TEST]));
    expect(await screen.findByRole("alert")).toHaveTextContent("The transcripts were not downloaded: the policy has no saved test with a turn in it.");
    cleanup();
    fireEvent.click(show(serve(TRANSCRIPTS, 404).api, [TEST]));
    expect(await screen.findByRole("alert")).toHaveTextContent("The transcripts were not downloaded: no policy with id 7");
    expect(files).toEqual([]);
  });
});
