import { useCallback, useEffect, useLayoutEffect, useMemo, useRef, useState, type KeyboardEvent, type PointerEvent, type WheelEvent } from "react";
import type { Json } from "../api/types";
import { buildGraph, fitCollapse, fitScale, onPath, type Viewport } from "../dmpl/graph";
import { outlineRows } from "../dmpl/statements";

interface Props {
  doc: Json;
  selected: string | null;
  path: ReadonlySet<string>;
  onJump: (pointer: string) => void;
}

interface View {
  scale: number;
  x: number;
  y: number;
}

const MIN_ZOOM = 0.1;
const MAX_ZOOM = 2.5;
const clampZoom = (z: number) => Math.min(MAX_ZOOM, Math.max(MIN_ZOOM, z));

/**
 * A picture of the policy, top to bottom in document order. Zoom (buttons, +/−, Ctrl+wheel),
 * pan (drag, wheel, arrows), fit; statements with children collapse and expand (the ▸/▾ button).
 * Click (or Enter on) a card to open its step.
 */
export default function GraphView({ doc, selected, path, onJump }: Props) {
  const box = useRef<HTMLDivElement>(null);
  const [size, setSize] = useState<Viewport | null>(null);
  // What is collapsed starts as what makes the whole picture readable at fit, for this document's shape.
  const [layout, setLayout] = useState<{ collapsed: Set<string>; columns: number } | null>(null);
  const [view, setView] = useState<View>({ scale: 1, x: 0, y: 0 });
  const drag = useRef<{ x: number; y: number; vx: number; vy: number; moved: boolean } | null>(null);

  useLayoutEffect(() => {
    const el = box.current;
    if (!el) return;
    const measure = () => setSize({ width: el.clientWidth, height: el.clientHeight });
    measure();
    const ro = new ResizeObserver(measure);
    ro.observe(el);
    return () => ro.disconnect();
  }, []);

  const shape = useMemo(() => shapeKey(doc), [doc]);
  const shapeRef = useRef<string | null>(null);
  useEffect(() => {
    if (!size || (layout && shapeRef.current === shape)) return;
    shapeRef.current = shape;
    setLayout(fitCollapse(doc, size));
    setRefit((n) => n + 1);
  }, [doc, shape, size, layout]);

  const graph = useMemo(() => buildGraph(doc, layout ?? { collapsed: new Set(), columns: 4 }), [doc, layout]);

  const fit = useCallback(() => {
    if (!size) return;
    const s = fitScale(graph, size);
    // Centred across, the root at the top.
    setView({ scale: s, x: Math.max(0, (size.width - graph.width * s) / 2), y: 0 });
  }, [graph, size]);
  // Fit once the layout for this shape is chosen (not when the writer opens or closes a card).
  const [refit, setRefit] = useState(0);
  const fitted = useRef(0);
  useEffect(() => {
    if (layout && fitted.current !== refit) {
      fitted.current = refit;
      fit();
    }
  }, [layout, refit, fit]);

  const zoomAt = (factor: number, cx?: number, cy?: number) => {
    setView((v) => {
      const scale = clampZoom(v.scale * factor);
      const px = cx ?? (size ? size.width / 2 : 0);
      const py = cy ?? (size ? size.height / 2 : 0);
      // Keep the point under the cursor (or the centre) where it is.
      return { scale, x: px - ((px - v.x) * scale) / v.scale, y: py - ((py - v.y) * scale) / v.scale };
    });
  };

  const toggle = (id: string) => {
    setLayout((l) => {
      if (!l) return l;
      const collapsed = new Set(l.collapsed);
      if (collapsed.has(id)) collapsed.delete(id);
      else collapsed.add(id);
      return { ...l, collapsed };
    });
  };

  const onWheel = (e: WheelEvent) => {
    const rect = box.current?.getBoundingClientRect();
    if (e.ctrlKey || e.metaKey) {
      zoomAt(e.deltaY < 0 ? 1.15 : 1 / 1.15, rect ? e.clientX - rect.left : undefined, rect ? e.clientY - rect.top : undefined);
    } else {
      setView((v) => ({ ...v, x: v.x - e.deltaX, y: v.y - e.deltaY }));
    }
  };
  const onPointerDown = (e: PointerEvent) => {
    if ((e.target as Element).closest(".gnode")) return;
    drag.current = { x: e.clientX, y: e.clientY, vx: view.x, vy: view.y, moved: false };
    (e.currentTarget as Element).setPointerCapture?.(e.pointerId);
  };
  const onPointerMove = (e: PointerEvent) => {
    const d = drag.current;
    if (!d) return;
    d.moved = true;
    setView((v) => ({ ...v, x: d.vx + e.clientX - d.x, y: d.vy + e.clientY - d.y }));
  };
  const onPointerUp = () => {
    drag.current = null;
  };
  const onKeyPan = (e: KeyboardEvent) => {
    const step = 60;
    const moves: Record<string, [number, number]> = { ArrowLeft: [step, 0], ArrowRight: [-step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
    if (e.target !== e.currentTarget) return;
    if (e.key in moves) {
      const [dx, dy] = moves[e.key];
      setView((v) => ({ ...v, x: v.x + dx, y: v.y + dy }));
    } else if (e.key === "+" || e.key === "=") zoomAt(1.2);
    else if (e.key === "-") zoomAt(1 / 1.2);
    else if (e.key === "0") fit();
    else return;
    e.preventDefault();
  };
  const onNodeKey = (e: KeyboardEvent, id: string, collapsible: boolean) => {
    if (e.key === "Enter" || e.key === " ") {
      e.preventDefault();
      onJump(id);
    } else if (collapsible && (e.key === "ArrowRight" || e.key === "ArrowLeft")) {
      e.preventDefault();
      toggle(id);
    }
  };

  const hiddenCount = graph.nodes.filter((n) => n.collapsed).length;
  return (
    <div className="graph">
      <div className="graph-bar row small">
        <button onClick={() => zoomAt(1 / 1.2)} aria-label="Zoom out" title="Zoom out (−)">−</button>
        <span className="muted" aria-live="polite" data-testid="zoom">{Math.round(view.scale * 100)}%</span>
        <button onClick={() => zoomAt(1.2)} aria-label="Zoom in" title="Zoom in (+)">+</button>
        <button onClick={fit} title="Fit the whole picture on screen (0)">Fit</button>
        <button onClick={() => setView({ scale: 1, x: 0, y: 0 })} title="Actual size, from the top (the root)">100%</button>
        <span className="muted grow">
          <span className="legend or">choose one</span> <span className="legend and">in order</span> <span className="legend path">this chat’s path</span>
          {hiddenCount > 0 && ` · ${hiddenCount} collapsed (▸ opens)`}
          {graph.omitted > 0 && ` · showing the first ${graph.nodes.length + graph.nodes.reduce((n, x) => n + x.hidden, 0)} steps; ${graph.omitted} more are in the outline`}
        </span>
        {layout && layout.collapsed.size > 0 && <button onClick={() => setLayout({ ...layout, collapsed: new Set() })}>Expand all</button>}
      </div>
      <div
        className="graph-canvas"
        ref={box}
        tabIndex={0}
        aria-label="Policy picture: arrows pan, + and − zoom, 0 fits"
        onWheel={onWheel}
        onPointerDown={onPointerDown}
        onPointerMove={onPointerMove}
        onPointerUp={onPointerUp}
        onKeyDown={onKeyPan}
      >
        <svg width="100%" height="100%" role="group" aria-label="Policy graph" data-scale={view.scale.toFixed(3)}>
          <g transform={`translate(${view.x},${view.y}) scale(${view.scale})`}>
            {graph.edges.map((e, i) => (
              <polyline key={i} className={`gedge ${e.to && path.has(e.to) ? "on-path" : ""}`} points={e.points.map((p) => `${p.x},${p.y}`).join(" ")} />
            ))}
            {graph.nodes.map((n) => {
              const lit = onPath(n, path);
              const name = n.collapsed ? `${n.label} (collapsed: ${n.hidden} step${n.hidden === 1 ? "" : "s"} inside)` : n.label;
              return (
                <g
                  key={n.id}
                  className={`gnode ${n.kind} ${lit ? "on-path" : ""} ${selected === n.id ? "selected" : ""}`}
                  transform={`translate(${n.x},${n.y})`}
                  tabIndex={0}
                  role="button"
                  aria-label={name}
                  data-pointer={n.id}
                  onClick={() => onJump(n.id)}
                  onKeyDown={(e) => onNodeKey(e, n.id, n.collapsible)}
                >
                  <title>{n.note ? `${n.label}\n\nNote: ${n.note}` : n.label}</title>
                  <rect width={n.width} height={n.height} rx={n.kind === "leaf" ? 6 : 12} />
                  <text x={n.collapsible ? 26 : 10} y={8}>
                    {n.lines.map((l, k) => <tspan key={k} x={n.collapsible ? 26 : 10} dy={k === 0 ? 12 : 15}>{l}</tspan>)}
                    {n.collapsed && <tspan className="hidden-count" x={26} dy={15}>+ {n.hidden} step{n.hidden === 1 ? "" : "s"} inside</tspan>}
                  </text>
                  {n.collapsible && (
                    <g
                      className="gtoggle"
                      role="button"
                      aria-label={n.collapsed ? `Expand ${n.label}` : `Collapse ${n.label}`}
                      aria-expanded={!n.collapsed}
                      onClick={(e) => {
                        e.stopPropagation();
                        toggle(n.id);
                      }}
                    >
                      <rect x={3} y={4} width={18} height={18} rx={4} />
                      <text x={12} y={17} textAnchor="middle">{n.collapsed ? "▸" : "▾"}</text>
                    </g>
                  )}
                </g>
              );
            })}
          </g>
        </svg>
      </div>
    </div>
  );
}

/** What the picture's layout depends on (not the words): which statements there are, nested how. */
function shapeKey(doc: Json): string {
  return outlineRows(doc).map((r) => r.pointer).join("\n");
}
