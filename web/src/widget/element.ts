/**
 * `<dmpl-chat policy="…" server="…" heading="…">`: a chat bubble in the page's corner, in a
 * shadow root, talking to a `public` policy of a DMPL service over its sessions API.
 *
 * - Acts are shown one by one at a reading pace (a typing indicator meanwhile), each
 *   acknowledged once shown; a message sent while some are still waiting cuts them off
 *   (the session runs in ack mode, so the service cancels what was not acknowledged).
 * - The session id is kept in localStorage (per service and policy): a reload, or another
 *   page of the site, carries on the same conversation, rebuilt from the session's log.
 * - The log streams over server-sent events; a dropped stream is caught up from `/events`
 *   and reopened after the last entry seen, with a growing delay between attempts.
 */
import { HttpError, SessionsApi } from "./api";
import { Conversation, type Line, type LogEntry } from "./conversation";
import { STYLE } from "./style";

const ICON = `<svg viewBox="0 0 24 24" aria-hidden="true" focusable="false"><path fill="currentColor" d="M4 4h16a2 2 0 0 1 2 2v10a2 2 0 0 1-2 2H9l-5 4v-4a2 2 0 0 1-2-2V6a2 2 0 0 1 2-2z"/></svg>`;

function storage(kind: "local" | "session"): Storage | null {
  try {
    return kind === "local" ? window.localStorage : window.sessionStorage;
  } catch {
    return null; // storage blocked: the conversation lasts as long as the page
  }
}

let counter = 0;

export class ChatElement extends HTMLElement {
  private api!: SessionsApi;
  private conv = new Conversation();
  private sessionId: string | null = null;
  private stream: EventSource | null = null;
  private retryMs = 500;
  private retryTimer: number | undefined;
  private paceTimer: number | undefined;
  private turnsInFlight = 0;
  private chain: Promise<unknown> = Promise.resolve();
  private rendered = 0;
  private started: Promise<void> | null = null;
  private els!: {
    launcher: HTMLButtonElement;
    panel: HTMLElement;
    log: HTMLOListElement;
    typing: HTMLElement;
    status: HTMLElement;
    form: HTMLFormElement;
    input: HTMLInputElement;
    send: HTMLButtonElement;
    restart: HTMLButtonElement;
  };

  private get policy(): string {
    return this.getAttribute("policy") ?? "";
  }

  private get heading(): string {
    return this.getAttribute("heading") || "Chat";
  }

  private get pace(): number {
    const n = Number(this.getAttribute("pace"));
    return Number.isFinite(n) && n >= 0 && this.hasAttribute("pace") ? n : 700;
  }

  private get key(): string {
    return `dmpl-chat:${this.api.server}:${this.policy}`;
  }

  connectedCallback(): void {
    if (this.shadowRoot) return;
    const server = (this.getAttribute("server") ?? "").replace(/\/+$/, "");
    this.api = new SessionsApi(server);
    if (!this.policy) {
      console.error("dmpl-chat: name the policy (data-policy on the script tag, or policy= here)");
      return;
    }
    this.build();
    if (storage("session")?.getItem(`${this.key}:open`) === "1" || this.getAttribute("open") === "true") {
      this.setOpen(true, false);
    }
  }

  disconnectedCallback(): void {
    this.stream?.close();
    window.clearTimeout(this.retryTimer);
    window.clearTimeout(this.paceTimer);
  }

  private build(): void {
    const root = this.attachShadow({ mode: "open" });
    const id = `dmpl-chat-${++counter}`;
    root.innerHTML = `<style>${STYLE}</style>
<section class="panel" id="${id}-panel" role="dialog" aria-labelledby="${id}-title" hidden>
  <header><h2 id="${id}-title"></h2>
    <button type="button" class="restart">Start over</button>
    <button type="button" class="close" aria-label="Close chat">✕</button>
  </header>
  <ol class="log" role="log" aria-live="polite" aria-labelledby="${id}-title"></ol>
  <div class="typing" role="status"></div>
  <div class="status" role="status"></div>
  <form><label class="sr-only" for="${id}-input">Message</label>
    <input id="${id}-input" autocomplete="off" maxlength="2000" placeholder="Type a message…">
    <button type="submit">Send</button></form>
</section>
<button type="button" class="launcher" aria-expanded="false" aria-controls="${id}-panel">${ICON}</button>`;
    const q = <T extends Element>(sel: string) => root.querySelector(sel) as T;
    this.els = {
      launcher: q(".launcher"), panel: q(".panel"), log: q(".log"), typing: q(".typing"),
      status: q(".status"), form: q("form"), input: q("input"), send: q("form button"),
      restart: q(".restart"),
    };
    q<HTMLElement>("h2").textContent = this.heading;
    this.els.launcher.setAttribute("aria-label", `Open chat: ${this.heading}`);
    this.els.launcher.addEventListener("click", () => this.setOpen(this.els.panel.hidden, true));
    q<HTMLButtonElement>(".close").addEventListener("click", () => this.setOpen(false, true));
    this.els.restart.addEventListener("click", () => void this.restart());
    this.els.panel.addEventListener("keydown", (e) => {
      if (e.key === "Escape") {
        e.preventDefault();
        this.setOpen(false, true);
      }
    });
    this.els.form.addEventListener("submit", (e) => {
      e.preventDefault();
      void this.send();
    });
  }

