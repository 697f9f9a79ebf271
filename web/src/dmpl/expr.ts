/**
 * The readable expression syntax of appendix A (docs/text-syntax.md, "Expressions"), for writers
 * who type a condition or a value: `size == "large" and not milk`, `count + 1`, `len(items) > 2`.
 * `parseExpr` compiles text to DMPL JSON; `printExpr` writes DMPL back as text, and only when the
 * text compiles to exactly the same JSON (otherwise null: the field offers JSON instead).
 */
import type { Json } from "../api/types";
import { isLiteral, literalText, toLiteral } from "./words";

export type Parsed<T> = { ok: true; value: T } | { ok: false; message: string; at: number };

const KEYWORDS = new Set(["and", "or", "not", "in", "true", "false", "null"]);
const NAME = /^[A-Za-z_]\w*(?:[.-][A-Za-z_]\w*)*/;
const NUMBER = /^(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?/;
// Longest first; typeset symbols are accepted as in the text syntax.
const OPS = ["==", "!=", "<=", ">=", "||", "&&", "//", "<", ">", "|", "!", "+", "-", "*", "/", "%", "(", ")", "[", "]", ",", "≠", "≤", "≥", "¬", "∧", "∨", "×", "÷", "−", "⊥"];
const SYNONYM: Record<string, string> = { "≠": "!=", "≤": "<=", "≥": ">=", "¬": "!", "∧": "&&", "∨": "||", "×": "*", "÷": "/", "−": "-", not: "!", and: "&&", or: "||" };

interface Tok {
  k: "num" | "str" | "name" | "op" | "end";
  v: string;
  at: number;
  value?: Json;
}

class SyntaxErr extends Error {
  constructor(message: string, readonly at: number) {
    super(message);
  }
}

function lex(text: string): Tok[] {
  const out: Tok[] = [];
  let i = 0;
  while (i < text.length) {
    const rest = text.slice(i);
    const ws = /^\s+/.exec(rest);
    if (ws) {
      i += ws[0].length;
      continue;
    }
    const num = NUMBER.exec(rest);
    if (num) {
      out.push({ k: "num", v: num[0], at: i, value: Number(num[0]) });
      i += num[0].length;
      continue;
    }
    if (rest[0] === '"') {
      const m = /^"(?:[^"\\\n]|\\.)*"/.exec(rest);
      if (!m) throw new SyntaxErr("This text has no closing quote (\").", i);
      let value: string;
      try {
        value = JSON.parse(m[0]) as string;
      } catch {
        throw new SyntaxErr("This text has a backslash that is not a valid escape.", i);
      }
      out.push({ k: "str", v: m[0], at: i, value });
      i += m[0].length;
      continue;
    }
    const name = NAME.exec(rest);
    if (name) {
      out.push({ k: "name", v: name[0], at: i });
      i += name[0].length;
      continue;
    }
    const op = OPS.find((o) => rest.startsWith(o));
    if (!op) throw new SyntaxErr(`“${rest[0]}” cannot be used here.`, i);
    if (op === "⊥") out.push({ k: "name", v: "null", at: i });
    else out.push({ k: "op", v: SYNONYM[op] ?? op, at: i });
    i += op.length;
  }
  out.push({ k: "end", v: "", at: text.length });
  return out;
}

const COMPARE = new Set(["==", "!=", "<", "<=", ">", ">=", "|", "in"]);
const VARIADIC = new Set(["+", "*", "&&", "||"]);

class Parser {
  private i = 0;
  constructor(private readonly toks: Tok[]) {}

  private peek(): Tok {
    return this.toks[this.i];
  }
  private next(): Tok {
    return this.toks[this.i++];
  }
  private op(): string | null {
    const t = this.peek();
    if (t.k === "op") return t.v;
    if (t.k === "name" && (t.v === "and" || t.v === "or" || t.v === "not" || t.v === "in")) return SYNONYM[t.v] ?? t.v;
    return null;
  }

  parse(): Json {
    const e = this.or();
    const t = this.peek();
    if (t.k !== "end") throw new SyntaxErr(`“${t.v}” is not expected here (is an “and”, “or” or operator missing?).`, t.at);
    return e;
  }

  private chain(sub: () => Json, ops: Set<string>): Json {
    let left = sub();
    let made: Json[] | null = null;
    for (;;) {
      const op = this.op();
      if (op === null || !ops.has(op)) return left;
      this.next();
      const right = sub();
      if (VARIADIC.has(op) && made !== null && made === left && made[0] === op) made.push(right);
      else left = made = [op, left, right];
    }
  }

