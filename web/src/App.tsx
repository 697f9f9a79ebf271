import { lazy, Suspense, useMemo, useState, type FormEvent } from "react";
import { ApiClient } from "./api/client";
import { ApiContext } from "./api/context";
import { PolicyList } from "./components/PolicyList";
import { Editor } from "./components/Editor";
import { storedAuthor } from "./state/author";
import { storeToken, takeToken, useRoute } from "./state/route";

const Learn = lazy(() => import("./components/Learn"));

function SignIn({ onToken, failed }: { onToken: (t: string) => void; failed: boolean }) {
  const [value, setValue] = useState("");
  const submit = (e: FormEvent) => {
    e.preventDefault();
    if (value.trim()) onToken(value.trim());
  };
  return (
    <main className="page" style={{ maxWidth: 520 }}>
      <form className="card" onSubmit={submit} aria-labelledby="signin-title">
        <h1 id="signin-title">Sign in to DMPL Studio</h1>
        <p className="muted">Paste the access token the server printed when it started (or the value of DMPL_API_TOKEN).</p>
        {failed && <div className="banner error" role="alert">The server did not accept that token.</div>}
        <div className="field">
          <label htmlFor="token">Access token</label>
          <input id="token" type="password" autoComplete="current-password" value={value} onChange={(e) => setValue(e.target.value)} />
        </div>
        <button className="primary" type="submit">Sign in</button>
      </form>
    </main>
  );
}

export function App() {
  const route = useRoute();
  const [token, setToken] = useState<string | null>(() => takeToken());
  const [rejected, setRejected] = useState(false);
  const api = useMemo(() => new ApiClient({ token, author: storedAuthor() }), [token]);
  const onAuthError = () => {
    storeToken(null);
    setToken(null);
    setRejected(true);
  };
  const nav = (
    <header className="topbar">
      <a className="brand" href="#/">DMPL Studio</a>
      <nav aria-label="Main">
        <a href="#/" aria-current={route.page !== "learn" ? "page" : undefined}>Policies</a>
        <a href="#/learn" aria-current={route.page === "learn" ? "page" : undefined}>Learn from transcripts</a>
      </nav>
      <span className="grow" />
      {token && (
        <button className="link" onClick={() => { storeToken(null); setToken(null); }}>Sign out</button>
      )}
    </header>
  );
  if (!token) {
    return (
      <>
        {nav}
        <SignIn failed={rejected} onToken={(t) => { storeToken(t); setToken(t); setRejected(false); }} />
      </>
    );
  }
  return (
    <ApiContext.Provider value={api}>
      {nav}
      {route.page === "policies" && <PolicyList onAuthError={onAuthError} />}
      {route.page === "editor" && <Editor key={route.id} policyId={route.id} onAuthError={onAuthError} />}
      {route.page === "learn" && (
        <Suspense fallback={<p className="page">Loading…</p>}>
          <Learn />
        </Suspense>
      )}
    </ApiContext.Provider>
  );
}
