// Step throughput of the WebAssembly package in Node, same protocol as `cloe bench`: per
// configuration one untimed warm-up run, then `--reps` timed full runs of the default
// scenario (history recording included); median and spread; then `rerunN`: on a finished
// run of every case of the `compare` preset, `update()` re-enabling case N after it was
// switched off, which re-runs that case alone against the recorded drone (src/bench.rs).
// `--json` for machine output; `--only a,b` for those configurations alone.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const pkg = await import(path.join(root, 'www/pkg/cloe_drone.js'));
pkg.initSync({ module: fs.readFileSync(path.join(root, 'www/pkg/cloe_drone_bg.wasm')) });

const args = process.argv.slice(2);
const json = args.includes('--json');
const repsAt = args.indexOf('--reps');
const reps = repsAt >= 0 ? Number(args[repsAt + 1]) : 5;
if (!Number.isInteger(reps) || reps < 1 || reps > 1000) {
  console.error(`bench-wasm: --reps must be an integer in [1, 1000], got ${args[repsAt + 1]}`);
  process.exit(2);
}
const onlyAt = args.indexOf('--only');
const only = onlyAt >= 0 ? String(args[onlyAt + 1] ?? '').split(',').filter(Boolean) : null;
// As src/bench.rs's CONFIGS: name, preset, the one case kept (0: the preset's cases).
const CONFIGS = [['case1', 'case1', 0], ['case2', 'case2', 0], ['case3', 'case3', 0], ['all', 'paper', 0],
  ['gn', 'robust', 1], ['gn2', 'robust', 2], ['gn3', 'robust', 3], ['ekf_qqd', 'compare', 4], ['ekf_q', 'compare', 5]];
const INFOS = pkg.caseInfo();
const NAMES = [...CONFIGS.map((c) => c[0]), ...INFOS.map((i) => `rerun${i.number}`)];
const bad = (only ?? []).find((n) => !NAMES.includes(n));
if (only && (bad !== undefined || only.length === 0)) {
  console.error(`bench-wasm: --only: unknown configuration \`${bad ?? ''}\`; allowed: ${NAMES.join(', ')}`);
  process.exit(2);
}
const wanted = (name) => !only || only.includes(name);

/// The preset with only case `only` enabled (0: as it is).
function scenarioOf(preset, only) {
  const s = pkg.preset(preset);
  if (only) for (const info of INFOS) s.cases[info.key].enabled = info.number === only;
  return s;
}

function once(scenario) {
  const pg = new pkg.Playground(scenario);
  const t0 = performance.now();
  pg.runToEnd();
  const s = (performance.now() - t0) / 1000;
  const out = { s, steps: pg.stepsTotal(), cases: pg.caseNumbers().length };
  pg.free();
  return out;
}

const results = CONFIGS.filter(([config]) => wanted(config)).map(([config, preset, only]) => {
  const scenario = scenarioOf(preset, only);
  const warm = once(scenario);
  const times = Array.from({ length: reps }, () => once(scenario).s).sort((a, b) => a - b);
  const median = times[Math.floor(times.length / 2)];
  const ns = (median * 1e9) / warm.steps;
  return {
    config,
    cases: warm.cases,
    steps: warm.steps,
    run_s_median: median,
    run_s_min: times[0],
    run_s_max: times[times.length - 1],
    ns_per_step: ns,
    ns_per_case_step: ns / warm.cases,
    steps_per_s: warm.steps / median,
    reps,
  };
});

function rerun(info) {
  const on = pkg.preset('compare');
  const off = structuredClone(on);
  off.cases[info.key].enabled = false;
  const pg = new pkg.Playground(on);
  pg.runToEnd();
  const times = Array.from({ length: reps }, () => {
    pg.update(structuredClone(off));
    const next = structuredClone(on);
    const t0 = performance.now();
    const r = pg.update(next);
    const s = (performance.now() - t0) / 1000;
    if (r.drone || r.cases.join() !== String(info.number)) throw new Error(`rerun${info.number} re-ran ${JSON.stringify(r)}`);
    return s;
  }).sort((a, b) => a - b);
  const steps = pg.stepsTotal();
  pg.free();
  const median = times[Math.floor(times.length / 2)];
  const ns = (median * 1e9) / steps;
  return {
    config: `rerun${info.number}`, cases: 1, steps, run_s_median: median, run_s_min: times[0],
    run_s_max: times[times.length - 1], ns_per_step: ns, ns_per_case_step: ns, steps_per_s: steps / median, reps,
  };
}
for (const info of INFOS) if (wanted(`rerun${info.number}`)) results.push(rerun(info));

if (json) {
  console.log(JSON.stringify(results, null, 2));
} else {
  console.log('config  cases     steps      ns/step   ns/(case·step)        steps/s   full run s (min–max)');
  for (const r of results) {
    console.log(`${r.config.padEnd(7)} ${String(r.cases).padStart(5)} ${String(r.steps).padStart(9)} ${r.ns_per_step.toFixed(0).padStart(12)} ${r.ns_per_case_step.toFixed(0).padStart(16)} ${r.steps_per_s.toFixed(0).padStart(14)} ${`${r.run_s_median.toFixed(3)} (${r.run_s_min.toFixed(3)}–${r.run_s_max.toFixed(3)})`.padStart(22)}`);
  }
}
