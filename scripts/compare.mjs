// The comparison of the CLOE cases with the Kalman comparators (Cases 4 and 5), as the README
// reports it: runs the native CLI (target/release/cloe, built by scripts/run.sh or
// `cargo build --release`) and prints one markdown table per scenario. Every number comes
// from `cloe sweep --crlb --json` or `cloe family --crlb --json` of the named preset; nothing
// is tuned here. Usage: node scripts/compare.mjs [--seeds N] [--drones N] [--only NAME]
// (CLOE_BIN: another cloe binary than target/release/cloe)
//   (defaults: 10 seeds, 20 drones × 3 seeds, family seed 1; about 30 min on 2 cores; NAME one
//   of compare, compare-nine, compare-robust, family (with the refine: the refined estimates
//   and the smoothed trajectory against the EKFs), noise3x, bias, drag, forecast).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const cloe = process.env.CLOE_BIN ?? path.join(root, 'target/release/cloe');
const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : dflt;
};
const seeds = opt('--seeds', '10');
const drones = opt('--drones', '20');
const only = opt('--only', null);
const THETA = ['θ1', 'θ2', 'θ3', 'θ4', 'θ5', 'θ6', 'θ7', 'θ8', 'θ9'];

const run = (cli) => JSON.parse(execFileSync(cloe, [...cli, '--json'], { stdio: ['ignore', 'pipe', 'ignore'], maxBuffer: 1 << 28 }).toString());
const f = (v, d = 2) => (v == null ? '–' : v >= 1000 ? v.toFixed(0) : v !== 0 && Math.abs(v) < 0.1 ? v.toPrecision(2) : v.toFixed(d));
const med = (xs) => {
  const s = xs.filter((x) => x != null).sort((a, b) => a - b);
  return s.length ? s[Math.floor(s.length / 2)] : null;
};
const max = (xs) => (xs.some((x) => x != null) ? Math.max(...xs.filter((x) => x != null)) : null);
// The CLOE cases run the paper's laws except in the robust presets (Gauss–Newton, exact
// sensitivity).
let law1 = "paper's law";
const caseName = (n) => ({ 1: `Case 1 (${law1})`, 2: `Case 2 (${law1})`, 3: `Case 3 (${law1})`, 4: 'EKF q, q̇ (Case 4)', 5: 'EKF q (Case 5)' })[n] ?? `Case ${n}`;

/**
 * A sweep over seeds: per case, efficiency over the identifiable θ, errors, RMS. `mutate`
 * (optional) edits the preset's scenario first, `what` says how.
 */
function sweep(preset, what = null, mutate = null) {
  law1 = preset.includes('robust') ? 'Gauss–Newton' : "paper's law";
  let source = ['--preset', preset];
  if (mutate) {
    const s = JSON.parse(execFileSync(cloe, ['defaults', '--preset', preset]).toString());
    mutate(s);
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-compare-'));
    const file = path.join(dir, 'scenario.json');
    fs.writeFileSync(file, JSON.stringify(s));
    source = ['--config', file];
  }
  const d = run(['sweep', ...source, '--seeds', seeds, '--crlb']);
  const cmd = mutate ? `the \`${preset}\` preset with ${what}` : `\`${preset}\``;
  const how = mutate ? `\`cloe sweep --config F --seeds ${seeds} --crlb\`, F = \`cloe defaults --preset ${preset}\` so edited` : `\`cloe sweep --preset ${preset} --seeds ${seeds} --crlb\``;
  console.log(`\n### ${cmd}, seeds 1–${seeds} (${how})\n`);
  console.log('| case | diverged | identifiable θ | mean \\|Θ̃\\|/σ, median over θ (worst θ) | worst \\|Θ̃\\|/σ (θ) | \\|Θ̃\\| % θ1 / θ3 / θ9 (mean) | RMS(w − q_true) x m / φ rad (mean) |');
  console.log('|---|---|---|---|---|---|---|');
  for (const c of d.cases) {
    const ident = c.crlb_pct.map((b, k) => (b == null ? null : k)).filter((k) => k != null);
    const effMean = ident.map((k) => c.efficiency[k]?.mean);
    const effMax = ident.map((k) => c.efficiency[k]?.max);
    const worstK = ident[effMean.indexOf(max(effMean))];
    const worstMaxK = ident[effMax.indexOf(max(effMax))];
    console.log(`| ${caseName(c.case)} | ${c.diverged_seeds.length} | ${ident.map((k) => THETA[k]).join(' ')} | ${f(med(effMean), 1)} (${f(max(effMean), 1)}, ${THETA[worstK]}) | ${f(max(effMax), 1)} (${THETA[worstMaxK]}) | ${[0, 2, 8].map((k) => (c.held?.[k] ? 'held' : f(c.theta_err_pct[k]?.mean, 3))).join(' / ')} | ${f(c.rms_error_vs_truth[0]?.mean, 4)} / ${f(c.rms_error_vs_truth[3]?.mean, 5)} |`);
  }
}

