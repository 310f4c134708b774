// Native vs WebAssembly agreement: the same scenario through the native CLI and through the
// wasm package (as the page loads it) must give the same bits: identical CSV history and
// identical report numbers (with forecasts, alarms and the tracking of the drone's changes). Needs target/release/cloe and www/pkg (scripts/test.sh builds both).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const pkg = await import(path.join(root, 'www/pkg/cloe_drone.js'));
pkg.initSync({ module: fs.readFileSync(path.join(root, 'www/pkg/cloe_drone_bg.wasm')) });

// Exercises every code path: all cases (the Kalman comparators in kalman_yaw), yaw motion (θ5…θ8 excited), noise, a moving start.
const scenarios = {
  paper_20s: { horizon: 20, seed: 5 },
  yaw_moving: {
    horizon: 10,
    seed: 99,
    record_every: 7,
    initial_state: { q: [0.3, -0.2, 0.5, 0.05, -0.04, 0.1], qdot: [0.2, -0.1, 0.3, 0.1, 0.05, -0.1] },
    reference: { yaw: { sine: { amplitude: 0.5, period: 10, phase: 0, offset: 0 } } },
    excitation: { tau_psi: [{ amplitude: 2, frequency: 5.3, phase: 1 }] },
  },
  diverging: { horizon: 3, cases: { physics: { gamma: Array(9).fill(1e7) } } },
  // The Kalman comparators (Cases 4 and 5) on the moving-yaw flight.
  kalman_yaw: {
    horizon: 4,
    seed: 3,
    initial_state: { q: [0.3, -0.2, 0.5, 0.05, -0.04, 0.1], qdot: [0.2, -0.1, 0.3, 0.1, 0.05, -0.1] },
    reference: { yaw: { sine: { amplitude: 0.5, period: 10, phase: 0, offset: 0 } } },
    excitation: { tau_psi: [{ amplitude: 2, frequency: 5.3, phase: 1 }] },
    cases: { kalman_full: { enabled: true }, kalman_position: { enabled: true, parameter_walk: 0.01 } },
  },
  // The Gauss–Newton law in the three CLOE cases (exact sensitivity; Case 1 with stabilized
  // forgetting: exp, a Cholesky inverse per step).
  gauss_newton_all: {
    horizon: 4,
    seed: 6,
    cases: {
      physics: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', stabilized_forgetting: 0.3 } } },
      admittance: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact' } } },
      nested: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact' } } },
    },
  },
  // A world outside the model class (wind, a q bias, a motor lag) with every CLOE case
  // estimating a disturbance (and Cases 1, 2 the motor lag) beside Θ̂ (three more dual-number
  // lanes, twelve in all) through the prefilter, and the Kalman comparators with the
  // motor lag (26 states) and the disturbance (23).
  disturbance_prefilter: {
    horizon: 4,
    seed: 8,
    plant: { theta: [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], wind: { mean: [2, -1, 0], gust_sd: [0.3, 0.3, 0.1], gust_time: 1.5 }, motor_lag: 0.02 },
    noise: { position_mean_abs: [0.1, 0.1, 0.005, 0.005, 0.005, 0.005], velocity_mean_abs: [0.1, 0.1, 0.005, 0.005, 0.005, 0.005], bias: [0.02, -0.01, 0.003, 0.004, -0.003, 0.002, 0, 0, 0, 0, 0, 0] },
    cases: {
      physics: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', stabilized_forgetting: 0.3, disturbance: 1, prefilter: 1, motor_lag: { prior: 0.015, sd: 0.015 } } } },
      admittance: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', prefilter: 1, disturbance: 1, motor_lag: { prior: 0.01, sd: 0.02 } } } },
      nested: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', prefilter: 2, disturbance: 0.5 } } },
      kalman_full: { enabled: true, motor_lag: { prior: 0.015, sd: 0.015 } },
      kalman_position: { enabled: true, disturbance: 0.5 },
    },
  },
  // The Kalman comparators' other layouts: the disturbance and the motor lag together (28
  // states) and the disturbance alone (23, as a random walk), behind a lag.
  kalman_nuisance: {
    horizon: 3,
    seed: 12,
    plant: { theta: [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], wind: { mean: [1, 2, 0], gust_sd: [0, 0, 0], gust_time: 1 }, motor_lag: 0.01 },
    cases: {
      kalman_full: { enabled: true, disturbance: 1, disturbance_walk: 0.2 },
      kalman_position: { enabled: true, disturbance: 1, motor_lag: { prior: 0.01, sd: 0.02 } },
    },
  },
  // Late sensors, and Case 1 estimating their latency beside Θ̂ with a disturbance (the
  // nuisance law's four components; the model's past interpolated at its stages).
  latency: {
    horizon: 3,
    seed: 13,
    noise: { delay: 0.003 },
    cases: {
      physics: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', disturbance: 1, residual_gate: { ratio: 4, window: 0.5 }, latency: { prior: 0.002, sd: 0.002 } } } },
      kalman_full: { enabled: true },
    },
  },
  // Gusts, and Case 1's model corrected by the disturbance observer, behind a motor lag it
  // estimates (the noisy measurements enter the model's acceleration).
  observer: {
    horizon: 3,
    seed: 14,
    plant: { theta: [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], wind: { mean: [1, -1, 0], gust_sd: [1, 1, 0.5], gust_time: 2 }, motor_lag: 0.01 },
    cases: {
      physics: { law: { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', prefilter: 1, observer: 3, motor_lag: { prior: 0.015, sd: 0.015 } } } },
    },
  },
  // The paper's future work: a step and a ramp of the drone, forecasts, the alarm and a switch.
  events_forecast_alarm: {
    horizon: 12,
    seed: 4,
    plant: { theta: [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], events: [{ at: 4, scale: { mass: 0.8 } }, { from: 6, to: 9, scale: { drag: 1.5, ixx: 1.1 } }] },
    forecast: { enabled: true, every: 0.7, horizons: [0.5, 2], start: 3 },
    alarm: { enabled: true, start: 3 },
    reference: { switch: { at: 10, position: { hover: [0, 0, 1] } } },
  },
};

function native(scenario) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-nw-'));
  const cfg = path.join(dir, 'cfg.json');
  const csv = path.join(dir, 'out.csv');
  fs.writeFileSync(cfg, JSON.stringify(scenario));
  const out = execFileSync(path.join(root, 'target/release/cloe'), ['run', '--config', cfg, '--json', '--csv', csv], {
    stdio: ['ignore', 'pipe', 'ignore'],
  });
  return { doc: JSON.parse(out.toString()), csv: fs.readFileSync(csv, 'utf8') };
}

for (const [name, scenario] of Object.entries(scenarios)) {
  test(`native and wasm agree bit for bit: ${name}`, () => {
    const n = native(scenario);
    const pg = new pkg.Playground(scenario);
    pg.runToEnd();
    const report = pg.report();
    assert.equal(pg.csv(), n.csv, 'CSV histories differ');
    assert.equal(report.cases.length, n.doc.cases.length);
    for (let c = 0; c < report.cases.length; c++) {
      const a = report.cases[c];
      const b = n.doc.cases[c];
      for (const key of ['theta_hat', 'theta_err_pct', 'mean_abs_error', 'rms_error_vs_truth', 'rms_noise', 'noise_attenuation', 'rms_error_vs_truth_late', 'rms_noise_late', 'noise_attenuation_late', 'samples_late']) {
        assert.deepEqual(a[key], b[key], `case ${a.case} ${key}`);
      }
      assert.equal(a.diverged, b.diverged);
      assert.deepEqual(a.divergence, b.divergence);
      assert.deepEqual(a.theta_sd, b.theta_sd, `case ${a.case} theta_sd`);
      assert.deepEqual(a.disturbance, b.disturbance, `case ${a.case} disturbance`);
      const gn = scenario.cases?.[{ 1: 'physics', 2: 'admittance', 3: 'nested' }[a.case]]?.law?.gauss_newton;
      const kalman = scenario.cases?.[{ 4: 'kalman_full', 5: 'kalman_position' }[a.case]];
      if (gn?.disturbance || kalman?.disturbance) assert.ok(a.disturbance, `case ${a.case} reports its disturbance`);
      assert.deepEqual(a.motor_lag, b.motor_lag, `case ${a.case} motor lag`);
      if (gn?.motor_lag || kalman?.motor_lag) assert.ok(a.motor_lag, `case ${a.case} reports its motor lag`);
      if (scenario.forecast) assert.ok(a.forecast?.every((h) => h.forecasts > 0), `case ${a.case}: forecasts scored`);
      assert.deepEqual(a.forecast, b.forecast, `case ${a.case} forecast`);
      assert.deepEqual(a.alarm, b.alarm, `case ${a.case} alarm`);
    }
    // The tracking of the drone's changes (the page's tracking table): `[]` in wasm without events.
    assert.deepEqual(pg.tracking(), n.doc.tracking ?? []);
    if (scenario.plant?.events) assert.ok(n.doc.tracking.length === scenario.plant.events.length);
    assert.equal(report.time, n.doc.time);
    pg.free();
  });
}

/** `cloe family --config F … --json` of `scenario` with the options `args` (the native CLI). */
function nativeFamily(scenario, args) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-nw-'));
  const cfg = path.join(dir, 'cfg.json');
  fs.writeFileSync(cfg, JSON.stringify(scenario));
  const out = execFileSync(path.join(root, 'target/release/cloe'), ['family', '--config', cfg, ...args, '--json'],
    { stdio: ['ignore', 'pipe', 'ignore'] });
  return JSON.parse(out.toString());
}

