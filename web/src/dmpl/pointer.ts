/** JSON Pointer (RFC 6901) reading and immutable writing with structural sharing. */
import type { Json } from "../api/types";

export function escapeToken(token: string): string {
  return token.replace(/~/g, "~0").replace(/\//g, "~1");
}

export function parsePointer(pointer: string): string[] {
  if (pointer === "") return [];
  if (!pointer.startsWith("/")) throw new Error(`A JSON Pointer starts with "/": ${pointer}`);
  return pointer
    .slice(1)
    .split("/")
    .map((t) => t.replace(/~1/g, "/").replace(/~0/g, "~"));
}

export function joinPointer(tokens: (string | number)[]): string {
  return tokens.map((t) => "/" + escapeToken(String(t))).join("");
}

export function childPointer(pointer: string, token: string | number): string {
  return pointer + "/" + escapeToken(String(token));
}

export function parentPointer(pointer: string): string {
  const i = pointer.lastIndexOf("/");
  return i <= 0 ? "" : pointer.slice(0, i);
}

export function lastToken(pointer: string): string {
  const tokens = parsePointer(pointer);
  return tokens[tokens.length - 1] ?? "";
}

/** The value at `pointer`, or undefined when the path does not exist. */
export function getAt(doc: Json | undefined, pointer: string): Json | undefined {
  let cur: Json | undefined = doc;
  for (const token of parsePointer(pointer)) {
    if (Array.isArray(cur)) {
      const i = Number(token);
      if (!Number.isInteger(i) || i < 0 || i >= cur.length) return undefined;
      cur = cur[i];
    } else if (cur !== null && typeof cur === "object") {
      if (!Object.prototype.hasOwnProperty.call(cur, token)) return undefined;
      cur = cur[token];
    } else {
      return undefined;
    }
  }
  return cur;
}

function update(doc: Json, tokens: string[], fn: (old: Json | undefined) => Json | undefined): Json {
  if (tokens.length === 0) {
    const v = fn(doc);
    if (v === undefined) throw new Error("Cannot remove the document root");
    return v;
  }
  const [head, ...rest] = tokens;
  if (Array.isArray(doc)) {
    const i = Number(head);
    if (!Number.isInteger(i) || i < 0 || i > doc.length) throw new Error(`No index ${head}`);
    const copy = doc.slice();
    if (rest.length === 0) {
      const v = fn(doc[i]);
      if (v === undefined) copy.splice(i, 1);
      else copy[i] = v;
    } else {
      copy[i] = update(doc[i], rest, fn);
    }
    return copy;
  }
  if (doc !== null && typeof doc === "object") {
    const copy: { [k: string]: Json } = { ...doc };
    if (rest.length === 0) {
      const v = fn(doc[head]);
      if (v === undefined) delete copy[head];
      else copy[head] = v;
    } else {
      if (!(head in doc)) throw new Error(`No key ${head}`);
      copy[head] = update(doc[head], rest, fn);
    }
    return copy;
  }
  throw new Error(`Cannot descend into a ${doc === null ? "null" : typeof doc} at ${head}`);
}

/** A copy of `doc` with the value at `pointer` replaced (or removed when `value` is undefined). */
export function setAt(doc: Json, pointer: string, value: Json | undefined): Json {
  return update(doc, parsePointer(pointer), () => value);
}

export function removeAt(doc: Json, pointer: string): Json {
  return setAt(doc, pointer, undefined);
}

/** Insert `value` into the array at `arrayPointer` at `index`. */
export function insertAt(doc: Json, arrayPointer: string, index: number, value: Json): Json {
  return update(doc, parsePointer(arrayPointer), (arr) => {
    if (!Array.isArray(arr)) throw new Error(`${arrayPointer || "the root"} is not a list`);
    const copy = arr.slice();
    copy.splice(Math.max(0, Math.min(index, copy.length)), 0, value);
    return copy;
  });
}

/** True when `pointer` is `ancestor` or lies beneath it. */
export function isWithin(pointer: string, ancestor: string): boolean {
  return pointer === ancestor || pointer.startsWith(ancestor + "/");
}
