import { useId, useState } from "react";
import type { Json } from "../api/types";
import { useApi } from "../api/context";
import { downloadText } from "../dmpl/starter";
import { payloadText, type TestOutcome, type TestTranscript } from "../state/chat";
import { useRoute } from "../state/route";
import { outputDiff } from "../state/testDiff";
import { testTranscriptsFile } from "../state/testTranscripts";
import { stepName } from "../state/trace";

interface Props {
  tests: TestTranscript[];
  outcomes: TestOutcome[] | null;
  /** The draft the tests ran on (steps are named from it). */
  document?: Json;
  onJump?: (pointer: string) => void;
  /** Keep the bot's new output as the test's expectation. */
  onAccept?: (name: string) => void;
  onRemove: (name: string) => void;
}

/**
 * "Download as transcripts": the policy's tests (as the server has them) as one JSON transcript
 * file, `<policy name>-tests.json`, for `dmpl evaluate` or "Learn from transcripts". The policy is
 * the one the editor shows (the route's id).
 */
function DownloadTranscripts({ disabled }: { disabled: boolean }) {
  const api = useApi();
  const route = useRoute();
  const hint = useId();
  const [busy, setBusy] = useState(false);
  const [problem, setProblem] = useState<string | null>(null);
  const policyId = route.page === "editor" ? route.id : null;

  const download = async () => {
    if (policyId === null || busy) return;
    setBusy(true);
    setProblem(null);
    try {
      const file = await testTranscriptsFile(api, policyId);
      if (file) downloadText(file.filename, file.text, "application/json");
      else setProblem("The transcripts were not downloaded: the policy has no saved test with a turn in it.");
    } catch (e) {
      setProblem(`The transcripts were not downloaded: ${e instanceof Error ? e.message : String(e)}`);
    } finally {
      setBusy(false);
    }
  };

  return (
    <>
      <div className="row" style={{ margin: "0 0 0.4rem", padding: 3 }}>
        {/* Not disabled while busy: a focused button that becomes disabled loses the focus. */}
        <button onClick={() => void download()} disabled={disabled || policyId === null} aria-busy={busy} aria-describedby={hint} style={{ whiteSpace: "nowrap" }}>
          Download as transcripts
        </button>
        <span className="muted" id={hint}>one JSON file for <code>dmpl evaluate</code> or “Learn from transcripts”</span>
      </div>
      {problem && <div className="banner error small" role="alert">{problem}</div>}
    </>
  );
}

/** Saved test conversations and, after "Run tests", where each one diverges, side by side. */
export function TestsPanel({ tests, outcomes, document, onJump, onAccept, onRemove }: Props) {
  /** The test whose whole new output is shown, before accepting it. */
  const [reviewing, setReviewing] = useState<string | null>(null);
  return (
    <div className="small">
      <DownloadTranscripts disabled={tests.length === 0} />
      {tests.length === 0 && <p className="muted">Save a conversation as a test; “Run tests” replays every saved test against the current draft.</p>}
      {tests.map((t) => {
        const o = outcomes?.find((x) => x.name === t.name);
        const step = o && o.at !== null && o.at >= 0 ? t.steps[o.at] : undefined;
        return (
          <div key={t.name} className="explain" data-testid="test-result">
            <div className="row">
              <strong className="grow">{t.name}</strong>
              {o && <span className={`badge ${o.passed ? "ok" : "error"}`}>{o.passed ? "passes" : "diverges"}</span>}
              <button className="link" onClick={() => onRemove(t.name)} aria-label={`Remove the test ${t.name}`}>remove</button>
            </div>
            <div className="muted">{t.steps.length} input{t.steps.length === 1 ? "" : "s"}, seed {t.seed}</div>
            {o && !o.passed && (
              <>
                <div>{o.error ?? `Diverges ${o.at === -1 ? "at the start" : `after input ${(o.at ?? 0) + 1} (${JSON.stringify(step?.input.text ?? step?.input.intent)})`}:`}</div>
                {!o.error && o.pointer && document !== undefined && (
                  <div className="changed-step">
                    The first different act comes from{" "}
                    <button className="link" title={`${o.pointer} (show this step)`} onClick={() => onJump?.(o.pointer!)}>{stepName(document, o.pointer).label}</button>
                  </div>
                )}
                {!o.error && o.run && onAccept && reviewing !== t.name && (
                  <button className="small" onClick={() => setReviewing(t.name)}>Accept the new output…</button>
                )}
                {!o.error && o.run && onAccept && reviewing === t.name && (
                  <div className="accept" role="group" aria-label={`New output of ${t.name}`}>
                    <p style={{ margin: "0.3rem 0" }}>Every turn, as the test expects it and as the bot says it now. Keep the new output as what this test expects?</p>
                    <table className="diff" aria-label={`New output of ${t.name}, turn by turn`}>
                      <thead><tr><th>turn</th><th>expected</th><th>the bot now says</th></tr></thead>
                      <tbody>
                        {outputDiff(t, o.run).map((row, k) => (
                          <tr key={k} className={row.changed ? "changed" : ""}>
                            <td>{row.where}</td>
                            <td>{row.expected.join(" · ") || "—"}</td>
                            <td>{row.actual.join(" · ") || "—"}</td>
                          </tr>
                        ))}
                      </tbody>
                    </table>
                    <div className="row">
                      <button className="primary" onClick={() => { setReviewing(null); onAccept(t.name); }}>Keep the new output</button>
                      <button onClick={() => setReviewing(null)}>Cancel</button>
                    </div>
                  </div>
                )}
                {!o.error && reviewing !== t.name && (
                  <table className="diff" aria-label={`Divergence in ${t.name}`}>
                    <thead><tr><th>expected</th><th>the bot now says</th></tr></thead>
                    <tbody>
                      {Array.from({ length: Math.max(o.expected.length, o.actual.length) }, (_, k) => (
                        <tr key={k} className={JSON.stringify(o.expected[k]) === JSON.stringify(o.actual[k]) ? "" : "changed"}>
                          <td>{k < o.expected.length ? payloadText(o.expected[k]) : "—"}</td>
                          <td>{k < o.actual.length ? payloadText(o.actual[k]) : "—"}</td>
                        </tr>
                      ))}
                    </tbody>
                  </table>
                )}
              </>
            )}
          </div>
        );
      })}
    </div>
  );
}