test('native and wasm agree bit for bit: a drone family (cloe family vs FamilyRunner)', () => {
  const scenario = { horizon: 4, seed: 3 };
  const native = nativeFamily(scenario, ['--drones', '2', '--seed', '7', '--seeds', '2', '--first', '3']);
  const fr = new pkg.FamilyRunner(scenario, 2, 7, 2);
  while (fr.runNext() !== null);
  assert.deepEqual(fr.stats(), native);
  fr.free();
});

test('native and wasm agree bit for bit: a reality family (cloe family --reality vs FamilyRunner with reality)', () => {
  const scenario = { horizon: 3, seed: 5 };
  const native = nativeFamily(scenario, ['--drones', '2', '--seed', '4', '--seeds', '1', '--first', '5', '--reality']);
  // Each drone's world is in the document, so the comparison covers it.
  assert.ok(native.members.every((m) => m.reality && m.reality.wind), 'worlds drawn');
  const fr = new pkg.FamilyRunner(scenario, 2, 4, 1, false, true);
  while (fr.runNext() !== null);
  assert.deepEqual(fr.stats(), native);
  fr.free();
  assert.throws(() => new pkg.FamilyRunner(scenario, 1, 4, 1, false, 'yes'), (e) => e.field === 'reality');
});

test('native and wasm agree bit for bit: a drone family with the bound (cloe family --crlb vs FamilyRunner in chunks)', () => {
  const scenario = { horizon: 5, seed: 2 };
  const native = nativeFamily(scenario, ['--drones', '2', '--seed', '11', '--seeds', '1', '--first', '2', '--crlb']);
  // The bound is in the document (so the comparison covers it).
  for (const c of native.cases) assert.ok(c.crlb_pct[0].median > 0 && c.efficiency[0].worst >= 0, `case ${c.case}`);
  const fr = new pkg.FamilyRunner(scenario, 2, 11, 1, true);
  let bounds = 0;
  for (let w; (w = fr.step(1234)) !== null;) if (w.kind === 'bound' && w.done) bounds++;
  assert.equal(bounds, 2);
  assert.deepEqual(fr.stats(), native);
  fr.free();
});
