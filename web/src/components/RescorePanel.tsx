import { useState } from "react";
import { useApi } from "../api/context";
import type { Json, Rescore, SynthesisJob } from "../api/types";

const METRIC_WORDS: Record<string, string> = {
  "next-action accuracy": "how often the bot's next act is the one the conversation has (0 to 1)",
  "free-run alignment": "how closely the bot, left to talk on its own, follows the conversation (−2 to 1)",
};

const signed = (n: number) => `${n > 0 ? "+" : n < 0 ? "−" : "±"}${Math.abs(n).toFixed(3)}`;
const fixed = (n: number | null) => (n === null ? "—" : n.toFixed(2));

/** One click: score the edited draft on the conversations the job scored the learned policy on. */
export function RescorePanel({ job, document }: { job: SynthesisJob; document: Json }) {
  const api = useApi();
  const [result, setResult] = useState<Rescore | null>(null);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
  const run = async () => {
    setBusy(true);
    setError(null);
    try {
      setResult(await api.rescore(job.id, document));
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    } finally {
      setBusy(false);
    }
  };
  return (
    <section aria-label="Score the edited policy" style={{ marginTop: "1rem" }}>
      <div className="row">
        <button className="primary" onClick={() => void run()} disabled={busy}>{busy ? "Scoring…" : "Re-score my edits"}</button>
        <span className="small muted">The current draft (unsaved edits included) against the policy as it was learned, on the same conversations.</span>
      </div>
      {error && <div className="banner error" role="alert">{error}</div>}
      {result && (
        <div data-testid="rescore">
          <table className="score-table" aria-label="Scores before and after your edits">
            <thead><tr><th scope="col">on the {result.on} ({result.n_transcripts} conversations)</th><th scope="col">learned</th><th scope="col">edited</th><th scope="col">change</th></tr></thead>
            <tbody>
              {result.metrics.map((m) => (
                <tr key={m.name} data-testid="rescore-metric">
                  <th scope="row" title={METRIC_WORDS[m.name]}>{m.name}</th>
                  <td>{m.before.toFixed(3)}</td>
                  <td>{m.after.toFixed(3)}</td>
                  <td className={m.change > 0 ? "up" : m.change < 0 ? "down" : ""}>{signed(m.change)}</td>
                </tr>
              ))}
            </tbody>
          </table>
          {result.changed.length === 0 ? (
            <p className="small muted" data-testid="rescore-changed">No conversation scores differently.</p>
          ) : (
            <>
              <p className="small" data-testid="rescore-changed">{result.changed.length} of {result.n_transcripts} conversations score differently:</p>
              <ul className="small">
                {result.changed.map((t) => (
                  <li key={t.id} data-testid="rescore-transcript">
                    <strong>{t.id}</strong>: {t.correct_before} → {t.correct_after} of {t.scored} next acts right; alignment {fixed(t.alignment_before)} → {fixed(t.alignment_after)}
                  </li>
                ))}
              </ul>
            </>
          )}
        </div>
      )}
    </section>
  );
}