/** The drone family: per case, divergences, efficiency, errors, attenuation. */
function family(preset) {
  law1 = preset.includes('robust') ? 'Gauss–Newton' : "paper's law";
  // CLOE_FAMILY_JSON: the saved output of that command instead of running it again.
  const saved = process.env.CLOE_FAMILY_JSON;
  const d = saved ? JSON.parse(fs.readFileSync(saved, 'utf8')) : run(['family', '--preset', preset, '--drones', drones, '--seed', '1', '--seeds', '3', '--crlb', '--refine']);
  const runs = d.cases[0]?.runs;
  console.log(`\n### drone family: \`${preset}\`, ${drones} drones (family seed 1) × 3 noise seeds = ${runs} runs (\`cloe family --preset ${preset} --drones ${drones} --seed 1 --seeds 3 --crlb --refine\`)\n`);
  console.log(`largest roll/pitch ${f(d.peak_roll_pitch_deg, 1)}° (of the runs whose simulated drone did not diverge); runs whose drone diverged: ${d.drone_diverged.length}\n`);
  console.log('| case | diverged runs | median \\|Θ̃\\|/σ, median over θ1…θ4 (and θ9 where estimated) | worst \\|Θ̃\\|/σ (θ) | \\|Θ̃\\| % θ1 / θ3 / θ9 median (worst) | RMS(w − q_true)/RMS(y − q_true) x / φ median (worst) | the same over the second half |');
  console.log('|---|---|---|---|---|---|---|');
  for (const c of d.cases) {
    const ks = [0, 1, 2, 3, 8];
    const eff = ks.map((k) => c.efficiency?.[k]?.median);
    const worst = ks.map((k) => c.efficiency?.[k]?.worst);
    const wk = ks[worst.indexOf(max(worst))];
    // A parameter the case holds (θ9 = g known: `held`) has no error to report.
    const pct = [0, 2, 8].map((k) => (c.held?.[k] ? 'held' : `${f(c.theta_err_pct[k].median, 2)} (${f(c.theta_err_pct[k].worst, 1)})`)).join(' / ');
    const att = (a) => [0, 3].map((i) => `${f(a[i].median, 3)} (${f(a[i].worst, 2)})`).join(' / ');
    console.log(`| ${caseName(c.case)} | ${c.diverged.length} | ${f(med(eff), 1)} | ${f(max(worst), 1)} (${THETA[wk]}) | ${pct} | ${att(c.noise_attenuation)} | ${att(c.noise_attenuation_late)} |`);
  }
  if (d.cases.some((c) => c.refined)) refinedTables(d);
}

/**
 * With `--refine`: the refined CLOE estimates beside the EKFs' (median / mean / worst |Θ̃|/σ
 * over the runs that determine each θ, `efficiency_determined`), and the smoothed trajectory
 * (the refined model's) against the EKF with the same sensors, run by run: the ratio of their
 * RMS(w − q_true) per coordinate, median (worst run).
 */
function refinedTables(d) {
  const cell = (e) => (e?.mean == null ? '–' : `${e.median.toFixed(2)} / ${e.mean.toFixed(2)} / ${e.worst.toFixed(2)}`);
  console.log('\n| case | ' + THETA.join(' | ') + ' |');
  console.log('|---'.repeat(10) + '|');
  for (const c of d.cases) {
    const eff = c.refined ? c.refined.efficiency_determined : c.efficiency_determined;
    if (!eff) continue;
    const name = c.refined ? `Case ${c.case} refined` : caseName(c.case);
    console.log(`| ${name} | ${eff.map(cell).join(' | ')} |`);
  }
  const idx = (n) => d.cases.findIndex((c) => c.case === n);
  const pairs = [[1, 4], [2, 5], [3, 5], [2, 4]].filter(([a, b]) => idx(a) >= 0 && idx(b) >= 0 && d.cases[idx(a)].refined);
  if (!pairs.length) return;
  console.log('\n| smoothed ÷ EKF | x | y | z | φ | θ | ψ |');
  console.log('|---|---|---|---|---|---|---|');
  for (const [a, b] of pairs) {
    const ratios = [0, 1, 2, 3, 4, 5].map((i) => d.runs
      .map((r) => {
        const ca = r.cases[idx(a)];
        const cb = r.cases[idx(b)];
        return ca.diverged || cb.diverged || !ca.refined_rms_error_vs_truth ? null : ca.refined_rms_error_vs_truth[i] / cb.rms_error_vs_truth[i];
      }));
    const cellR = (xs) => {
      const w = max(xs);
      return `${f(med(xs), 2)} (${w > 1 ? `**${f(w, 2)}**` : f(w, 2)})`;
    };
    console.log(`| Case ${a} ÷ Case ${b} | ${ratios.map(cellR).join(' | ')} |`);
  }
}