  private or(): Json {
    return this.chain(() => this.and(), new Set(["||"]));
  }
  private and(): Json {
    return this.chain(() => this.not(), new Set(["&&"]));
  }
  private not(): Json {
    if (this.op() === "!") {
      this.next();
      return ["!", this.not()];
    }
    return this.compare();
  }
  private compare(): Json {
    const left = this.sum();
    const op = this.op();
    if (op === null || !COMPARE.has(op)) return left;
    this.next();
    const right = this.sum();
    const again = this.op();
    if (again !== null && COMPARE.has(again)) throw new SyntaxErr("Comparisons do not chain (a < b < c): join two with “and”.", this.peek().at);
    return [op, left, right];
  }
  private sum(): Json {
    return this.chain(() => this.product(), new Set(["+", "-"]));
  }
  private product(): Json {
    return this.chain(() => this.unary(), new Set(["*", "/", "//", "%"]));
  }
  private unary(): Json {
    const op = this.op();
    if (op === "-" || op === "+") {
      this.next();
      const t = this.peek();
      if (op === "-" && t.k === "num") {
        this.next();
        return -(t.value as number);
      }
      const x = this.unary();
      return op === "-" ? ["-", x] : x;
    }
    return this.atom();
  }
  private list(close: string): Json[] {
    const items: Json[] = [];
    if (this.op() === close) {
      this.next();
      return items;
    }
    for (;;) {
      items.push(this.or());
      const t = this.next();
      if (t.k === "op" && t.v === close) return items;
      if (!(t.k === "op" && t.v === ",")) throw new SyntaxErr(`A “,” or “${close}” is missing here.`, t.at);
    }
  }
  private atom(): Json {
    const t = this.next();
    if (t.k === "num") {
      if (!Number.isFinite(t.value as number)) throw new SyntaxErr("This number is too large.", t.at);
      return t.value as number;
    }
    if (t.k === "str") return toLiteral(t.value as string);
    if (t.k === "op" && t.v === "(") {
      const e = this.or();
      const c = this.next();
      if (!(c.k === "op" && c.v === ")")) throw new SyntaxErr("A closing “)” is missing here.", c.at);
      return e;
    }
    if (t.k === "op" && t.v === "[") return ["", ...this.list("]")];
    if (t.k === "name") {
      if (t.v === "true") return true;
      if (t.v === "false") return false;
      if (t.v === "null") return null;
      if (KEYWORDS.has(t.v)) throw new SyntaxErr(`“${t.v}” needs something before it.`, t.at);
      if (this.op() === "(") {
        this.next();
        return [t.v, ...this.list(")")];
      }
      if (t.v === "input") throw new SyntaxErr("Write input() for “the user said something”.", t.at);
      return t.v;
    }
    if (t.k === "end") throw new SyntaxErr("Something is missing at the end.", t.at);
    throw new SyntaxErr(`“${t.v}” is not expected here.`, t.at);
  }
}

/** Text in the readable syntax → DMPL JSON, or a message saying where and why it is wrong. */
export function parseExpr(text: string): Parsed<Json> {
  if (text.trim() === "") return { ok: false, message: "Write a value or a condition.", at: 0 };
  try {
    return { ok: true, value: new Parser(lex(text)).parse() };
  } catch (e) {
    if (e instanceof SyntaxErr) return { ok: false, message: `${e.message} (at character ${e.at + 1})`, at: e.at };
    throw e;
  }
}

const INFIX: Record<string, [number, string]> = {
  "||": [1, "or"], "&&": [2, "and"], "==": [4, "=="], "!=": [4, "!="], "<": [4, "<"], "<=": [4, "<="], ">": [4, ">"], ">=": [4, ">="],
  "|": [4, "|"], in: [4, "in"], "+": [5, "+"], "-": [5, "-"], "*": [6, "*"], "/": [6, "/"], "//": [6, "//"], "%": [6, "%"],
};
const ATOM = 9;
const NOT = 3;
const NEG = 7;

class Unfit extends Error {}

function isName(s: string): boolean {
  const m = NAME.exec(s);
  return m !== null && m[0] === s && !KEYWORDS.has(s) && s !== "input";
}

function pr(e: Json): [string, number] {
  if (e === null) return ["null", ATOM];
  if (typeof e === "boolean") return [String(e), ATOM];
  if (typeof e === "number") {
    if (!Number.isFinite(e)) throw new Unfit();
    return [String(e), ATOM];
  }
  if (typeof e === "string") {
    if (isLiteral(e)) return [JSON.stringify(literalText(e)), ATOM];
    if (isName(e)) return [e, ATOM];
    throw new Unfit();
  }
  if (!Array.isArray(e) || e.length === 0) throw new Unfit();
  const [head, ...args] = e;
  if (head === "") return ["[" + args.map((a) => pr(a)[0]).join(", ") + "]", ATOM];
  if (head === "!" && args.length === 1) {
    const [t, p] = pr(args[0]);
    return ["not " + (p >= NOT ? t : `(${t})`), NOT];
  }
  if (head === "-" && args.length === 1) {
    const [t, p] = pr(args[0]);
    if (typeof args[0] === "number" || p < NEG) return [`-(${t})`, NEG];
    return [t.startsWith("-") ? `- ${t}` : `-${t}`, NEG];
  }
  if (typeof head === "string" && head in INFIX) {
    const [prec, word] = INFIX[head];
    const variadic = VARIADIC.has(head);
    if (args.length < 2 || (args.length > 2 && !variadic)) throw new Unfit();
    const parts = args.map((a, i) => {
      const [t, p] = pr(a);
      const same = Array.isArray(a) && a[0] === head;
      const ok = prec === 4 ? p > prec : i === 0 ? p >= prec && !(variadic && same && p === prec) : p > prec;
      return ok ? t : `(${t})`;
    });
    return [parts.join(` ${word} `), prec];
  }
  if (typeof head === "string" && (isName(head) || head === "input" || head === "return")) {
    return [`${head}(` + args.map((a) => pr(a)[0]).join(", ") + ")", ATOM];
  }
  throw new Unfit();
}

function same(a: Json, b: Json): boolean {
  return JSON.stringify(a) === JSON.stringify(b);
}

/** DMPL JSON → readable text, or null when the syntax cannot write it exactly (dictionaries, …). */
export function printExpr(e: Json | undefined): string | null {
  if (e === undefined) return null;
  let text: string;
  try {
    text = pr(e)[0];
  } catch (err) {
    if (err instanceof Unfit) return null;
    throw err;
  }
  const back = parseExpr(text);
  return back.ok && same(back.value, e) ? text : null;
}
