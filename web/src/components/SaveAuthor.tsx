import { useEffect, useId, useState } from "react";
import { useApi } from "../api/context";
import { rememberAuthor } from "../state/author";

/**
 * In the save dialog: who the new version is by. A token with a display name says it; otherwise
 * the writer gives a name once (kept in this browser, sent with every save), and may change it.
 */
export function SaveAuthor() {
  const api = useApi();
  const id = useId();
  const [tokenName, setTokenName] = useState<string | null>(null);
  const [editing, setEditing] = useState(api.author === null);
  const [name, setName] = useState(api.author ?? "");

  useEffect(() => {
    let live = true;
    api.whoami().then((w) => live && setTokenName(w.name), () => undefined);
    return () => {
      live = false;
    };
  }, [api]);

  if (tokenName) return <p className="small muted" data-testid="save-author">Saved as <strong>{tokenName}</strong> (the name your access token carries).</p>;
  if (!editing && api.author) {
    return (
      <p className="small muted" data-testid="save-author">
        Saved as <strong>{api.author}</strong>. <button type="button" className="link" onClick={() => setEditing(true)}>Not you?</button>
      </p>
    );
  }
  return (
    <div className="field">
      <label htmlFor={id}>Your name (the history shows it with each version; asked once)</label>
      <input id={id} value={name} maxLength={200} autoComplete="name" onChange={(e) => {
        setName(e.target.value);
        api.author = rememberAuthor(e.target.value);
      }} />
    </div>
  );
}
