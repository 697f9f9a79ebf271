import { useEffect, useRef, useState } from "react";
import { useApi } from "../api/context";
import type { Json, SynthesisJob } from "../api/types";
import { ScoreChart } from "./charts";
import { RescorePanel } from "./RescorePanel";

/**
 * For a policy that synthesis made: a button in the editor's header opening its scores against
 * the 4-gram baseline. Renders nothing for other policies (or a server without synthesis).
 */
export function LearnedScores({ policyId, document }: { policyId: number | string; document: Json }) {
  const api = useApi();
  const [job, setJob] = useState<SynthesisJob | null>(null);
  const dialog = useRef<HTMLDialogElement>(null);
  useEffect(() => {
    let live = true;
    api.listSynthesis().then(
      (jobs) => {
        const made = jobs.find((j) => j.result && String(j.result.policy_id) === String(policyId));
        if (live && made) setJob(made);
      },
      () => undefined,
    );
    return () => {
      live = false;
    };
  }, [api, policyId]);
  const scores = job?.result?.scores ?? [];
  if (!job || scores.length === 0) return null;
  return (
    <>
      <button onClick={() => dialog.current?.showModal()} title="This policy was learned from transcripts">Learned: scores…</button>
      <dialog ref={dialog} aria-labelledby="learned-title" style={{ width: 700 }}>
        <h2 id="learned-title">Learned from transcripts</h2>
        <p className="small muted" style={{ margin: "0.3rem 0" }}>Synthesis job {String(job.id)}; compared with a 4-gram model of the same training conversations.</p>
        <ScoreChart scores={scores} />
        <RescorePanel job={job} document={document} />
        <div className="row" style={{ justifyContent: "flex-end", marginTop: "0.8rem" }}>
          <button onClick={() => dialog.current?.close()} autoFocus>Close</button>
        </div>
      </dialog>
    </>
  );
}
