/** Plain-words renderings of DMPL statements and expressions, for writers who never read JSON. */
import type { Json } from "../api/types";
import { readAsk, readHandler, type Ask } from "./ask";
import { isKnownEvent } from "./events";
import { effectOf, isObject } from "./statements";
import { templateOf } from "./template";

/** A piece of a sentence: plain words, a quotation (q), a variable name (n) or raw code (c). */
export interface Seg {
  t: string;
  k?: "q" | "n" | "c";
}
export type Words = Seg[];

const MAX_CODE = 60;

export function wordsToString(words: Words): string {
  return words.map((s) => (s.k === "q" ? `“${s.t}”` : s.t)).join("");
}

export function isLiteral(v: Json | undefined): v is string {
  return typeof v === "string" && v.length >= 2 && v.startsWith("`") && v.endsWith("`");
}

export function literalText(v: string): string {
  return v.slice(1, -1);
}

export function toLiteral(text: string): string {
  return "`" + text + "`";
}

function code(v: Json): Seg {
  const s = JSON.stringify(v);
  return { t: s.length > MAX_CODE ? s.slice(0, MAX_CODE - 1) + "…" : s, k: "c" };
}

const SYMBOL_WORDS: Record<string, string> = {
  _input: "what the user said",
  // the NLU's confidence in the intent it read (1 when the input named it; docs/language.md)
  _confidence: "how sure the bot is of the user’s intent",
  _return: "the returned value",
  _args: "the arguments",
};

const COMPARE: Record<string, string> = {
  "==": " is ",
  "!=": " is not ",
  ">": " is more than ",
  ">=": " is at least ",
  "<": " is less than ",
  "<=": " is at most ",
};
const JOINERS: Record<string, string> = { "&&": " and ", "||": " or ", "+": " + ", "-": " − ", "*": " × ", "/": " ÷ ", "++": " followed by " };

function join(parts: Words[], sep: string): Words {
  const out: Words = [];
  parts.forEach((p, i) => {
    if (i > 0) out.push({ t: sep });
    out.push(...p);
  });
  return out;
}

/** An expression (§2) in words. */
export function exprWords(e: Json | undefined, depth = 0): Words {
  if (e === undefined) return [{ t: "nothing" }];
  if (depth > 4) return [code(e)];
  if (typeof e === "string") {
    if (isLiteral(e)) return [{ t: literalText(e), k: "q" }];
    if (e in SYMBOL_WORDS) return [{ t: SYMBOL_WORDS[e] }];
    return [{ t: e, k: "n" }];
  }
  if (typeof e === "number" || typeof e === "boolean" || e === null) {
    return [{ t: e === null ? "nothing" : e === true ? "yes" : e === false ? "no" : String(e), k: "c" }];
  }
  if (!Array.isArray(e)) return [code(e)];
  if (e.length === 0) return [code(e)];
  const [op, ...args] = e;
  const sub = (x: Json): Words => exprWords(x, depth + 1);
  if (typeof op === "string") {
    if (op === "input" && args.length === 1 && isLiteral(args[0]) && isKnownEvent(literalText(args[0]))) {
      return [{ t: "the backend reports " }, { t: literalText(args[0]), k: "n" }];
    }
    if (op === "input") return args.length === 0 ? [{ t: "the user said something" }] : [{ t: "the user says " }, ...sub(args[0])];
    if (op === "!" && args.length === 1) return [{ t: "not " }, ...sub(args[0])];
    if ((op === "!=" || op === "==") && args.length === 2 && args[1] === null) {
      return [...sub(args[0]), { t: op === "!=" ? " is known" : " is not known yet" }];
    }
    if (op in COMPARE && args.length === 2) return [...sub(args[0]), { t: COMPARE[op] }, ...sub(args[1])];
    if (op in JOINERS && args.length >= 2) return join(args.map(sub), JOINERS[op]);
    if (op === "get" && args.length === 2) {
      if (args[1] === "_input" && (args[0] === "`text`" || args[0] === "`intent`")) {
        return [{ t: args[0] === "`text`" ? "the user’s words" : "the user’s intent" }];
      }
      const key: Words = isLiteral(args[0]) ? [{ t: literalText(args[0]), k: "n" }] : sub(args[0]);
      return [...sub(args[1]), { t: "’s " }, ...key];
    }
    if (op === "in" && args.length === 2) return [...sub(args[0]), { t: " is in " }, ...sub(args[1])];
    if ((op === "?" || op === "exists") && args.length === 1) return [...sub(args[0]), { t: " is known" }];
    if (op === "return") return args.length === 0 ? [{ t: "a value came back" }] : [{ t: "the returned value is " }, ...sub(args[0])];
    if (op === "" ) return [{ t: "the list (" }, ...join(args.map(sub), ", "), { t: ")" }];
    if (op === "pick" && args.length === 1) return [{ t: "a random one of " }, ...sub(args[0])];
    if (op === "len" && args.length === 1) return [{ t: "the length of " }, ...sub(args[0])];
    if (op === "to_str" && args.length === 1) return [...sub(args[0]), { t: " as text" }];
    const name = isLiteral(op) ? literalText(op) : op;
    return [{ t: name, k: "n" }, { t: "(" }, ...join(args.map(sub), ", "), { t: ")" }];
  }
  return [code(e)];
}

