import { payloadText, type TestOutcome, type TestTranscript } from "../state/chat";

interface Props {
  tests: TestTranscript[];
  outcomes: TestOutcome[] | null;
  onRemove: (name: string) => void;
}

/** Saved test conversations and, after "Run tests", where each one diverges, side by side. */
export function TestsPanel({ tests, outcomes, onRemove }: Props) {
  return (
    <div className="small">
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
                {!o.error && (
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
