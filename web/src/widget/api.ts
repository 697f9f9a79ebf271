/** The few calls the widget makes: the service's sessions API, with no token (public policies). */
import type { LogEntry } from "./conversation";

export class HttpError extends Error {
  constructor(readonly status: number, message: string) {
    super(message);
  }
}

export interface Started {
  id: string;
  status: string;
}

export interface Page {
  events: LogEntry[];
  last_event: number;
  status: string;
}

export interface Turn {
  status: string;
  events: LogEntry[];
}

export class SessionsApi {
  constructor(readonly server: string) {}

  start(policy: string): Promise<Started> {
    return this.call("POST", "/api/sessions", { policy, ack: true });
  }

  events(id: string, after: number): Promise<Page> {
    return this.call("GET", `/api/sessions/${encodeURIComponent(id)}/events?after=${after}&limit=10000`);
  }

  input(id: string, text: string): Promise<Turn> {
    return this.call("POST", `/api/sessions/${encodeURIComponent(id)}/input`, { text });
  }

  ack(id: string, seq: number): Promise<unknown> {
    return this.call("POST", `/api/sessions/${encodeURIComponent(id)}/ack`, { seq });
  }

  streamUrl(id: string, after: number): string {
    return `${this.server}/api/sessions/${encodeURIComponent(id)}/stream?after=${after}`;
  }

  private async call<T>(method: string, route: string, body?: unknown): Promise<T> {
    const r = await fetch(this.server + route, {
      method,
      headers: body === undefined ? undefined : { "Content-Type": "application/json" },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await r.text();
    if (!r.ok) {
      let message = `the chat service answered ${r.status}`;
      try {
        const first = JSON.parse(text)?.errors?.[0]?.message;
        if (typeof first === "string") message = first;
      } catch {
        // not JSON: keep the status line
      }
      throw new HttpError(r.status, message);
    }
    return (text ? JSON.parse(text) : null) as T;
  }
}
