/**
 * The widget's styles, inside its shadow root (so the page's CSS cannot break it, nor it the
 * page's). Themable from the page with custom properties, which do cross the shadow boundary:
 *
 *   dmpl-chat { --dmpl-chat-accent: #8a2be2; --dmpl-chat-font: Georgia, serif; }
 */
export const STYLE = `
:host {
  --_accent: var(--dmpl-chat-accent, #2f6f4f);
  --_on-accent: var(--dmpl-chat-on-accent, #ffffff);
  --_bg: var(--dmpl-chat-background, #ffffff);
  --_text: var(--dmpl-chat-text, #1f2328);
  --_bot: var(--dmpl-chat-bot-bubble, #eef1f4);
  --_radius: var(--dmpl-chat-radius, 14px);
  position: fixed;
  right: var(--dmpl-chat-offset, 20px);
  bottom: var(--dmpl-chat-offset, 20px);
  z-index: var(--dmpl-chat-z-index, 2147483000);
  font: 15px/1.4 var(--dmpl-chat-font, system-ui, -apple-system, "Segoe UI", sans-serif);
  color: var(--_text);
}
* { box-sizing: border-box; }
.sr-only {
  position: absolute; width: 1px; height: 1px; padding: 0; margin: -1px;
  overflow: hidden; clip: rect(0 0 0 0); white-space: nowrap; border: 0;
}
button { font: inherit; cursor: pointer; }
:focus-visible { outline: 3px solid var(--_accent); outline-offset: 2px; }
.launcher {
  width: 56px; height: 56px; border-radius: 50%; border: none;
  background: var(--_accent); color: var(--_on-accent);
  display: grid; place-items: center; box-shadow: 0 4px 14px rgba(0, 0, 0, 0.25);
  margin-left: auto;
}
.launcher svg { width: 28px; height: 28px; }
.panel {
  position: absolute; right: 0; bottom: 72px;
  width: min(370px, calc(100vw - 40px)); height: min(540px, calc(100vh - 120px));
  display: flex; flex-direction: column; overflow: hidden;
  background: var(--_bg); border-radius: var(--_radius);
  box-shadow: 0 10px 34px rgba(0, 0, 0, 0.28);
}
.panel[hidden] { display: none; }
header {
  display: flex; align-items: center; gap: 8px; padding: 10px 12px;
  background: var(--_accent); color: var(--_on-accent);
}
header h2 { font-size: 1em; margin: 0; flex: 1; }
header button {
  background: transparent; color: inherit; border: 1px solid currentColor;
  border-radius: 8px; padding: 2px 8px; font-size: 0.85em;
}
.log { list-style: none; margin: 0; padding: 12px; flex: 1; overflow-y: auto; }
.log li { display: flex; margin: 6px 0; }
.log li.user { justify-content: flex-end; }
.bubble { max-width: 82%; padding: 8px 12px; border-radius: var(--_radius); white-space: pre-wrap; overflow-wrap: anywhere; }
.bot .bubble { background: var(--_bot); border-bottom-left-radius: 4px; }
.user .bubble { background: var(--_accent); color: var(--_on-accent); border-bottom-right-radius: 4px; }
.log li.note { justify-content: center; font-size: 0.85em; opacity: 0.8; }
.log li.note.error { color: #b42318; opacity: 1; }
.typing { padding: 0 12px 6px; min-height: 1.6em; }
.typing .dots { display: inline-flex; gap: 4px; padding: 8px 12px; border-radius: var(--_radius); background: var(--_bot); }
.typing .dots span { width: 6px; height: 6px; border-radius: 50%; background: currentColor; opacity: 0.4; animation: blink 1.2s infinite; }
.typing .dots span:nth-child(2) { animation-delay: 0.2s; }
.typing .dots span:nth-child(3) { animation-delay: 0.4s; }
@keyframes blink { 50% { opacity: 1; } }
@media (prefers-reduced-motion: reduce) { .typing .dots span { animation: none; opacity: 0.7; } }
.status { padding: 0 12px; font-size: 0.85em; }
.status:empty { display: none; }
form { display: flex; gap: 8px; padding: 10px 12px; border-top: 1px solid rgba(0, 0, 0, 0.1); }
input {
  flex: 1; min-width: 0; font: inherit; color: inherit; background: var(--_bg);
  border: 1px solid rgba(0, 0, 0, 0.25); border-radius: 10px; padding: 8px 10px;
}
form button { border: none; border-radius: 10px; padding: 8px 14px; background: var(--_accent); color: var(--_on-accent); }
form button:disabled, input:disabled { opacity: 0.55; cursor: not-allowed; }
`;
