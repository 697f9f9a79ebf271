// Test helper for test_dms_parity.py: the W3C DMS report's own compiler (dms-compiler.js) and
// reference runtime (dm.js + dm.wasm), run in Node on a batch of programs. The product never
// loads these files; only this test does.
//   node w3c_tools.js REFERENCE_DIR JOBS.json
// JOBS.json: [{"source": DMS, "components": {name: DMS}, "ticks": n, "inputs": [text, ...]}].
// Prints [{"main": DMPL | null, "components": {name: DMPL}, "compile_error": text | null,
//          "trace": [{"act": payload} | {"input": text} | {"error": text}]}].
// The runtime runs one pass per HandleEvent tick and reads the user's input from _nlu.
const fs = require('fs'), vm = require('vm'), path = require('path');
const [dir, jobsFile] = process.argv.slice(2);
const jobs = JSON.parse(fs.readFileSync(jobsFile, 'utf8'));

const ctx = { console };
vm.createContext(ctx);
vm.runInContext(fs.readFileSync(path.join(dir, 'dms-compiler.js'), 'utf8') + '\nthis.Compiler = Compiler;', ctx);
const compile = (src) => { const out = ctx.Compiler(src); return typeof out === 'string' ? JSON.parse(out) : out; };

const results = jobs.map((job) => {
  const r = { main: null, components: {}, compile_error: null, trace: [] };
  try {
    r.main = compile(job.source);
    for (const [name, src] of Object.entries(job.components || {})) r.components[name] = compile(src);
  } catch (e) {
    r.compile_error = String(e && e.message || e);
  }
  return r;
});

const TAG = 'DMOS_DM5_PLANNER';
let sink = null;
globalThis.Module = {
  locateFile: (p) => path.join(dir, p),
  wasmBinary: fs.readFileSync(path.join(dir, 'dm.wasm')),
  print: (text) => {
    if (!sink || !text.startsWith(TAG)) return;
    const m = text.slice(TAG.length + 1);
    if (m.startsWith('ERROR')) { sink.push({ error: m }); return; }
    let j = null;
    try { j = JSON.parse(m); } catch (e) { return; }  // progress lines such as "starting: x"
    if (j && j['@act'] !== undefined) sink.push({ act: j['@act'] });
  },
  printErr: () => {},
  onRuntimeInitialized: () => {
    jobs.forEach((job, k) => {
      const r = results[k];
      if (r.compile_error !== null) return;
      sink = r.trace;
      const programs = { __main__: r.main, ...r.components };
      const inst = new Module.PlannerWrapper('__main__', JSON.stringify(programs), false);
      for (let i = 0; i < job.ticks; i++) inst.HandleEvent();
      for (const inp of job.inputs || []) {
        sink.push({ input: inp });
        inst.SetInformationState('_nlu', JSON.stringify(inp));
        inst.SetInformationState('_slots', JSON.stringify({}));
        for (let i = 0; i < job.ticks; i++) inst.HandleEvent();
      }
      sink = null;
    });
    process.stdout.write(JSON.stringify(results));
    process.exit(0);
  },
};
globalThis.require = require; globalThis.__dirname = dir;
vm.runInThisContext(fs.readFileSync(path.join(dir, 'dm.js'), 'utf8'), { filename: 'dm.js' });
