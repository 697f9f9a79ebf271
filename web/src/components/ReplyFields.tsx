import type { Json } from "../api/types";
import { isObject } from "../dmpl/statements";
import { isLiteral, literalText, toLiteral } from "../dmpl/words";
import { TextField } from "./fields";

/** An act payload as synthesis writes it: `{"intent": "…", "text": "…"}`, both plain text. */
export function isReply(payload: Json | undefined): boolean {
  if (!isObject(payload)) return false;
  const keys = Object.keys(payload);
  return keys.length === 2 && isLiteral(payload["`intent`"]) && isLiteral(payload["`text`"]);
}

/** The words a learned act says, and the action label (its intent) that the scores compare. */
export function ReplyFields({ payload, onChange }: { payload: Json; onChange: (v: Json) => void }) {
  if (!isObject(payload)) return null;
  const text = literalText(payload["`text`"] as string);
  const intent = literalText(payload["`intent`"] as string);
  return (
    <>
      <TextField label="Say (the words)" value={text} onChange={(v) => onChange({ "`intent`": toLiteral(intent), "`text`": toLiteral(v) })} />
      <TextField label="Action (the intent the scores compare)" value={intent} onChange={(v) => onChange({ "`intent`": toLiteral(v), "`text`": toLiteral(text) })} />
    </>
  );
}
