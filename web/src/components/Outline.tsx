import { memo, useEffect, useMemo, useRef, useState, type DragEvent, type KeyboardEvent } from "react";
import { isLocked, noteText } from "../dmpl/locks";
import type { Json } from "../api/types";
import { getAt } from "../dmpl/pointer";
import { isObject, type OutlineRow } from "../dmpl/statements";
import { endOfConversation, type FlowNote } from "../dmpl/flow";
import { statementWords, wordsToString } from "../dmpl/words";
import type { LocatedIssue } from "../state/issues";
import { Words } from "./Words";

export const ROW_HEIGHT = 36;
const OVERSCAN = 8;

const KIND: Record<string, [string, string]> = {
  "@act": ["Say", "k-act"],
  "@set": ["Remember", "k-set"],
  "@def": ["Define", ""],
  "@run": ["Run", ""],
  "@use": ["Use", ""],
  "@pop": ["Finish", ""],
  "@hop": ["Repeat", ""],
  "@do": ["Steps", ""],
  "@fork": ["Choose", "k-fork"],
};

type Item = { kind: "head"; root: string; pointer: string } | { kind: "row"; row: OutlineRow } | { kind: "end"; note: FlowNote };

/** The rows plus a heading before each root (main, then each component), and after main's
 * steps what happens then (the conversation starts over, or ends). */
export function outlineItems(rows: OutlineRow[], end?: FlowNote): Item[] {
  const items: Item[] = [];
  let inMain = false;
  for (const row of rows) {
    if (row.depth === 0) {
      if (inMain && end) items.push({ kind: "end", note: end });
      inMain = row.root === "main";
      items.push({ kind: "head", root: row.root, pointer: row.pointer });
    }
    items.push({ kind: "row", row });
  }
  if (inMain && end) items.push({ kind: "end", note: end });
  return items;
}

/** The first and last item index to render for a scroll position (inclusive, exclusive). */
export function visibleRange(scrollTop: number, height: number, count: number): [number, number] {
  const first = Math.max(0, Math.floor(scrollTop / ROW_HEIGHT) - OVERSCAN);
  const last = Math.min(count, Math.ceil((scrollTop + height) / ROW_HEIGHT) + OVERSCAN);
  return [first, last];
}

interface Props {
  doc: Json;
  rows: OutlineRow[];
  selected: string | null;
  collapsed: ReadonlySet<string>;
  issues: Map<string, LocatedIssue[]>;
  path: ReadonlySet<string>;
  onSelect: (pointer: string) => void;
  onToggle: (pointer: string) => void;
  onMove: (pointer: string, delta: -1 | 1) => void;
  onMoveBefore: (pointer: string, target: string) => void;
  onDelete: (pointer: string) => void;
  onDuplicate: (pointer: string) => void;
  onOpen: (pointer: string) => void;
}

interface RowProps {
  stmt: Json | undefined;
  row: OutlineRow;
  top: number;
  selected: boolean;
  collapsed: boolean;
  onPath: boolean;
  dropTarget: boolean;
  issues: LocatedIssue[] | undefined;
  onSelect: (pointer: string) => void;
  onToggle: (pointer: string) => void;
  onDragStart: (e: DragEvent, pointer: string) => void;
  onDragOver: (e: DragEvent, pointer: string) => void;
  onDrop: (e: DragEvent, pointer: string) => void;
}

