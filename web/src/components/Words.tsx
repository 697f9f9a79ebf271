import type { Words as W } from "../dmpl/words";

/** A plain-words sentence with quotations, names and code styled apart. */
export function Words({ words }: { words: W }) {
  return (
    <>
      {words.map((s, i) =>
        s.k ? <span key={i} className={`w-${s.k}`}>{s.t}</span> : <span key={i}>{s.t}</span>,
      )}
    </>
  );
}
