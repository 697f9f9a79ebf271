import type { Json } from "../api/types";
import { eventsOf } from "../dmpl/events";

/** The backend results the policy listens for: labels it tests that no intent gives. */
export function EventsList({ doc }: { doc: Json }) {
  const events = eventsOf(doc);
  if (events.length === 0) return null;
  return (
    <section aria-labelledby="events-title" style={{ marginBottom: "1.6rem" }}>
      <h2 id="events-title">Backend events</h2>
      <p className="muted small">What a backend (a database, an API) reports to the bot. The bot listens for these; the user never says them, so they have no example words. Send them from the chat with “The backend reports”.</p>
      <ul data-testid="events">{events.map((e) => <li key={e}>when the backend reports <strong>{e}</strong></li>)}</ul>
    </section>
  );
}
