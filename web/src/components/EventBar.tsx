import { useId, useState, type FormEvent } from "react";

interface Props {
  /** The backend events the policy listens for (one button each). */
  events: string[];
  disabled: boolean;
  onSend: (event: string) => void;
}

/** Send what the backend reports (STAR's query_success, …) into the conversation. */
export function EventBar({ events, disabled, onSend }: Props) {
  const [free, setFree] = useState("");
  const id = useId();
  const submit = (e: FormEvent) => {
    e.preventDefault();
    const name = free.trim();
    if (!name) return;
    setFree("");
    onSend(name);
  };
  return (
    <form className="row small event-bar" onSubmit={submit} aria-label="Send a backend event" style={{ marginTop: "0.4rem", flexWrap: "wrap" }}>
      <span className="muted" title="What a backend (a database, an API) reports to the bot">The backend reports:</span>
      {events.map((ev) => (
        <button key={ev} type="button" disabled={disabled} onClick={() => onSend(ev)} aria-label={`The backend reports ${ev}`}>{ev}</button>
      ))}
      <label htmlFor={id} className="sr-only">Another backend event</label>
      <input id={id} placeholder="another event…" value={free} onChange={(e) => setFree(e.target.value)} disabled={disabled} style={{ width: 140 }} />
      <button type="submit" disabled={disabled || !free.trim()}>Send event</button>
    </form>
  );
}