function namesWords(names: Json): Words {
  if (isLiteral(names)) return [{ t: literalText(names), k: "n" }];
  if (Array.isArray(names) && names[0] === "") {
    return join(names.slice(1).map((n) => (isLiteral(n) ? [{ t: literalText(n), k: "n" as const }] : exprWords(n))), ", ");
  }
  return exprWords(names);
}

function schemeWords(scheme: Json | undefined): Words {
  if (isObject(scheme)) {
    if (typeof scheme.depth === "number") {
      const d = scheme.depth;
      return [{ t: `choose the best of these (look ${d} step${d === 1 ? "" : "s"} ahead)` }];
    }
    if (isObject(scheme.mcts)) {
      const it = scheme.mcts.iterations;
      const d = scheme.mcts.depth;
      return [{ t: `choose the best of these by trying ${String(it ?? "many")} futures (${String(d ?? "?")} steps ahead)` }];
    }
    if (scheme.random === true) return [{ t: "pick one of these at random" }];
  }
  return [{ t: "do the first of these that applies" }];
}

/** The effect of a statement in words ("say ‘Hello’", "remember flavor = …"). */
export function effectWords(stmt: Json | undefined): Words {
  const effect = effectOf(stmt);
  if (!isObject(stmt) || effect === null) return [{ t: "a step with nothing to do (needs an action)" }];
  const v = stmt[effect];
  switch (effect) {
    case "@act": {
      if (isLiteral(v)) return [{ t: "say " }, { t: literalText(v), k: "q" }];
      // A template reads as the writer wrote it: “So that's one {size} coffee”.
      const template = templateOf(v);
      if (template !== null) return [{ t: "say " }, { t: template, k: "q" }];
      // A payload with words and an intent (as synthesis writes them): the words, then the
      // intent; either may be a template filled from what the user named (“your {flavor} cake”).
      const said = isObject(v) ? (isLiteral(v["`text`"]) ? literalText(v["`text`"]) : templateOf(v["`text`"])) : null;
      if (isObject(v) && said !== null) {
        const intent = v["`intent`"];
        const label = isLiteral(intent) ? literalText(intent) : templateOf(intent);
        const tail: Words = label !== null ? [{ t: " (" }, { t: label, k: "n" }, { t: ")" }] : [];
        return [{ t: "say " }, { t: said, k: "q" }, ...tail];
      }
      return [{ t: "say " }, ...exprWords(v)];
    }
    case "@set":
      return [{ t: "remember " }, ...namesWords(v), { t: " = " }, ...exprWords(stmt.val)];
    case "@def": {
      if (Array.isArray(v) && v[0] === "" && v.length >= 2) {
        const [, name, ...params] = v;
        return [
          { t: "define " },
          ...namesWords(name),
          { t: "(" },
          ...join(params.map((p) => namesWords(p)), ", "),
          { t: ")" },
        ];
      }
      return [{ t: "define " }, ...exprWords(v)];
    }
    case "@run": {
      const base: Words = [{ t: "run " }, ...(isLiteral(v) ? [{ t: literalText(v), k: "n" as const }] : exprWords(v))];
      return "args" in stmt ? [...base, { t: " with " }, ...exprWords(stmt.args)] : base;
    }
    case "@use": {
      const base: Words = [{ t: "use the definitions of " }, ...(isLiteral(v) ? [{ t: literalText(v), k: "n" as const }] : exprWords(v))];
      return "import" in stmt ? [...base, { t: ": " }, ...namesWords(stmt.import)] : base;
    }
    case "@pop":
      return v === null ? [{ t: "finish here" }] : [{ t: "finish, giving back " }, ...exprWords(v)];
    case "@hop":
      return v === 1 ? [{ t: "go back and repeat the enclosing step" }] : [{ t: `go back ${String(v)} levels and repeat that step` }];
    case "@do":
      return [{ t: "do these in order" }];
    case "@fork":
      return schemeWords(stmt.scheme);
  }
}