const Row = memo(function Row(p: RowProps) {
  const { row, stmt } = p;
  const words = statementWords(stmt);
  const [label, cls] = row.block === "ask" ? ["Ask", "k-ask"] : row.block === "handler" ? ["Anytime", "k-ask"] : row.effect ? KIND[row.effect] : ["Step", ""];
  const note = isObject(stmt) && typeof stmt.note === "string" ? stmt.note : null;
  const errors = p.issues?.filter((i) => i.severity === "error").length ?? 0;
  const warnings = (p.issues?.length ?? 0) - errors;
  const classes = ["orow", p.selected && "selected", p.onPath && "on-path", p.dropTarget && "drop-target"].filter(Boolean).join(" ");
  return (
    <div
      id={"o:" + row.pointer}
      role="treeitem"
      aria-level={row.depth + 1}
      aria-selected={p.selected}
      aria-expanded={row.hasChildren ? !p.collapsed : undefined}
      aria-label={wordsToString(words) + (isLocked(note) ? ". Locked" : "") + (noteText(note) ? `. Note: ${noteText(note)}` : "") + (errors ? `. ${errors} error${errors > 1 ? "s" : ""}` : "")}
      data-pointer={row.pointer}
      className={classes}
      style={{ top: p.top, height: ROW_HEIGHT, paddingLeft: 8 + row.depth * 22 }}
      draggable={row.parentList !== null}
      onClick={() => p.onSelect(row.pointer)}
      onDragStart={(e) => p.onDragStart(e, row.pointer)}
      onDragOver={(e) => p.onDragOver(e, row.pointer)}
      onDrop={(e) => p.onDrop(e, row.pointer)}
    >
      {row.hasChildren ? (
        <button
          className="toggle"
          tabIndex={-1}
          aria-label={p.collapsed ? "Expand" : "Collapse"}
          onClick={(e) => {
            e.stopPropagation();
            p.onToggle(row.pointer);
          }}
        >
          {p.collapsed ? "▸" : "▾"}
        </button>
      ) : (
        <span className="toggle" />
      )}
      <span className={`kind ${cls}`} title={row.inFork ? "one option of the choice above" : undefined}>{label}</span>
      <span className="sentence"><Words words={words} /></span>
      {isLocked(note) && <span className="lock" title="Locked: kept when a policy is learned from this one">locked</span>}
      {noteText(note) && <span className="note" title={noteText(note)}>{noteText(note)}</span>}
      {errors > 0 && <span className="badge error" title={p.issues!.filter((i) => i.severity === "error").map((i) => i.message).join("\n")}>{errors} error{errors > 1 ? "s" : ""}</span>}
      {warnings > 0 && <span className="badge warning" title={p.issues!.filter((i) => i.severity === "warning").map((i) => i.message).join("\n")}>{warnings} warning{warnings > 1 ? "s" : ""}</span>}
    </div>
  );
});