/**
 * Forecasts: `preset` with `forecast` on (every 1 s from 50 s, horizons 1, 2, 5 s),
 * seeds 1…N through `cloe run --json`; per case and horizon the mean over seeds of the RMS
 * position error of the forecast, of the same inferred state with the true Θ, and of the
 * constant-velocity extrapolation, and the worst seed's ratios at 2 s.
 */
function forecast(preset) {
  const s = JSON.parse(execFileSync(cloe, ['defaults', '--preset', preset]).toString());
  s.forecast = { enabled: true, every: 1, horizons: [1, 2, 5], start: 50 };
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-forecast-'));
  const rows = new Map();
  for (let seed = 1; seed <= Number(seeds); seed++) {
    s.seed = seed;
    const file = path.join(dir, `s${seed}.json`);
    fs.writeFileSync(file, JSON.stringify(s));
    const d = run(['run', '--config', file]);
    for (const c of d.cases) {
      if (!rows.has(c.case)) rows.set(c.case, { diverged: 0, h: c.forecast.map(() => ({ m: [], t: [], v: [] })) });
      const r = rows.get(c.case);
      if (c.diverged) { r.diverged++; continue; }
      c.forecast.forEach((h, j) => {
        r.h[j].m.push(h.rms_position_m);
        r.h[j].t.push(h.rms_position_true_theta_m);
        r.h[j].v.push(h.rms_position_constant_velocity_m);
      });
    }
  }
  law1 = preset.includes('robust') ? 'Gauss–Newton' : "paper's law";
  const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
  console.log(`\n### forecasts on \`${preset}\`, seeds 1–${seeds} (\`cloe run --json\` with \`"forecast": {"enabled": true, "every": 1, "horizons": [1, 2, 5], "start": 50}\`)\n`);
  console.log('| case | diverged seeds | RMS ‖p̂ − p‖ m at 1 / 2 / 5 s (mean over seeds) | same state, true Θ | constant velocity | at 2 s, worst seed: forecast / true Θ, forecast / constant velocity |');
  console.log('|---|---|---|---|---|---|');
  for (const [c, r] of rows) {
    const col = (k) => r.h.map((h) => f(mean(h[k]), 4)).join(' / ');
    const h2 = r.h[1];
    const worstT = max(h2.m.map((m, i) => m / h2.t[i]));
    const worstV = max(h2.m.map((m, i) => m / h2.v[i]));
    console.log(`| ${caseName(c)} | ${r.diverged} | ${col('m')} | ${col('t')} | ${col('v')} | ${f(worstT, 2)}, ${f(worstV, 3)} |`);
  }
}

const jobs = {
  compare: () => sweep('compare'),
  'compare-nine': () => sweep('compare-nine'),
  'compare-robust': () => sweep('compare-robust'),
  family: () => family('compare-robust'),
  forecast: () => forecast('compare-robust'),
  // Robustness to a wrong model (the paper's argument for CLOE): the estimators are not told.
  noise3x: () => sweep('compare', 'noise 3× what the estimators assume (`noise` ×3, `noise.assumed_scale` 1/3)', (s) => {
    s.noise.position_mean_abs = s.noise.position_mean_abs.map((v) => 3 * v);
    s.noise.velocity_mean_abs = s.noise.velocity_mean_abs.map((v) => 3 * v);
    s.noise.assumed_scale = 1 / 3;
  }),
  bias: () => sweep('compare', 'a roll-sensor bias of 0.01 rad (1.6 σ of its noise; `noise.bias[3]`)', (s) => {
    s.noise.bias = Array(12).fill(0);
    s.noise.bias[3] = 0.01;
  }),
  drag: () => sweep('compare', 'an unmodelled quadratic drag −c‖v‖v, c = 0.05 kg/m (`plant.quadratic_drag`)', (s) => {
    s.plant.quadratic_drag = 0.05;
  }),
};
for (const [name, job] of Object.entries(jobs)) {
  if (only && only !== name) continue;
  job();
}