  private setOpen(open: boolean, moveFocus: boolean): void {
    this.els.panel.hidden = !open;
    this.els.launcher.setAttribute("aria-expanded", String(open));
    this.els.launcher.setAttribute("aria-label", `${open ? "Close" : "Open"} chat: ${this.heading}`);
    const remember = storage("session");
    if (open) remember?.setItem(`${this.key}:open`, "1");
    else remember?.removeItem(`${this.key}:open`);
    if (open) {
      this.started ??= this.begin();
      if (moveFocus) {
        this.els.input.focus();
        // The field is enabled once the session is there.
        void this.started.then(() => !this.els.panel.hidden && this.els.input.focus());
      }
    } else if (moveFocus) {
      this.els.launcher.focus();
    }
  }

  /** Resume the stored session (rebuilt from its log), or start one. */
  private async begin(): Promise<void> {
    const stored = storage("local")?.getItem(this.key) ?? null;
    try {
      if (stored && (await this.resume(stored))) return;
      await this.startNew();
    } catch (e) {
      this.started = null;
      this.note(`The chat is unavailable: ${e instanceof Error ? e.message : String(e)}`, "error");
    }
  }

  private async resume(id: string): Promise<boolean> {
    try {
      this.sessionId = id;
      await this.catchUp();
      return true;
    } catch (e) {
      if (e instanceof HttpError && (e.status === 404 || e.status === 401)) {
        storage("local")?.removeItem(this.key); // deleted, or the policy is no longer public
        this.sessionId = null;
        return false;
      }
      throw e;
    }
  }

  private async startNew(): Promise<void> {
    const s = await this.api.start(this.policy);
    this.sessionId = s.id;
    storage("local")?.setItem(this.key, s.id);
    await this.catchUp();
  }

  private async restart(): Promise<void> {
    this.stream?.close();
    this.stream = null;
    window.clearTimeout(this.retryTimer);
    storage("local")?.removeItem(this.key);
    this.conv = new Conversation();
    this.sessionId = null;
    this.rendered = 0;
    this.els.log.replaceChildren();
    this.turnsInFlight = 0;
    this.started = this.begin();
    await this.started;
    this.els.input.focus();
  }

  /** Read the log after the last entry applied, then follow the stream from there. */
  private async catchUp(): Promise<void> {
    const id = this.sessionId;
    if (!id) return;
    let page;
    do {
      page = await this.api.events(id, this.conv.lastId);
      for (const e of page.events) this.conv.apply(e);
    } while (page.events.length > 0 && this.conv.lastId < page.last_event);
    this.render();
    if (!this.conv.ended) this.follow(id);
  }

  private follow(id: string): void {
    this.stream?.close();
    const es = new EventSource(this.api.streamUrl(id, this.conv.lastId));
    this.stream = es;
    es.onopen = () => {
      this.retryMs = 500;
      this.setStatus("");
    };
    es.onmessage = (m: MessageEvent<string>) => {
      if (this.stream !== es) return;
      if (this.conv.apply(JSON.parse(m.data) as LogEntry)) this.render();
      if (this.conv.ended) es.close();
    };
    es.addEventListener("closed", () => {
      es.close();
      this.stream = null;
      this.note("This conversation was closed.", "info");
      storage("local")?.removeItem(this.key);
    });
    es.onerror = () => {
      // EventSource would retry with the URL's stale `after`; reconnecting ourselves catches
      // up from the log first and backs off while the service is away.
      if (this.stream !== es) return;
      es.close();
      this.stream = null;
      this.setStatus("Reconnecting…");
      window.clearTimeout(this.retryTimer);
      this.retryTimer = window.setTimeout(() => void this.reconnect(id), this.retryMs);
      this.retryMs = Math.min(this.retryMs * 2, 8000);
    };
  }

