/** Hash routes: #/ (policies), #/policies/ID, #/learn. The token may arrive once as #token=... */
import { useEffect, useState } from "react";

export type Route = { page: "policies" } | { page: "editor"; id: string } | { page: "learn" };

export function parseRoute(hash: string): Route {
  const path = hash.replace(/^#/, "");
  const m = /^\/policies\/([^/?]+)/.exec(path);
  if (m) return { page: "editor", id: decodeURIComponent(m[1]) };
  if (path.startsWith("/learn")) return { page: "learn" };
  return { page: "policies" };
}

export function useRoute(): Route {
  const [route, setRoute] = useState(() => parseRoute(window.location.hash));
  useEffect(() => {
    const onHash = () => setRoute(parseRoute(window.location.hash));
    window.addEventListener("hashchange", onHash);
    return () => window.removeEventListener("hashchange", onHash);
  }, []);
  return route;
}

export function go(hash: string): void {
  window.location.hash = hash;
}

const TOKEN_KEY = "dmpl-studio.token";

/** The saved token; a `#token=...` in the address replaces it and is removed from the address. */
export function takeToken(): string | null {
  const m = /(?:^#|&)token=([^&]+)/.exec(window.location.hash);
  if (m) {
    const token = decodeURIComponent(m[1]);
    localStorage.setItem(TOKEN_KEY, token);
    window.history.replaceState(null, "", window.location.pathname + window.location.search + "#/");
    return token;
  }
  return localStorage.getItem(TOKEN_KEY);
}

export function storeToken(token: string | null): void {
  if (token) localStorage.setItem(TOKEN_KEY, token);
  else localStorage.removeItem(TOKEN_KEY);
}
