/** Attaching validation issues to the statements they are about. */
import type { Issue } from "../api/types";
import { parentPointer } from "../dmpl/pointer";

export interface LocatedIssue extends Issue {
  severity: "error" | "warning";
  /** The statement (or, outside statements, the pointer itself) it is shown at. */
  at: string;
}

/** Each issue with the nearest statement at or above its pointer (`statements` holds their pointers). */
export function locateIssues(errors: Issue[], warnings: Issue[], statements: ReadonlySet<string>): LocatedIssue[] {
  const locate = (pointer: string): string => {
    let p = pointer;
    while (p !== "" && !statements.has(p)) p = parentPointer(p);
    return statements.has(p) ? p : pointer;
  };
  return [
    ...errors.map((i) => ({ ...i, severity: "error" as const, at: locate(i.pointer) })),
    ...warnings.map((i) => ({ ...i, severity: "warning" as const, at: locate(i.pointer) })),
  ];
}

export function groupByStatement(issues: LocatedIssue[]): Map<string, LocatedIssue[]> {
  const map = new Map<string, LocatedIssue[]>();
  for (const i of issues) {
    const list = map.get(i.at);
    if (list) list.push(i);
    else map.set(i.at, [i]);
  }
  return map;
}
