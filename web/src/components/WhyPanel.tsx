import type { PlanView } from "../state/plans";

interface Props {
  plans: PlanView[];
  onJump: (pointer: string) => void;
}

function turnTitle(p: PlanView): string {
  return p.turn === 0 ? "At the start" : `After input ${p.turn}${p.input ? ` (“${p.input}”)` : ""}`;
}

/** For every fork of the conversation: which option it took and why (a planning fork with the branches weighed). */
export function WhyPanel({ plans, onJump }: Props) {
  if (plans.length === 0) {
    return <p className="muted small">No choices yet. Each fork the conversation goes through explains here which option it took and why.</p>;
  }
  // The latest turn first (what the bot just did is what a writer asks about); in order within a turn.
  const ordered = plans.map((p, i) => ({ p, i })).sort((a, b) => b.p.turn - a.p.turn || a.i - b.i);
  return (
    <div aria-label="Planning decisions">
      {ordered.map(({ p, i }) => (
        <section key={i} className="explain" data-testid={p.kind === "choice" ? "choice" : "plan"} aria-label={`${p.kind === "replan" ? "Re-planned" : p.kind === "choice" ? "Chose" : "Planned"} ${turnTitle(p).toLowerCase()}`}>
          <div className="row small muted">
            <span className="grow">{turnTitle(p)} · {p.how}{p.horizon !== null && !p.how.includes("first option") && !p.how.includes("handles") ? `, ${p.horizon} step${p.horizon === 1 ? "" : "s"} ahead` : ""}</span>
          </div>
          <div>
            <button className="link" onClick={() => onJump(p.pointer)} title={`Show the fork ${p.pointer} in the outline`}>{p.forkLabel}</button>
          </div>
          {p.chosenBranch ? (
            <div className="small" data-testid="chosen-branch">
              Took <button className="link" onClick={() => onJump(p.chosenBranch!.pointer)} title={`${p.chosenBranch.pointer} (show this step)`}>{p.chosenBranch.label}</button>
              {p.previous && p.previous.pointer !== p.chosenBranch.pointer && (
                <> instead of <button className="link" onClick={() => onJump(p.previous!.pointer)} title={`${p.previous.pointer} (show this step)`}>{p.previous.label}</button></>
              )}
            </div>
          ) : p.previous ? (
            <div className="small">Kept <button className="link" onClick={() => onJump(p.previous!.pointer)} title={p.previous.pointer}>{p.previous.label}</button></div>
          ) : null}
          {p.reason && <p className="reason">{p.reason}</p>}
          {p.branches.length > 0 && (
            <table className="plan-table" aria-label={`Branches weighed at ${p.forkLabel}`}>
              <thead>
                <tr><th scope="col">Option</th><th scope="col">Value</th><th scope="col">Passes</th><th scope="col">Then</th></tr>
              </thead>
              <tbody>
                {p.branches.map((b) => (
                  <tr key={`${b.index}-${b.continuing}`} className={b.chosen ? "won" : ""} aria-current={b.chosen ? "true" : undefined}>
                    <td>
                      <button className="link" onClick={() => onJump(b.pointer)} title={`Show ${b.pointer} in the outline`}>{b.label}</button>
                      {b.chosen && <span className="chosen-mark"> ✓ chosen</span>}
                      {b.continuing && <div className="muted">the branch already under way</div>}
                      {b.handler && <div className="muted">handles the user’s input</div>}
                    </td>
                    <td>
                      <strong>{b.value}</strong>
                      {b.gains.map((g, k) => <div key={k} className="gain" title={g.pointer ?? undefined}>{g.text}</div>)}
                    </td>
                    <td>{b.passes}</td>
                    <td>{b.outcome}{b.error && <div className="bad">{b.error}</div>}</td>
                  </tr>
                ))}
              </tbody>
            </table>
          )}
        </section>
      ))}
    </div>
  );
}
