import type { SynthesisScore } from "../api/types";
import { costPoints } from "../state/synthesis";

const fmt = (n: number) => (Math.abs(n) >= 100 ? n.toFixed(0) : n.toFixed(2));

/** A line plot of the best cost found so far, one point per report of the search, with axes. */
export function CostPlot({ costs }: { costs: number[] }) {
  const w = 420;
  const h = 120;
  const left = 56; // room for the cost labels
  const bottom = 22; // room for the progress label
  const pts = costPoints(costs, w, h, 8);
  if (pts.length === 0) return <p className="muted small">The best cost appears here as soon as the search reports one.</p>;
  const finite = costs.filter((c) => Number.isFinite(c));
  const first = finite[0];
  const best = Math.min(...finite);
  const worst = Math.max(...finite);
  return (
    <figure className="plot" style={{ margin: 0 }}>
      <svg width={left + w} height={h + bottom} role="img" aria-label={`Best cost: ${fmt(first)} at first, ${fmt(best)} now, over ${costs.length} reports`} data-testid="cost-plot" data-points={pts.length}>
        <g transform={`translate(${left},0)`}>
          <line x1={0} y1={h - 8} x2={w - 8} y2={h - 8} className="axis" data-testid="cost-x-axis" />
          <line x1={0} y1={8} x2={0} y2={h - 8} className="axis" data-testid="cost-y-axis" />
          <polyline points={pts.map(([x, y]) => `${x.toFixed(1)},${y.toFixed(1)}`).join(" ")} fill="none" stroke="var(--accent)" strokeWidth={2} />
          <circle cx={pts[pts.length - 1][0]} cy={pts[pts.length - 1][1]} r={3.5} fill="var(--accent)" />
          <text x={(w - 8) / 2} y={h + 12} textAnchor="middle" className="axis-label">search progress →</text>
        </g>
        <text x={left - 4} y={14} textAnchor="end" className="axis-label">{fmt(worst)}</text>
        <text x={left - 4} y={h - 6} textAnchor="end" className="axis-label">{fmt(best)}</text>
        <text x={4} y={h / 2 + 4} className="axis-label">cost</text>
      </svg>
      <figcaption className="small muted">
        Best cost so far: <strong>{fmt(best)}</strong> (started at {fmt(first)}). The cost counts how badly the policy found so far replays the training conversations, plus a small charge for each rule and condition; lower is better, and it falls as the search finds better policies.
      </figcaption>
    </figure>
  );
}

/** The synthesized policy's scores beside the 4-gram baseline's, as paired bars. */
export function ScoreChart({ scores }: { scores: SynthesisScore[] }) {
  const top = Math.max(1, ...scores.flatMap((s) => [s.synthesized, s.baseline]));
  const bar = (v: number, cls: string, label: string) => (
    <div className="bar-row">
      <div className="track"><div className={`bar ${cls}`} style={{ width: `${(Math.max(0, v) / top) * 100}%` }} /></div>
      <span className="bar-value">{label} {fmt(v)}</span>
    </div>
  );
  return (
    <figure className="scores" style={{ margin: "0.6rem 0 0" }}>
      <figcaption className="row small">
        <strong className="grow">Scores on the test conversations (higher is better)</strong>
        <span><span className="swatch ours" /> synthesized policy</span>
        <span><span className="swatch base" /> 4-gram baseline</span>
      </figcaption>
      <table className="score-table" aria-label="Scores against the 4-gram baseline">
        <tbody>
          {scores.map((s) => (
            <tr key={s.name} data-testid="score">
              <th scope="row">{s.name}</th>
              <td>
                {bar(s.synthesized, "ours", "synthesized")}
                {bar(s.baseline, "base", "4-gram")}
              </td>
            </tr>
          ))}
        </tbody>
      </table>
      <p className="small muted" data-testid="score-explained" style={{ margin: "0.3rem 0 0" }}>
        Next-action accuracy: the share of the bot's next acts, given the conversation so far, that match what was really said (0 to 1). Free-run alignment: how closely the bot, talking on its own, follows each conversation (1 is exactly; below 0, more wrong than right). Bars are drawn from 0 to {fmt(top)}.
      </p>
    </figure>
  );
}
