import type { Json } from "../api/types";
import { isObject } from "../dmpl/statements";
import { templateOf } from "../dmpl/template";
import { TemplateField } from "./plainFields";

/**
 * An act payload as synthesis writes it: `{"intent": …, "text": …}`, each plain text or a
 * template filled from what the user named (“Your {flavor} cake is ready!”).
 */
export function isReply(payload: Json | undefined): boolean {
  if (!isObject(payload)) return false;
  const keys = Object.keys(payload);
  return keys.length === 2 && templateOf(payload["`intent`"]) !== null && templateOf(payload["`text`"]) !== null;
}

/** The words a learned act says, and the action label (its intent) that the scores compare. */
export function ReplyFields({ payload, onChange, known }: { payload: Json; onChange: (v: Json) => void; known: string[] }) {
  if (!isObject(payload)) return null;
  const text = payload["`text`"];
  const intent = payload["`intent`"];
  return (
    <>
      <TemplateField label="Say (the words)" value={text} known={known}
        hint="Put a variable in braces to say what the user chose: {flavor}."
        onChange={(v) => onChange({ "`intent`": intent, "`text`": v })} />
      <TemplateField label="Action (the intent the scores compare)" value={intent} known={known}
        hint="The label the scores compare with the transcripts; braces fill in a variable too."
        onChange={(v) => onChange({ "`intent`": v, "`text`": text })} />
    </>
  );
}
