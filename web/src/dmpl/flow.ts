/** What the outline says about the conversation as a whole, in the writer's terms (issue 9 §6). */
import type { Json } from "../api/types";
import { isAsk, readHandler } from "./ask";
import { effectOf, isObject, isPolicyDocument } from "./statements";

export interface FlowNote {
  text: string;
  warn: boolean;
}

function hasPop(s: Json | undefined, depth = 0): boolean {
  if (!isObject(s) || depth > 200) return false;
  if ("@pop" in s) return true;
  const e = effectOf(s);
  if ((e === "@do" || e === "@fork") && Array.isArray(s[e])) return (s[e] as Json[]).some((c) => hasPop(c, depth + 1));
  return false;
}

/** The sequence that is "the conversation": main, or the last plain branch of a root choice. */
function conversation(main: Json | undefined): Json[] | null {
  if (!isObject(main)) return null;
  if (Array.isArray(main["@do"])) return main["@do"];
  if (Array.isArray(main["@fork"])) {
    const last = main["@fork"][main["@fork"].length - 1];
    if (isObject(last) && !("if" in last) && Array.isArray(last["@do"])) return last["@do"];
  }
  return null;
}

/** Where the conversation starts over or ends: the line under main's last step. */
export function endOfConversation(doc: Json): FlowNote {
  const main = isPolicyDocument(doc) ? doc.main : doc;
  const steps = conversation(main);
  const last = steps && steps.length > 0 ? steps[steps.length - 1] : undefined;
  const handlers = isObject(main) && Array.isArray(main["@fork"]) && main["@fork"].some((b) => readHandler(b) !== null);
  const asks = steps?.some((s) => isAsk(s)) ?? false;
  const skipped = " Steps marked “only once” are skipped then" + (asks ? ", and questions whose answer is known are not asked again." : ".");
  if (isObject(last) && "@pop" in last && !("if" in last) && !("await" in last)) {
    return { text: "The conversation ends after the last step." + (handlers ? " When the user changes an answer, it starts over from the top." + skipped : ""), warn: false };
  }
  if (!hasPop(main)) {
    return { text: "After the last step the conversation starts over from the top, and it never ends: add a “Finish / return a value” step where it should end." + skipped, warn: true };
  }
  return { text: "After the last step the conversation starts over from the top (it ends only at a “finish” step)." + skipped, warn: false };
}
