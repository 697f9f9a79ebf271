// Studio performance in a real Chromium against a real server: first load, a 1 MB policy, bundle size.
// Run: node bench/perf.mjs   (after npm run build). Prints figures; asserts nothing.
import { readdirSync, statSync, readFileSync } from "node:fs";
import path from "node:path";
import { gzipSync } from "node:zlib";
import { openStudio, startServer, webDir } from "../e2e/helpers.mjs";

function bigPolicy(targetBytes) {
  const steps = [];
  let i = 0;
  const doc = { dmpl: "1.0", name: "Big", intents: { yes: ["yes"], no: ["no"] }, main: { "@do": steps } };
  let size = JSON.stringify(doc).length;
  while (size < targetBytes) {
    const step = {
      await: ["input"],
      note: `question ${i}`,
      "@fork": [
        { if: ["input", "`yes`"], "@do": [{ "@act": `\`Answer ${i}: yes, that is right.\`` }, { "@set": `\`seen_${i}\``, val: true }] },
        { if: ["input", "`no`"], "@act": `\`Answer ${i}: no problem.\`` },
      ],
    };
    const s = JSON.stringify(step).length + 1;
    if (size + s > targetBytes) break;
    steps.push(step);
    size += s;
    i++;
  }
  steps.unshift({ "@act": "`Start`" });
  return doc;
}

/** Long main-thread tasks (over 50 ms) and input-to-paint latency (Event Timing) during `action`. */
async function longTasks(page, action) {
  await page.evaluate(() => {
    window.__long = [];
    window.__events = [];
    window.__obs = new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__long.push(e.duration); });
    window.__obs.observe({ type: "longtask", buffered: false });
    window.__eobs = new PerformanceObserver((l) => { for (const e of l.getEntries()) if (e.name === "keydown" || e.name === "keypress" || e.name === "input" || e.name === "keyup") window.__events.push(e.duration); });
    window.__eobs.observe({ type: "event", durationThreshold: 16, buffered: false });
  });
  const t0 = Date.now();
  await action();
  const wall = Date.now() - t0;
  await page.waitForTimeout(1500); // let debounced validation and re-rendering finish
  const { long, events } = await page.evaluate(() => {
    window.__obs.disconnect();
    window.__eobs.disconnect();
    return { long: window.__long, events: window.__events };
  });
  return {
    wall, count: long.length, max: long.length ? Math.max(...long) : 0, total: long.reduce((a, b) => a + b, 0),
    slowestInput: events.length ? Math.max(...events) : 0,
  };
}

const server = await startServer();
const studio = await openStudio(server);
const page = studio.page;
try {
  // First load of the studio (policy list), cold profile, loopback.
  const loads = [];
  for (let k = 0; k < 5; k++) {
    await page.goto(server.url + "/?r=" + k + "#/");
    await page.getByRole("heading", { name: "Policies", exact: true }).waitFor();
    const nav = await page.evaluate(() => JSON.parse(JSON.stringify(performance.getEntriesByType("navigation")[0])));
    const painted = await page.evaluate(() => performance.now());
    loads.push({ dcl: nav.domContentLoadedEventEnd, load: nav.loadEventEnd, ready: painted });
  }
  const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  console.log(`first load (median of 5): DOMContentLoaded ${med(loads.map((l) => l.dcl)).toFixed(0)} ms, load ${med(loads.map((l) => l.load)).toFixed(0)} ms, list visible ${med(loads.map((l) => l.ready)).toFixed(0)} ms`);

  const doc = bigPolicy(990_000);
  const bytes = JSON.stringify(doc).length;
  const created = await server.api("POST", "/api/policies", { name: "Big policy", document: doc });
  const t0 = Date.now();
  await page.goto(`${server.url}/#/policies/${created.id}`);
  await page.getByRole("tree", { name: "Policy outline" }).waitFor();
  await page.getByTestId("validity").getByText("No problems").waitFor({ timeout: 30000 });
  console.log(`1 MB policy (${bytes} bytes compact, ${doc.main["@do"].length} top-level steps): outline shown and validated in ${Date.now() - t0} ms`);

  await page.locator('.orow[data-pointer="/main/@do/0"]').click();
  const field = page.getByLabel("Say", { exact: true });
  const rounds = Number(process.env.PERF_ROUNDS || 3);
  for (let r = 0; r < rounds; r++) {
    // Each round ends after the debounced validation of the last keystroke has come back.
    const typing = await longTasks(page, async () => {
      await field.click();
      await page.keyboard.type(" and more words typed here", { delay: 40 });
    });
    console.log(`typing 26 characters in a form field (round ${r + 1}): longest task ${typing.max.toFixed(0)} ms, ${typing.count} tasks over 50 ms (total ${typing.total.toFixed(0)} ms), slowest keystroke to paint ${typing.slowestInput.toFixed(0)} ms`);
  }

  await page.getByRole("tab", { name: "Code" }).click();
  await page.locator(".cm-content").waitFor();
  await page.locator(".cm-line").nth(3).click();
  const code = await longTasks(page, async () => {
    await page.keyboard.type("  ", { delay: 40 });
    await page.keyboard.type("x", { delay: 40 });
    await page.keyboard.press("Backspace");
    await page.keyboard.type("ok", { delay: 40 });
  });
  console.log(`typing in the code view: longest task ${code.max.toFixed(0)} ms, ${code.count} tasks over 50 ms (total ${code.total.toFixed(0)} ms), slowest keystroke to paint ${code.slowestInput.toFixed(0)} ms`);

  await page.getByRole("tab", { name: "Outline" }).click();
  const scroll = await longTasks(page, async () => {
    for (let k = 0; k < 20; k++) await page.mouse.wheel(0, 2000);
  });
  console.log(`scrolling the outline: longest task ${scroll.max.toFixed(0)} ms, ${scroll.count} tasks over 50 ms`);
} finally {
  await studio.close();
  await server.stop();
}

const assets = path.join(webDir, "dist", "assets");
let total = 0;
let totalGz = 0;
for (const f of readdirSync(assets).sort()) {
  const p = path.join(assets, f);
  const size = statSync(p).size;
  const gz = gzipSync(readFileSync(p)).length;
  total += size;
  totalGz += gz;
  console.log(`bundle ${f}: ${(size / 1024).toFixed(1)} KiB (${(gz / 1024).toFixed(1)} KiB gzip)`);
}
console.log(`bundle total: ${(total / 1024).toFixed(1)} KiB (${(totalGz / 1024).toFixed(1)} KiB gzip)`);