  private async reconnect(id: string): Promise<void> {
    if (this.sessionId !== id) return;
    try {
      await this.catchUp();
    } catch (e) {
      if (e instanceof HttpError && (e.status === 404 || e.status === 401)) {
        this.setStatus("");
        this.note("This conversation is no longer available. Start over to chat again.", "info");
        storage("local")?.removeItem(this.key);
        return;
      }
      this.retryTimer = window.setTimeout(() => void this.reconnect(id), this.retryMs);
      this.retryMs = Math.min(this.retryMs * 2, 8000);
    }
  }

  private async send(): Promise<void> {
    const text = this.els.input.value.trim();
    const id = this.sessionId;
    if (!text || !id || this.conv.ended) return;
    this.els.input.value = "";
    this.conv.say(text);
    this.turnsInFlight += 1;
    this.render();
    // After any acknowledgement already queued: what was shown stays said, the rest is cut.
    const turn = this.serial(() => this.api.input(id, text));
    try {
      const r = await turn;
      if (this.sessionId !== id) return;
      this.conv.applyTurn(r.events);
    } catch (e) {
      if (this.sessionId !== id) return;
      if (e instanceof HttpError && e.status === 409) {
        if (!this.conv.ended) this.conv.apply({ type: "end" });
      } else {
        this.note(`Your message was not delivered: ${e instanceof Error ? e.message : String(e)}`, "error");
      }
    } finally {
      if (this.sessionId === id) {
        this.turnsInFlight -= 1;
        this.render();
      }
    }
  }

  /** Calls of one session go out in order (acknowledgements before the next input). */
  private serial<T>(fn: () => Promise<T>): Promise<T> {
    const next = this.chain.then(fn, fn);
    this.chain = next.catch(() => undefined);
    return next;
  }

  /** Reveal the next waiting act after the pace, unless a message of the visitor is on its way. */
  private schedule(): void {
    if (this.paceTimer !== undefined || this.turnsInFlight > 0 || this.conv.queue.length === 0) return;
    this.paceTimer = window.setTimeout(() => {
      this.paceTimer = undefined;
      const id = this.sessionId;
      if (this.turnsInFlight > 0 || !id) return this.render();
      const seq = this.conv.reveal();
      if (seq !== null) void this.serial(() => this.api.ack(id, seq)).catch(() => undefined);
      this.render();
    }, this.pace);
  }

  private note(text: string, tone: "info" | "error"): void {
    this.conv.lines.push({ kind: "note", text, tone });
    this.render();
  }

  private setStatus(text: string): void {
    this.els.status.textContent = text;
  }

  private render(): void {
    const { log, typing, input, send } = this.els;
    for (; this.rendered < this.conv.lines.length; this.rendered++) {
      log.append(this.line(this.conv.lines[this.rendered]));
    }
    log.scrollTop = log.scrollHeight;
    const busy = this.turnsInFlight > 0 || this.conv.queue.length > 0;
    if (busy !== (typing.childElementCount > 0)) {
      typing.replaceChildren();
      if (busy) {
        const dots = document.createElement("span");
        dots.className = "dots";
        dots.setAttribute("aria-hidden", "true");
        dots.append(document.createElement("span"), document.createElement("span"), document.createElement("span"));
        const words = document.createElement("span");
        words.className = "sr-only";
        words.textContent = `${this.heading} is typing…`;
        typing.append(dots, words);
      }
    }
    const closed = this.conv.ended || this.sessionId === null;
    // A disabled field drops the focus: a keyboard user lands on "Start over" instead.
    if (closed && this.conv.ended && this.shadowRoot?.activeElement === input) this.els.restart.focus();
    input.disabled = send.disabled = closed;
    input.placeholder = this.conv.ended ? "The conversation has ended" : "Type a message…";
    this.schedule();
  }

  private line(line: Line): HTMLLIElement {
    const li = document.createElement("li");
    li.className = line.kind === "note" ? `note ${line.tone}` : line.kind;
    if (line.kind === "bot") li.dataset.seq = String(line.seq);
    const who = document.createElement("span");
    who.className = "sr-only";
    who.textContent = line.kind === "user" ? "You: " : line.kind === "bot" ? `${this.heading}: ` : "";
    const bubble = document.createElement("span");
    bubble.className = "bubble";
    bubble.textContent = line.text;
    if (line.kind === "note") li.append(bubble);
    else li.append(who, bubble);
    return li;
  }
}
