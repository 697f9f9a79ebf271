/**
 * Say templates: `So that's one {size} coffee` with a placeholder per variable, `{{` and `}}` for
 * a literal brace. A template compiles to a text literal when it has no placeholder, to
 * `["to_str", name]` when it is one placeholder, else to `["+", "`So that's one `", ["to_str",
 * "size"], "` coffee`"]` (to_str, because `+` joins only strings and a variable may hold a number).
 */
import type { Json } from "../api/types";
import { isLiteral, literalText, toLiteral } from "./words";

export type TemplatePart = { text: string } | { name: string };
export type TemplateResult = { ok: true; value: Json; names: string[] } | { ok: false; message: string; at: number };

const NAME = /^[A-Za-z_]\w*(?:[.-][A-Za-z_]\w*)*$/;

/** The parts of a template, or where and why it is wrong. */
export function templateParts(text: string): { ok: true; parts: TemplatePart[] } | { ok: false; message: string; at: number } {
  const parts: TemplatePart[] = [];
  let buf = "";
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (c === "{" && text[i + 1] === "{") {
      buf += "{";
      i++;
    } else if (c === "}" && text[i + 1] === "}") {
      buf += "}";
      i++;
    } else if (c === "}") {
      return { ok: false, message: `A “}” without its “{” (at character ${i + 1}): write }} for a brace.`, at: i };
    } else if (c === "{") {
      const end = text.indexOf("}", i + 1);
      if (end < 0) return { ok: false, message: `A “{” without its “}” (at character ${i + 1}): write {{ for a brace.`, at: i };
      const name = text.slice(i + 1, end).trim();
      if (!NAME.test(name)) {
        return { ok: false, message: `“{${text.slice(i + 1, end)}}” (at character ${i + 1}) needs a variable name between the braces, such as {size}; write {{ for a brace.`, at: i };
      }
      if (buf) parts.push({ text: buf });
      buf = "";
      parts.push({ name });
      i = end;
    } else buf += c;
  }
  if (buf || parts.length === 0) parts.push({ text: buf });
  return { ok: true, parts };
}

export function compileTemplate(text: string): TemplateResult {
  const r = templateParts(text);
  if (!r.ok) return r;
  const dmpl = r.parts.map((p) => ("name" in p ? ["to_str", p.name] : toLiteral(p.text)));
  const names = r.parts.flatMap((p) => ("name" in p ? [p.name] : []));
  const value: Json = dmpl.length === 1 ? dmpl[0] : ["+", ...dmpl];
  return { ok: true, value, names };
}

const braces = (s: string) => s.replace(/\{/g, "{{").replace(/\}/g, "}}");

function partText(e: Json): string | null {
  if (isLiteral(e)) return braces(literalText(e));
  if (Array.isArray(e) && e.length === 2 && e[0] === "to_str" && typeof e[1] === "string" && !isLiteral(e[1]) && NAME.test(e[1])) return `{${e[1]}}`;
  return null;
}

/** A Say value read back as its template, or null when it is not one (then it is an expression). */
export function templateOf(e: Json | undefined): string | null {
  if (e === undefined) return null;
  let text: string | null;
  if (Array.isArray(e) && e[0] === "+" && e.length > 2) {
    const parts = e.slice(1).map(partText);
    text = parts.some((p) => p === null) ? null : parts.join("");
  } else text = partText(e);
  if (text === null) return null;
  // Only what compiles back to exactly this JSON is shown as a template.
  const back = compileTemplate(text);
  return back.ok && JSON.stringify(back.value) === JSON.stringify(e) ? text : null;
}
