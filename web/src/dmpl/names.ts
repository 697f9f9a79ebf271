/** The variable names a document sets (fluents, @set, @def), for pickers and undefined-name flags. */
import type { Json } from "../api/types";
import { isObject, isPolicyDocument } from "./statements";
import { isLiteral, literalText } from "./words";

function setNames(target: Json | undefined, out: Set<string>): void {
  if (typeof target === "string" && isLiteral(target)) out.add(literalText(target));
  else if (Array.isArray(target) && target[0] === "") target.slice(1).forEach((t) => setNames(t, out));
  else if (isObject(target)) Object.keys(target).forEach((k) => isLiteral(k) && out.add(literalText(k)));
}

/** Every name the document binds, sorted. */
export function knownNames(doc: Json): string[] {
  const out = new Set<string>();
  if (isPolicyDocument(doc) && isObject(doc.fluents)) Object.keys(doc.fluents).forEach((k) => out.add(k));
  const stack: Json[] = [doc];
  let budget = 200_000; // a 1 MB policy has about 22 000 statements: plenty, and bounded
  while (stack.length > 0 && budget-- > 0) {
    const s = stack.pop();
    if (Array.isArray(s)) s.forEach((x) => (isObject(x) || Array.isArray(x)) && stack.push(x));
    else if (isObject(s)) {
      if ("@set" in s) setNames(s["@set"], out);
      if ("@def" in s && Array.isArray(s["@def"])) setNames(s["@def"][1], out);
      for (const [k, v] of Object.entries(s)) {
        const data = s === doc && (k === "fluents" || k === "intents" || k === "nlu" || k === "utility" || k === "preferences");
        if (!data && (isObject(v) || Array.isArray(v))) stack.push(v);
      }
    }
  }
  return [...out].sort();
}

/** Placeholder names that nothing sets, each with a near miss when there is one. */
export function unknownNames(names: string[], known: string[]): { name: string; hint: string | null }[] {
  const set = new Set(known);
  return names.filter((n, i) => !set.has(n) && names.indexOf(n) === i).map((name) => {
    const low = name.toLowerCase();
    const hint = known.find((k) => k.toLowerCase() === low) ?? known.find((k) => distance(k, name) <= Math.max(1, Math.floor(name.length / 4))) ?? null;
    return { name, hint };
  });
}

function distance(a: string, b: string): number {
  const d = Array.from({ length: a.length + 1 }, (_, i) => [i, ...Array<number>(b.length).fill(0)]);
  for (let j = 1; j <= b.length; j++) d[0][j] = j;
  for (let i = 1; i <= a.length; i++) for (let j = 1; j <= b.length; j++) d[i][j] = Math.min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] === b[j - 1] ? 0 : 1));
  return d[a.length][b.length];
}