/** The condition and wait of a statement in words, or [] when it has neither. */
export function guardWords(stmt: Json | undefined): Words {
  if (!isObject(stmt)) return [];
  const out: Words = [];
  if ("await" in stmt) {
    const a = stmt.await;
    if (Array.isArray(a) && a.length === 1 && a[0] === "input") out.push({ t: "wait for the user’s answer, then " });
    else out.push({ t: "wait until " }, ...exprWords(a), { t: ", then " });
  }
  // "only if" is checked before the wait (§3.2): say so when a step has both.
  if ("if" in stmt) out.unshift({ t: "if " }, ...exprWords(stmt.if), { t: "await" in stmt ? " (checked before waiting): " : ": " });
  return out;
}

/** An Ask-for block in words: “ask “What size…?” and remember the answer as size (small or large)”. */
export function askWords(a: Ask): Words {
  const q: Words = [{ t: "ask " }, { t: a.question, k: "q" }, { t: " and remember the answer as " }, { t: a.variable, k: "n" }];
  const what =
    a.answer === "text" ? "any words" : a.answer === "intent" ? "one of the intents" : a.values.map((v) => v.value).join(a.values.length === 2 ? " or " : ", ");
  const again = a.answer === "text" ? "" : a.tries === 0 ? "; asks again until understood" : `; ${a.tries} tries, then ${a.giveUp === "finish" ? "finishes" : `takes “${a.giveUpValue}”`}`;
  return [...q, { t: ` (${what}${again})` }];
}

/** The whole statement as one sentence. */
export function statementWords(stmt: Json | undefined): Words {
  const once = isObject(stmt) && stmt.once === true ? [{ t: " (only once per conversation)" }] : [];
  const ask = readAsk(stmt);
  if (ask) return [...askWords(ask), ...once];
  const handler = readHandler(stmt);
  if (handler) {
    return [{ t: "whenever the user says another " }, { t: handler.variable, k: "n" }, { t: ` (${handler.values.join(", ")}), even during a later question: remember it and start over from the top` }];
  }
  // The fork an Ask block's "at any time" makes around the conversation.
  if (isObject(stmt) && Array.isArray(stmt["@fork"]) && !("scheme" in stmt) && stmt["@fork"].length > 1) {
    const branches = stmt["@fork"];
    const last = branches[branches.length - 1];
    if (isObject(last) && !("if" in last) && branches.slice(0, -1).every((b) => readHandler(b) !== null)) {
      return [...guardWords(stmt), { t: "the conversation below, listening all along for changed answers (first)" }, ...once];
    }
  }
  return [...guardWords(stmt), ...effectWords(stmt), ...once];
}
