// Step throughput of the WebAssembly package in Node, same protocol as `cloe bench`: per
// configuration one untimed warm-up run, then `--reps` timed full runs of the default
// scenario (history recording included); median and spread; then `rerunN`: on a finished
// run of the paper's three cases, `update()` after a change of case N's Γ₁ (alternating
// ×1.5 and ×1), which re-runs that case alone against the recorded drone. `--json` for
// machine output.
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
const CONFIGS = [['case1', 'case1'], ['case2', 'case2'], ['case3', 'case3'], ['all', 'paper'], ['gn', 'robust']];

function once(scenario) {
  const pg = new pkg.Playground(scenario);
  const t0 = performance.now();
  pg.runToEnd();
  const s = (performance.now() - t0) / 1000;
  const out = { s, steps: pg.stepsTotal(), cases: pg.caseNumbers().length };
  pg.free();
  return out;
}

const results = CONFIGS.map(([config, preset]) => {
  const scenario = pkg.preset(preset);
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
  const base = pkg.preset('paper');
  const pg = new pkg.Playground(base);
  pg.runToEnd();
  const variant = (k) => {
    const s = structuredClone(base);
    s.cases[info.key].gamma[0] *= k % 2 === 0 ? 1.5 : 1;
    return s;
  };
  pg.update(variant(0));
  const times = Array.from({ length: reps }, (_, i) => {
    const next = variant(i + 1);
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
for (const info of pkg.caseInfo()) results.push(rerun(info));

if (json) {
  console.log(JSON.stringify(results, null, 2));
} else {
  console.log('config cases     steps      ns/step   ns/(case·step)        steps/s   full run s (min–max)');
  for (const r of results) {
    console.log(`${r.config.padEnd(6)} ${String(r.cases).padStart(5)} ${String(r.steps).padStart(9)} ${r.ns_per_step.toFixed(0).padStart(12)} ${r.ns_per_case_step.toFixed(0).padStart(16)} ${r.steps_per_s.toFixed(0).padStart(14)} ${`${r.run_s_median.toFixed(3)} (${r.run_s_min.toFixed(3)}–${r.run_s_max.toFixed(3)})`.padStart(22)}`);
  }
}
