/** The document a new policy starts from: a greeting, a question and two answers. */
import type { Json } from "../api/types";

export function starterDocument(name: string): Json {
  return {
    dmpl: "1.0",
    name,
    intents: { yes: ["yes", "sure", "yes please"], no: ["no", "nope", "not now"] },
    main: {
      "@do": [
        { "@act": "`Hello! Are you ready to start?`", note: "The greeting." },
        {
          await: ["input"],
          "@fork": [
            { if: ["input", "`yes`"], "@act": "`Great, let's begin.`" },
            { if: ["input", "`no`"], "@act": "`No problem, take your time.`" },
          ],
        },
      ],
    },
  };
}

export function downloadJson(filename: string, value: Json): void {
  downloadText(filename, JSON.stringify(value, null, 2) + "\n", "application/json");
}

export function downloadText(filename: string, text: string, type = "text/plain"): void {
  const blob = new Blob([text], { type });
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
