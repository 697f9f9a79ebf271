import { useMemo, type KeyboardEvent } from "react";
import type { Json } from "../api/types";
import { buildGraph } from "../dmpl/graph";

interface Props {
  doc: Json;
  selected: string | null;
  path: ReadonlySet<string>;
  onJump: (pointer: string) => void;
}

/** A picture of the policy; click (or Enter on) a node to open its step. */
export default function GraphView({ doc, selected, path, onJump }: Props) {
  const graph = useMemo(() => buildGraph(doc), [doc]);
  const onKey = (e: KeyboardEvent, id: string) => {
    if (e.key === "Enter" || e.key === " ") {
      e.preventDefault();
      onJump(id);
    }
  };
  return (
    <div className="graph">
      <p className="muted small" style={{ marginTop: 0 }}>
        <strong>OR</strong> nodes choose one option, <strong>AND</strong> nodes do their steps in order; the highlighted path is where the current chat is.
        {graph.omitted > 0 && ` Showing the first ${graph.nodes.length} steps; ${graph.omitted} more are in the outline.`}
      </p>
      <svg width={graph.width} height={graph.height} role="group" aria-label="Policy graph">
        {graph.edges.map((e, i) => (
          <polyline key={i} className="gedge" points={e.points.map((p) => `${p.x},${p.y}`).join(" ")} />
        ))}
        {graph.nodes.map((n) => (
          <g
            key={n.id}
            className={`gnode ${n.kind} ${path.has(n.id) ? "on-path" : ""} ${selected === n.id ? "selected" : ""}`}
            transform={`translate(${n.x - n.width / 2},${n.y - n.height / 2})`}
            tabIndex={0}
            role="button"
            aria-label={n.label}
            data-pointer={n.id}
            onClick={() => onJump(n.id)}
            onKeyDown={(e) => onKey(e, n.id)}
            style={{ cursor: "pointer" }}
          >
            <rect width={n.width} height={n.height} rx={n.kind === "leaf" ? 6 : 14} />
            <text x={10} y={19}>{n.label}</text>
          </g>
        ))}
      </svg>
    </div>
  );
}
