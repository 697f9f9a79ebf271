/**
 * widget.js: add a DMPL chat to any web page with one tag.
 *
 *   <script src="https://chat.example.com/widget.js" data-policy="Cake vendor" async></script>
 *
 * data-policy (required): a `public` policy's name or id. data-server: the service's address
 * (default: where widget.js came from). data-title: the chat's heading. data-pace: ms between
 * the bot's lines (default 700). data-open="true": open on load. The page may instead place
 * `<dmpl-chat policy="…" server="…" heading="…">` itself, after loading the script.
 */
import { ChatElement } from "./element";

if (!customElements.get("dmpl-chat")) customElements.define("dmpl-chat", ChatElement);

const script = document.currentScript as HTMLScriptElement | null;
if (script?.dataset.policy) {
  const el = document.createElement("dmpl-chat");
  const server = script.dataset.server ?? new URL(".", script.src).href;
  el.setAttribute("server", server);
  el.setAttribute("policy", script.dataset.policy);
  if (script.dataset.title) el.setAttribute("heading", script.dataset.title);
  if (script.dataset.pace) el.setAttribute("pace", script.dataset.pace);
  if (script.dataset.open) el.setAttribute("open", script.dataset.open);
  const mount = () => document.body.append(el);
  if (document.body) mount();
  else document.addEventListener("DOMContentLoaded", mount, { once: true });
}
