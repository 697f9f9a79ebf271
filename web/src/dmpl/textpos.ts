/** Mapping between JSON Pointers and places in the JSON text of a document. */
import { getLocation, parseTree, type Node } from "jsonc-parser";
import { joinPointer, parsePointer } from "./pointer";

export interface Span {
  from: number;
  to: number;
}

export type TextIndex = Node | undefined;

export function indexText(text: string): TextIndex {
  return parseTree(text, [], { disallowComments: true, allowTrailingComma: false });
}

function child(node: Node, token: string): Node | undefined {
  if (node.type === "object") {
    for (const prop of node.children ?? []) {
      const [key, value] = prop.children ?? [];
      if (key && key.value === token) return value;
    }
    return undefined;
  }
  if (node.type === "array") {
    const i = Number(token);
    return Number.isInteger(i) ? node.children?.[i] : undefined;
  }
  return undefined;
}

/** The span of the value at `pointer`, or of its nearest existing ancestor. */
export function spanOf(index: TextIndex, pointer: string): Span | null {
  if (!index) return null;
  let node: Node = index;
  for (const token of parsePointer(pointer)) {
    const next = child(node, token);
    if (!next) break;
    node = next;
  }
  return { from: node.offset, to: node.offset + node.length };
}

/** The span of the first line of the value at `pointer` (a whole statement would underline too much). */
export function headSpanOf(text: string, index: TextIndex, pointer: string): Span | null {
  const span = spanOf(index, pointer);
  if (!span) return null;
  const eol = text.indexOf("\n", span.from);
  return { from: span.from, to: eol === -1 || eol > span.to ? span.to : Math.max(eol, span.from + 1) };
}

/** The JSON Pointer of the innermost value at a text offset. */
export function pointerAtOffset(text: string, offset: number): string {
  const loc = getLocation(text, offset);
  const path = loc.isAtPropertyKey ? loc.path.slice(0, -1) : loc.path;
  return joinPointer(path.map((p) => String(p)));
}

/** The first line and column (1-based) of a parse error in `text`, or null when it parses. */
export function jsonSyntaxError(text: string): { message: string; line: number; column: number; offset: number } | null {
  try {
    JSON.parse(text);
    return null;
  } catch (e) {
    const message = e instanceof Error ? e.message : String(e);
    const m = /position (\d+)/.exec(message);
    const offset = m ? Number(m[1]) : text.length;
    const before = text.slice(0, offset);
    const line = before.split("\n").length;
    const column = offset - before.lastIndexOf("\n");
    return { message: message.replace(/^JSON\.parse: /, ""), line, column, offset };
  }
}
