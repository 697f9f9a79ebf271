/** The writer's name, asked once and kept in this browser: saves send it, and history shows it. */
const KEY = "dmpl-studio.author";

export function storedAuthor(storage: Storage = localStorage): string | null {
  const name = storage.getItem(KEY)?.trim();
  return name ? name : null;
}

/** Remember `name` (trimmed, at most 200 characters, the server's limit); empty forgets it. */
export function rememberAuthor(name: string, storage: Storage = localStorage): string | null {
  const clean = name.trim().slice(0, 200);
  if (clean) storage.setItem(KEY, clean);
  else storage.removeItem(KEY);
  return clean || null;
}