/** The statements as an indented, virtualised tree of plain-words rows. */
export function Outline(props: Props) {
  const { rows, selected } = props;
  const end = useMemo(() => endOfConversation(props.doc), [props.doc]);
  const items = useMemo(() => outlineItems(rows, end), [rows, end]);
  const indexOf = useMemo(() => {
    const m = new Map<string, number>();
    items.forEach((it, i) => {
      if (it.kind === "row") m.set(it.row.pointer, i);
    });
    return m;
  }, [items]);
  const box = useRef<HTMLDivElement>(null);
  const [scrollTop, setScrollTop] = useState(0);
  const [height, setHeight] = useState(700);
  const [dragging, setDragging] = useState<string | null>(null);
  const [dropOn, setDropOn] = useState<string | null>(null);

  useEffect(() => {
    const el = box.current;
    if (!el || typeof ResizeObserver === "undefined") return;
    const ro = new ResizeObserver(() => setHeight(el.clientHeight || 700));
    ro.observe(el);
    return () => ro.disconnect();
  }, []);

  // Keep the selected row in view (it may not be rendered at all when far away).
  useEffect(() => {
    const el = box.current;
    if (!el || selected === null) return;
    const i = indexOf.get(selected);
    if (i === undefined) return;
    const top = i * ROW_HEIGHT;
    const far = top < el.scrollTop - ROW_HEIGHT || top > el.scrollTop + el.clientHeight;
    // A jump from elsewhere (the chat, the picture) lands mid-view; a step with the arrows scrolls one row.
    if (far) el.scrollTop = Math.max(0, top - el.clientHeight / 2);
    else if (top < el.scrollTop) el.scrollTop = Math.max(0, top - ROW_HEIGHT);
    else if (top + ROW_HEIGHT > el.scrollTop + el.clientHeight) el.scrollTop = top - el.clientHeight + 2 * ROW_HEIGHT;
  }, [selected, indexOf]);

  const rowIndex = selected === null ? -1 : rows.findIndex((r) => r.pointer === selected);
  const onKey = (e: KeyboardEvent) => {
    if (rows.length === 0) return;
    const cur = rows[rowIndex] ?? null;
    const select = (i: number) => props.onSelect(rows[Math.max(0, Math.min(rows.length - 1, i))].pointer);
    if (e.key === "ArrowDown" && e.altKey && cur) props.onMove(cur.pointer, 1);
    else if (e.key === "ArrowUp" && e.altKey && cur) props.onMove(cur.pointer, -1);
    else if (e.key === "ArrowDown") select(rowIndex + 1);
    else if (e.key === "ArrowUp") select(rowIndex <= 0 ? 0 : rowIndex - 1);
    else if (e.key === "Home") select(0);
    else if (e.key === "End") select(rows.length - 1);
    else if (e.key === "ArrowRight" && cur?.hasChildren && props.collapsed.has(cur.pointer)) props.onToggle(cur.pointer);
    else if (e.key === "ArrowLeft" && cur?.hasChildren && !props.collapsed.has(cur.pointer)) props.onToggle(cur.pointer);
    else if (e.key === "ArrowLeft" && cur && cur.depth > 0) {
      for (let i = rowIndex - 1; i >= 0; i--) if (rows[i].depth < cur.depth) return select(i);
    } else if ((e.key === "Delete" || e.key === "Backspace") && cur) props.onDelete(cur.pointer);
    else if (e.key.toLowerCase() === "d" && (e.ctrlKey || e.metaKey) && cur) props.onDuplicate(cur.pointer);
    else if (e.key === "Enter" && cur) props.onOpen(cur.pointer);
    else return;
    e.preventDefault();
  };

  const [first, last] = visibleRange(scrollTop, height, items.length);
  const visible = items.slice(first, last);
  return (
    <div
      ref={box}
      className="outline"
      role="tree"
      aria-label="Policy outline"
      tabIndex={0}
      aria-activedescendant={selected !== null && indexOf.has(selected) ? "o:" + selected : undefined}
      onKeyDown={onKey}
      onScroll={(e) => setScrollTop(e.currentTarget.scrollTop)}
    >
      <div style={{ height: items.length * ROW_HEIGHT, position: "relative" }}>
        {visible.map((it, k) => {
          const i = first + k;
          if (it.kind === "end") {
            return (
              <div key="end" className={`flow-end ${it.note.warn ? "warn" : ""}`} style={{ top: i * ROW_HEIGHT, minHeight: ROW_HEIGHT }} role="note" data-testid="conversation-end">
                {it.note.warn ? "⚠ " : "↻ "}{it.note.text}
              </div>
            );
          }
          if (it.kind === "head") {
            return (
              <div key={"h:" + it.pointer} className="root-head" style={{ top: i * ROW_HEIGHT, height: ROW_HEIGHT }} aria-hidden="true">
                {it.root === "main" ? "The conversation (main)" : `Component: ${it.root}`}
              </div>
            );
          }
          const r = it.row;
          return (
            <Row
              key={r.pointer}
              row={r}
              stmt={getAt(props.doc, r.pointer)}
              top={i * ROW_HEIGHT}
              selected={r.pointer === selected}
              collapsed={props.collapsed.has(r.pointer)}
              onPath={props.path.has(r.pointer)}
              dropTarget={dropOn === r.pointer && dragging !== null}
              issues={props.issues.get(r.pointer)}
              onSelect={props.onSelect}
              onToggle={props.onToggle}
              onDragStart={(e, p) => {
                setDragging(p);
                e.dataTransfer.effectAllowed = "move";
                e.dataTransfer.setData("text/plain", p);
              }}
              onDragOver={(e, p) => {
                if (dragging === null || r.parentList === null) return;
                e.preventDefault();
                setDropOn(p);
              }}
              onDrop={(e, p) => {
                e.preventDefault();
                const from = dragging ?? e.dataTransfer.getData("text/plain");
                setDragging(null);
                setDropOn(null);
                if (from && from !== p) props.onMoveBefore(from, p);
              }}
            />
          );
        })}
      </div>
    </div>
  );
}
